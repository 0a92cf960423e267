// The linear solve on the backend under test: block-Jacobi PCG vs a dense Cholesky solve of the
// same operator, the matrix-free apply vs the assembled CrsMatrix (spmv), the initial guess from
// earlier solutions (CGGuess), and the analytic squeeze test of docs/physics.md §12; the small
// dense SPD inverse (host code, once).
#include <Kokkos_Core.hpp>
// Kokkos_Core before any Kokkos Kernels header
#include <KokkosSparse_spmv.hpp>
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>

#include "kernels/cg.hpp"
#include "kernels/cg_guess.hpp"
#include "kernels/resistance.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_hydro_util.hpp"

using namespace lfdem;
using Catch::Approx;

namespace {
template <class Exec, int DIM>
void cg_vs_dense() {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  auto s = hydro_test::jittered_scene<Exec>(DIM, 7 + DIM);
  auto R = hydro_test::operator_of<Exec, DIM>(s);
  REQUIRE(R.lubricated_pairs() > 0);
  REQUIRE(R.dashpot_pairs() > 0);
  const int nr = s.parts.n * ND;
  auto M = hydro_test::dense_of<Exec>(R, nr);
  // right-hand sides
  MultiVec<Mem> b("b", nr, 2), x("x", nr, 2);
  std::vector<double> x0, x1;
  REQUIRE(hydro_test::dense_solutions(M, hydro_test::fill_random(b, 99), x0, x1));
  CGWorkspace<Exec> ws;
  auto res = pcg_solve<Exec>(R, b, x, 2, 1e-14, 10000, ws);
  INFO("iterations " << res.iterations[0] << " " << res.iterations[1] << " residual " << res.residual[0]
                     << " " << res.residual[1]);
  CHECK(res.converged);
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  CHECK(hydro_test::rel_error(hx, 0, x0) < 1e-10);
  CHECK(hydro_test::rel_error(hx, 1, x1) < 1e-10);
  // the Kokkos Kernels BLAS-1 reference variant takes the same iterates up to rounding
  {
    MultiVec<Mem> xk("xk", nr, 2);
    auto rk = pcg_solve_kkblas<Exec>(R, b, xk, 2, 1e-14, 10000, ws);
    CHECK(rk.converged);
    CHECK(std::abs(rk.iterations[0] - res.iterations[0]) <= 2);
    CHECK(std::abs(rk.iterations[1] - res.iterations[1]) <= 2);
    auto hk = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), xk);
    CHECK(hydro_test::rel_error(hk, 0, x0) < 1e-10);
  }
  // warm start from the solution: converges at once
  auto res2 = pcg_solve<Exec>(R, b, x, 2, 1e-10, 10000, ws);
  CHECK(res2.total_iterations() <= 2);
  // a too-small iteration cap is reported, not ignored
  Kokkos::deep_copy(x, 0.0);
  auto res3 = pcg_solve<Exec>(R, b, x, 2, 1e-14, 2, ws);
  CHECK_FALSE(res3.converged);
  CHECK(res3.max_residual() > 1e-14);
}

template <class Exec, int DIM>
void mf_vs_crs() {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  auto s = hydro_test::jittered_scene<Exec>(DIM, 3 + DIM);
  auto R = hydro_test::operator_of<Exec, DIM>(s);
  const int nr = s.parts.n * ND;
  auto A = R.assemble();
  CHECK(A.numRows() == nr);
  MultiVec<Mem> x("x", nr, 2), y("y", nr, 2), z("z", nr, 2);
  hydro_test::fill_random(x, 5);
  R.apply(x, y, 2);
  KokkosSparse::spmv("N", 1.0, A, x, 0.0, z);
  auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y);
  auto hz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), z);
  double mx = 0;
  for (int r = 0; r < nr; ++r) mx = std::max(mx, std::fabs(hy(r, 0)));
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < 2; ++c) CHECK(std::fabs(hy(r, c) - hz(r, c)) <= 1e-13 * mx);
  // the diagonal-block inverses
  auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), R.diag);
  auto hi = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), R.dinv);
  for (int i = 0; i < s.parts.n; ++i)
    for (int a = 0; a < ND; ++a)
      for (int b = 0; b < ND; ++b) {
        double v = 0;
        for (int k = 0; k < ND; ++k) v += hd(i, a, k) * hi(i, k, b);
        CHECK(v == Approx(a == b ? 1.0 : 0.0).margin(1e-12));
      }
}
}  // namespace

BACKEND_TEST_CASE("PCG matches a dense Cholesky solve (2D and 3D, two right-hand sides)", "[hydro][solve]") {
  cg_vs_dense<Exec, 2>();
  cg_vs_dense<Exec, 3>();
}

// CGGuess (kernels/cg_guess.hpp): from stored pairs (x_j, A x_j) the guess for b = sum c_j A x_j
// is sum c_j x_j, a solve from it converges at once; a stored solution that repeats another is
// left out; fewer than two stored, or history off: no guess; the oldest is dropped past K.
BACKEND_TEST_CASE("CG initial guess: the least-squares combination of the last solutions", "[hydro][solve]") {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<2>::ndof;
  auto s = hydro_test::jittered_scene<Exec>(2, 9);
  auto R = hydro_test::operator_of<Exec, 2>(s);
  const int nr = s.parts.n * ND;
  MultiVec<Mem> xs("xs", nr, 2), bs("bs", nr, 2), zero("zero", nr, 1), b("b", nr, 1), x("x", nr, 1);
  std::vector<std::vector<double>> hx, hb;
  CGGuess<Exec> g;
  g.resize(nr, 3);
  REQUIRE(g.capacity() == 3);
  CHECK_FALSE(g.guess(b, 0, x, 0));  // nothing stored
  for (int j = 0; j < 4; ++j) {  // 4 random solutions, their products b_j = A x_j, residual 0
    hydro_test::fill_random(xs, 31 + j);
    R.apply(xs, bs, 1);
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), xs);
    auto hbj = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), bs);
    hx.emplace_back(nr);
    hb.emplace_back(nr);
    for (int r = 0; r < nr; ++r) hx[j][r] = h(r, 0), hb[j][r] = hbj(r, 0);
    g.record(xs, 0, bs, 0, zero, 0);
    if (j == 0) CHECK_FALSE(g.guess(b, 0, x, 0));  // one stored: the caller's warm start stays
  }
  CHECK(g.count() == 3);  // x_0 dropped: x_3, x_2, x_1 kept, newest first
  {
    auto hxs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), g.x());
    for (int r = 0; r < nr; ++r) REQUIRE(hxs(r, 0) == hx[3][r]);
    for (int r = 0; r < nr; ++r) REQUIRE(hxs(r, 2) == hx[1][r]);
  }
  auto set_b = [&](const double c[4]) {
    auto h = Kokkos::create_mirror_view(b);
    std::vector<double> ref(nr, 0.0);
    for (int r = 0; r < nr; ++r) {
      h(r, 0) = 0;
      for (int j = 0; j < 4; ++j) h(r, 0) += c[j] * hb[j][r], ref[r] += c[j] * hx[j][r];
    }
    Kokkos::deep_copy(b, h);
    return ref;
  };
  const double c[4] = {0.0, 0.3, -2.0, 1.0};
  const auto ref = set_b(c);
  REQUIRE(g.guess(b, 0, x, 0));
  auto hxg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  CHECK(hydro_test::rel_error(hxg, 0, ref) < 1e-8);
  CGWorkspace<Exec> ws;
  auto res = pcg_solve<Exec>(R, b, x, 1, 1e-7, 1000, ws);
  CHECK(res.converged);
  CHECK(res.iterations[0] <= 1);
  // the dropped x_0 is not in the span any more: its b gets only an approximation
  const double c0[4] = {1.0, 0.0, 0.0, 0.0};
  const auto ref0 = set_b(c0);
  REQUIRE(g.guess(b, 0, x, 0));
  hxg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  CHECK(hydro_test::rel_error(hxg, 0, ref0) > 1e-3);
  // a repeated solution (x_1 again, newest): left out, the guess stays exact and finite
  {
    auto h = Kokkos::create_mirror_view(xs);
    auto hbj = Kokkos::create_mirror_view(bs);
    for (int r = 0; r < nr; ++r) h(r, 0) = hx[1][r], hbj(r, 0) = hb[1][r];
    Kokkos::deep_copy(xs, h);
    Kokkos::deep_copy(bs, hbj);
    g.record(xs, 0, bs, 0, zero, 0);  // stored now: x_1, x_3, x_2
    const double c2[4] = {0.0, 1.5, 0.5, -0.25};
    const auto ref2 = set_b(c2);
    REQUIRE(g.guess(b, 0, x, 0));
    hxg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
    CHECK(hydro_test::rel_error(hxg, 0, ref2) < 1e-8);
    g.record(xs, 0, bs, 0, zero, 0);  // x_1, x_1, x_3: two independent
    const double c3[4] = {0.0, 2.0, 0.0, 1.0};
    const auto ref3 = set_b(c3);
    REQUIRE(g.guess(b, 0, x, 0));
    hxg = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
    CHECK(hydro_test::rel_error(hxg, 0, ref3) < 1e-8);
  }
  // history off (K < 2) and cleared: no guess
  g.clear();
  CHECK_FALSE(g.guess(b, 0, x, 0));
  CGGuess<Exec> off;
  off.resize(nr, 1);
  CHECK(off.capacity() == 0);
  off.record(xs, 0, bs, 0, zero, 0);
  off.record(xs, 0, bs, 0, zero, 0);
  CHECK_FALSE(off.guess(b, 0, x, 0));
}

// CGGuess keeps G = P^T P between solves (record adds the new row of products): every guess is
// bitwise the one of a guess that sums G whole (set_count(count()) marks the kept G unknown),
// through the first records, past K (the oldest dropped), a clear, a repeated solution and a
// checkpoint's count_state; K = 2, 3 and 4 (the last uses all four sums of record's pass)
BACKEND_TEST_CASE("CG initial guess: the kept normal matrix gives bitwise the recomputed guess",
                  "[hydro][solve]") {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<2>::ndof;
  auto s = hydro_test::jittered_scene<Exec>(2, 9);
  auto R = hydro_test::operator_of<Exec, 2>(s);
  const int nr = s.parts.n * ND;
  MultiVec<Mem> xs("xs", nr, 1), bs("bs", nr, 1), rs("rs", nr, 1), b("b", nr, 1);
  MultiVec<Mem> xk("xk", nr, 1), xw("xw", nr, 1);
  hydro_test::fill_random(b, 5);
  for (int K = 2; K <= 4; ++K) {
    INFO("K = " << K);
    CGGuess<Exec> kept, whole;
    kept.resize(nr, K);
    whole.resize(nr, K);
    int guesses = 0;
    for (int j = 0; j < 9; ++j) {
      INFO("record " << j);
      if (j == 5) {  // a repeated solution: the same xs, bs as the last record
      } else {
        hydro_test::fill_random(xs, 71 + j);
        R.apply(xs, bs, 1);
        hydro_test::fill_random(rs, 90 + j);  // a residual: P_0 = b - r
        Kokkos::parallel_for(
            "scale", Kokkos::RangePolicy<Exec>(0, nr), KOKKOS_LAMBDA(const int r) { rs(r, 0) *= 1e-3; });
      }
      if (j == 3) kept.clear(), whole.clear();
      if (j == 7) (void)kept.count_state();  // as a checkpoint load does
      kept.record(xs, 0, bs, 0, rs, 0);
      whole.record(xs, 0, bs, 0, rs, 0);
      whole.set_count(whole.count());  // the kept G unknown: the guess sums it whole
      Kokkos::deep_copy(xk, -1.0);
      Kokkos::deep_copy(xw, -2.0);
      const bool gk = kept.guess(b, 0, xk, 0), gw = whole.guess(b, 0, xw, 0);
      REQUIRE(gk == gw);
      REQUIRE(kept.count() == whole.count());
      if (!gk) continue;
      ++guesses;
      auto hk = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), xk);
      auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), xw);
      int unequal = 0;
      for (int r = 0; r < nr; ++r) unequal += hk(r, 0) != hw(r, 0);
      CHECK(unequal == 0);
    }
    CHECK(guesses >= 5);
  }
}

BACKEND_TEST_CASE("matrix-free apply equals the assembled CrsMatrix spmv", "[hydro][solve]") {
  mf_vs_crs<Exec, 2>();
  mf_vs_crs<Exec, 3>();
}

TEST_CASE("hand-written 6x6 SPD Cholesky inverse", "[hydro][solve]") {
  double A[6][6], Ai[6][6], B[6][6];
  unsigned long long s = 11;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) B[i][j] = hydro_test::urand(s) - 0.5;
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      double v = i == j ? 0.1 : 0.0;
      for (int k = 0; k < 6; ++k) v += B[i][k] * B[j][k];
      A[i][j] = v;
    }
  REQUIRE(spd_inverse<6>(A, Ai));
  for (int i = 0; i < 6; ++i)
    for (int j = 0; j < 6; ++j) {
      double v = 0;
      for (int k = 0; k < 6; ++k) v += A[i][k] * Ai[k][j];
      CHECK(v == Approx(i == j ? 1.0 : 0.0).margin(1e-12));
    }
  A[2][2] = -1;  // not positive definite
  CHECK_FALSE(spd_inverse<6>(A, Ai));
}

BACKEND_TEST_CASE("analytic squeeze of two equal spheres (X^A + drag)", "[hydro][solve]") {
  // +-F along n pushes the spheres together: dxi/dt = -4F (xi+delta)/(1 + 2(xi+delta)),
  // t(xi) = [ln((xi0+delta)/(xi+delta)) + 2(xi0 - xi)]/(4F) (a = 1, units of 6 pi eta0).
  using Mem = typename Exec::memory_space;
  const double F = 0.7, delta = 1e-3, xi0 = 0.4, xi1 = 0.002;
  const double nn[3] = {0.48, 0.6, 0.64};
  auto rate = [&](double xi) {
    std::vector<double> pos = {10, 10, 10, 10 + (2 + xi) * nn[0], 10 + (2 + xi) * nn[1], 10 + (2 + xi) * nn[2]};
    auto s = hydro_test::make_scene<Exec>(3, pos, {1.0, 1.0}, 20, 20, 20, 0.0);
    ResistanceOperator<Exec, 3> R;
    HydroSettings h;
    h.lub_model = 2;
    h.delta = delta;
    h.sd = 1.0;
    R.build(s.parts, s.pt, IView1D<Mem>(), h);
    MultiVec<Mem> b("b", 12, 2), x("x", 12, 2);
    auto hb = Kokkos::create_mirror_view(b);
    for (int a = 0; a < 3; ++a) {
      hb(a, 0) = F * nn[a];
      hb(6 + a, 0) = -F * nn[a];
    }
    Kokkos::deep_copy(b, hb);
    CGWorkspace<Exec> ws;
    auto res = pcg_solve<Exec>(R, b, x, 1, 1e-14, 1000, ws);
    REQUIRE(res.converged);
    auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
    double v = 0;
    for (int a = 0; a < 3; ++a) v += (hx(6 + a, 0) - hx(a, 0)) * nn[a];
    return v;  // dxi/dt (abar = 1)
  };
  // pointwise
  for (double xi : {0.3, 0.05, 0.004}) {
    const double g = xi + delta;
    CHECK(rate(xi) == Approx(-4 * F * g / (1 + 2 * g)).epsilon(1e-10));
  }
  // time to squeeze from xi0 to xi1: Simpson in s = ln(xi + delta), dt/ds = (xi+delta)/|dxi/dt|
  const int m = 200;
  const double s0 = std::log(xi0 + delta), s1 = std::log(xi1 + delta), hs = (s0 - s1) / m;
  double t = 0;
  for (int k = 0; k <= m; ++k) {
    const double sk = s1 + k * hs;
    const double g = std::exp(sk);
    const double w = (k == 0 || k == m) ? 1 : (k % 2 ? 4 : 2);
    t += w * g / (-rate(g - delta));
  }
  t *= hs / 3;
  const double exact = (std::log((xi0 + delta) / (xi1 + delta)) + 2 * (xi0 - xi1)) / (4 * F);
  CHECK(t == Approx(exact).epsilon(1e-6));
}
