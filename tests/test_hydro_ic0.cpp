// Block IC(0) preconditioner: the defining property M = A on the block pattern, M^-1 applied
// by the sweeps really inverts M, exactness on a tree (chain) pattern, PCG with IC(0) vs a
// dense solve and vs block Jacobi, on the backend under test; and Serial = OpenMP bitwise.
#include <Kokkos_Core.hpp>
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>

#include "kernels/cg.hpp"
#include "kernels/ic0.hpp"
#include "kernels/resistance.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_backend_tol.hpp"
#include "tests/test_hydro_util.hpp"

using namespace lfdem;
using Catch::Approx;

namespace {

// M = (D + W) D^-1 (D + W^T), dense, from the factor copied to the host
template <class Exec, int DIM>
std::vector<double> dense_factor_product(const BlockIC0<Exec, DIM>& M) {
  constexpr int ND = DimTraits<DIM>::ndof;
  const int n = M.n(), nr = n * ND;
  auto lo = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), M.lo_offsets);
  auto col = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), M.lo_col);
  auto W = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), M.W);
  auto Di = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), M.Dinv);
  // D blocks = inverse of Dinv
  std::vector<double> L((size_t)nr * nr, 0.0), Dinvm((size_t)nr * nr, 0.0);
  for (int i = 0; i < n; ++i) {
    double A[ND][ND], B[ND][ND];
    for (int a = 0; a < ND; ++a)
      for (int b = 0; b < ND; ++b) A[a][b] = Di(i, a, b);
    REQUIRE(spd_inverse<ND>(A, B));
    for (int a = 0; a < ND; ++a)
      for (int b = 0; b < ND; ++b) {
        L[(size_t)(i * ND + a) * nr + i * ND + b] = B[a][b];
        Dinvm[(size_t)(i * ND + a) * nr + i * ND + b] = A[a][b];
      }
    for (int e = lo(i); e < lo(i + 1); ++e)
      for (int a = 0; a < ND; ++a)
        for (int b = 0; b < ND; ++b) L[(size_t)(i * ND + a) * nr + col(e) * ND + b] = W(e, a, b);
  }
  // M = L Dinv L^T
  std::vector<double> T((size_t)nr * nr, 0.0), Mm((size_t)nr * nr, 0.0);
  for (int r = 0; r < nr; ++r)
    for (int k = 0; k < nr; ++k) {
      const double l = L[(size_t)r * nr + k];
      if (l == 0) continue;
      for (int c = 0; c < nr; ++c) T[(size_t)r * nr + c] += l * Dinvm[(size_t)k * nr + c];
    }
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < nr; ++c) {
      double s = 0;
      for (int k = 0; k < nr; ++k) s += T[(size_t)r * nr + k] * L[(size_t)c * nr + k];
      Mm[(size_t)r * nr + c] = s;
    }
  return Mm;
}

// M^-1 as an operator (dense_of applies it to the unit vectors)
template <class Exec, int DIM>
struct InverseOf {
  using Mem = typename Exec::memory_space;
  const BlockIC0<Exec, DIM>& m;
  void apply(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int nc) const { m.apply(x, y, nc); }
};
// max |A - A^T| / max |A| of a dense nr x nr matrix
inline double relative_asymmetry(const std::vector<double>& A, int nr) {
  double asym = 0, amax = 0;
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < nr; ++c) {
      asym = std::max(asym, std::fabs(A[(size_t)r * nr + c] - A[(size_t)c * nr + r]));
      amax = std::max(amax, std::fabs(A[(size_t)r * nr + c]));
    }
  return asym / amax;
}
// domains > 1: the factor of the domain-then-separator ordering (kernels/ic0.hpp), which keeps
// every coupling, so the same properties hold
template <class Exec, int DIM>
void ic0_defining_property(int domains = 1) {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  auto s = hydro_test::jittered_scene<Exec>(DIM, 21 + DIM);
  auto R = hydro_test::operator_of<Exec, DIM>(s);
  REQUIRE(R.lubricated_pairs() > 0);
  REQUIRE(R.dashpot_pairs() > 0);
  const int n = s.parts.n, nr = n * ND;
  BlockIC0<Exec, DIM> M;
  if (domains > 1) M.set_chunk_rows(n / domains);
  REQUIRE(M.factor(R));
  REQUIRE(M.chunks() == domains);
  if (domains > 1) CHECK(M.separator_size() > 0);
  CHECK(M.shift() == 0.0);
  CHECK(M.lower_blocks() == R.active_pairs());
  auto A = hydro_test::dense_of<Exec>(R, nr);
  auto Mm = dense_factor_product<Exec, DIM>(M);
  // block pattern: diagonal blocks and every active pair block
  std::vector<char> pat((size_t)n * n, 0);
  auto kd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), R.kind);
  auto p0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.pt.p0);
  auto p1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.pt.p1);
  for (int i = 0; i < n; ++i) pat[(size_t)i * n + i] = 1;
  for (int k = 0; k < s.pt.npairs; ++k)
    if (kd(k) != PairNone) pat[(size_t)p0(k) * n + p1(k)] = pat[(size_t)p1(k) * n + p0(k)] = 1;
  double amax = 0, on_pat = 0, off_pat = 0;
  for (double v : A) amax = std::max(amax, std::fabs(v));
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < nr; ++c) {
      const double d = std::fabs(A[(size_t)r * nr + c] - Mm[(size_t)r * nr + c]);
      if (pat[(size_t)(r / ND) * n + c / ND]) on_pat = std::max(on_pat, d);
      else off_pat = std::max(off_pat, d);
    }
  INFO("max |A - M| on the pattern " << on_pat << ", off it " << off_pat << ", max |A| " << amax);
  CHECK(on_pat <= 1e-10 * amax);
  CHECK(off_pat > 1e-6 * amax);  // the scene has cycles: IC(0) is not exact
  // the sweeps invert M: (M^-1 applied) . M = I
  auto Mi = hydro_test::dense_of<Exec>(InverseOf<Exec, DIM>{M}, nr);
  double err = 0;
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < nr; ++c) {
      double v = 0;
      for (int k = 0; k < nr; ++k) v += Mi[(size_t)r * nr + k] * Mm[(size_t)k * nr + c];
      err = std::max(err, std::fabs(v - (r == c ? 1.0 : 0.0)));
    }
  INFO("max |M^-1 M - I| = " << err);
  CHECK(err < 1e-9);
  // M^-1 is symmetric (a requirement of PCG)
  CHECK(relative_asymmetry(Mi, nr) <= 1e-10);
}

// Random right-hand sides; PCG with IC(0) against the dense solve and block Jacobi.
template <class Exec, int DIM>
void ic0_pcg() {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  auto s = hydro_test::jittered_scene<Exec>(DIM, 31 + DIM);
  auto R = hydro_test::operator_of<Exec, DIM>(s);
  BlockIC0<Exec, DIM> M;
  REQUIRE(M.factor(R));
  const int nr = s.parts.n * ND;
  auto A = hydro_test::dense_of<Exec>(R, nr);
  MultiVec<Mem> b("b", nr, 2), x("x", nr, 2), xj("xj", nr, 2);
  std::vector<double> x0, x1;
  REQUIRE(hydro_test::dense_solutions(A, hydro_test::fill_random(b, 17), x0, x1));
  CGWorkspace<Exec> ws;
  IC0PreconditionedOperator<Exec, DIM> op{R, M};
  auto ric = pcg_solve<Exec>(op, b, x, 2, 1e-12, 10000, ws);
  auto rbj = pcg_solve<Exec>(R, b, xj, 2, 1e-12, 10000, ws);
  INFO("IC(0) iterations " << ric.iterations[0] << "/" << ric.iterations[1] << ", block Jacobi "
                           << rbj.iterations[0] << "/" << rbj.iterations[1]);
  REQUIRE(ric.converged);
  REQUIRE(rbj.converged);
  CHECK(ric.max_iterations() < rbj.max_iterations());
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  CHECK(hydro_test::rel_error(hx, 0, x0) < 1e-9);
  CHECK(hydro_test::rel_error(hx, 1, x1) < 1e-9);
}

// A chain of spheres along x: the pair graph is a path, IC(0) has no fill to drop and is the
// exact Cholesky factorisation, so PCG converges in one iteration.
template <class Exec, int DIM>
void ic0_exact_on_chain() {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  const int n = 8;
  std::vector<double> pos, rad;
  double x = 1;
  unsigned long long sd = 3;
  for (int i = 0; i < n; ++i) {
    const double a = i % 2 ? 1.4 : 1.0;
    if (i > 0) x += rad.back() + a + (i == 3 ? -0.01 : 0.02 + 0.1 * hydro_test::urand(sd));
    pos.insert(pos.end(), {x, DIM == 3 ? 20.0 : 0.0, 20.0 + 0.3 * (hydro_test::urand(sd) - 0.5)});
    rad.push_back(a);
  }
  auto s = hydro_test::make_scene<Exec>(DIM, pos, rad, 60, 40, 40, 0.0);
  auto R = hydro_test::operator_of<Exec, DIM>(s);
  REQUIRE(R.active_pairs() == n - 1);
  BlockIC0<Exec, DIM> M;
  REQUIRE(M.factor(R));
  const int nr = n * ND;
  MultiVec<Mem> b("b", nr, 2), xv("x", nr, 2);
  auto hb = Kokkos::create_mirror_view(b);
  for (int r = 0; r < nr; ++r) {
    hb(r, 0) = hydro_test::urand(sd) - 0.5;
    hb(r, 1) = hydro_test::urand(sd) - 0.5;
  }
  Kokkos::deep_copy(b, hb);
  CGWorkspace<Exec> ws;
  IC0PreconditionedOperator<Exec, DIM> op{R, M};
  auto res = pcg_solve<Exec>(op, b, xv, 2, 1e-11, 100, ws);
  CHECK(res.converged);
  CHECK(res.max_iterations() == 1);
}
// z = M^-1 b on the host, M the block IC(0) factor of the jittered scene `seed` (in 4 domains
// or 1), b random (hydro_test::fill_random(b, bseed)); with `fused`, apply_dot and its r.z.
struct Preconditioned {
  std::vector<double> z;
  double rz[2] = {0, 0};
  int chunks = 0;
};
template <class Exec, int DIM>
Preconditioned preconditioned(unsigned long long seed, unsigned long long bseed, bool three_chunks, bool fused) {
  using Mem = typename Exec::memory_space;
  auto s = hydro_test::jittered_scene<Exec>(DIM, seed);
  auto R = hydro_test::operator_of<Exec, DIM>(s);
  const int n = s.parts.n, nr = n * DimTraits<DIM>::ndof;
  BlockIC0<Exec, DIM> M;
  if (three_chunks) M.set_chunk_rows(n / 4);
  REQUIRE(M.factor(R));
  MultiVec<Mem> b("b", nr, 2), z("z", nr, 2);
  hydro_test::fill_random(b, bseed);
  Preconditioned out;
  if (fused) M.apply_dot(b, z, 2, out.rz);
  else M.apply(b, z, 2);
  auto hz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), z);
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < 2; ++c) out.z.push_back(hz(r, c));
  out.chunks = M.chunks();
  return out;
}
}  // namespace

BACKEND_TEST_CASE("block IC(0): M equals R on the block pattern and the sweeps invert M", "[hydro][ic0]") {
  ic0_defining_property<Exec, 2>();
  ic0_defining_property<Exec, 3>();
}

BACKEND_TEST_CASE("block IC(0) in 2 and 4 domains: M equals R on the block pattern and the sweeps invert M",
                  "[hydro][ic0]") {
  ic0_defining_property<Exec, 2>(2);
  ic0_defining_property<Exec, 2>(4);
  ic0_defining_property<Exec, 3>(2);
}

BACKEND_TEST_CASE("block IC(0) PCG matches a dense solve in fewer iterations than block Jacobi", "[hydro][ic0]") {
  ic0_pcg<Exec, 2>();
  ic0_pcg<Exec, 3>();
}

BACKEND_TEST_CASE("block IC(0) is exact on a chain (no fill-in)", "[hydro][ic0]") {
  ic0_exact_on_chain<Exec, 2>();
  ic0_exact_on_chain<Exec, 3>();
}

// Serial vs the default space: bitwise on host backends, 1e-12 relative on a GPU (tests/test_backend_tol.hpp)
TEST_CASE("block IC(0): Serial and the default space give the same preconditioned vector", "[hydro][ic0][backend]") {
  using D = Kokkos::DefaultExecutionSpace;
  const auto d = preconditioned<D, 3>(5, 8, false, false), s = preconditioned<Kokkos::Serial, 3>(5, 8, false, false);
  lfdem_test::MaxDiff md;
  for (size_t k = 0; k < d.z.size(); ++k) md.add(d.z[k], s.z[k]);
  INFO(D::name() << ": " << md.unequal << " entries differ, max |diff| " << md.diff << " of max " << md.scale);
  CHECK(md.ok<D>());
}

BACKEND_TEST_CASE("block IC(0) in domains: every coupling kept, the same answer in about as many iterations",
                  "[hydro][ic0]") {
  using Mem = typename Exec::memory_space;
  auto s = hydro_test::jittered_scene<Exec>(2, 41);
  auto R = hydro_test::operator_of<Exec, 2>(s);
  const int n = s.parts.n, nr = n * 3;
  BlockIC0<Exec, 2> M1, M4;
  M4.set_chunk_rows(n / 4);
  REQUIRE(M1.factor(R));
  REQUIRE(M4.factor(R));
  CHECK(M1.chunks() == 1);
  CHECK(M1.separator_size() == 0);
  CHECK(M4.chunks() == 4);
  CHECK(M4.lower_blocks() == M1.lower_blocks());  // nothing left out between domains
  // the separator: exactly the particles with an active pair into a lower-numbered domain
  {
    auto sep = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), M4.sep);
    auto kd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), R.kind);
    auto p0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.pt.p0);
    auto p1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.pt.p1);
    auto dom = [&](int i) { return (int)(((long long)i * 4) / n); };
    std::vector<int> want(n, 0);
    for (int k = 0; k < s.pt.npairs; ++k) {
      if (kd(k) == PairNone) continue;
      const int i = p0(k), j = p1(k);
      if (dom(i) < dom(j)) want[j] = 1;
      if (dom(j) < dom(i)) want[i] = 1;
    }
    int nw = 0, bad = 0;
    for (int i = 0; i < n; ++i) {
      nw += want[i];
      bad += want[i] != sep(i);
    }
    CHECK(bad == 0);
    CHECK(M4.separator_size() == nw);
    REQUIRE(nw > 0);
  }
  MultiVec<Mem> b("b", nr, 2), x1("x1", nr, 2), x4("x4", nr, 2), xj("xj", nr, 2);
  auto hb = hydro_test::fill_random(b, 23);
  CGWorkspace<Exec> ws;
  auto r1 = pcg_solve<Exec>(IC0PreconditionedOperator<Exec, 2>{R, M1}, b, x1, 2, 1e-12, 10000, ws);
  auto r4 = pcg_solve<Exec>(IC0PreconditionedOperator<Exec, 2>{R, M4}, b, x4, 2, 1e-12, 10000, ws);
  auto rj = pcg_solve<Exec>(R, b, xj, 2, 1e-12, 10000, ws);
  INFO("iterations IC(0) 1 domain " << r1.max_iterations() << ", 4 domains " << r4.max_iterations()
                                    << ", block Jacobi " << rj.max_iterations());
  REQUIRE(r1.converged);
  REQUIRE(r4.converged);
  CHECK(r4.max_iterations() < rj.max_iterations());
  CHECK(r4.max_iterations() <= 1.5 * r1.max_iterations());
  auto h1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x1);
  auto h4 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x4);
  double e = 0, nn = 0;
  for (int r = 0; r < nr; ++r) {
    e += (h1(r, 0) - h4(r, 0)) * (h1(r, 0) - h4(r, 0));
    nn += h1(r, 0) * h1(r, 0);
  }
  CHECK(std::sqrt(e / nn) < 1e-9);
  // the fused r.z equals a plain dot product
  MultiVec<Mem> z("z", nr, 2);
  double rz[2];
  M4.apply_dot(b, z, 2, rz);
  auto hz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), z);
  double d0 = 0;
  for (int r = 0; r < nr; ++r) d0 += hb(r, 0) * hz(r, 0);
  CHECK(rz[0] == Approx(d0).epsilon(1e-12));
}

// the same preconditioned vector and r.z on Serial and on the default space (bitwise on host
// backends)
TEST_CASE("block IC(0) in domains: Serial = default space", "[hydro][ic0][backend]") {
  using D = Kokkos::DefaultExecutionSpace;
  const auto d = preconditioned<D, 2>(41, 23, true, true), s = preconditioned<Kokkos::Serial, 2>(41, 23, true, true);
  REQUIRE(d.chunks == 4);
  REQUIRE(s.chunks == 4);
  lfdem_test::MaxDiff md, mr;
  for (size_t k = 0; k < d.z.size(); ++k) md.add(d.z[k], s.z[k]);
  INFO(D::name() << ": " << md.unequal << " entries differ, max |diff| " << md.diff << " of max " << md.scale);
  CHECK(md.ok<D>());
  mr.add(d.rz[0], s.rz[0]);
  mr.add(d.rz[1], s.rz[1]);
  INFO("r.z " << d.rz[0] << " " << d.rz[1] << " vs Serial " << s.rz[0] << " " << s.rz[1]);
  CHECK(mr.ok<D>());
}

// IC(0) breakdown. numeric(R, alpha) with alpha = kAlpha < 0 factors A + alpha diag(A) on the pattern,
// whose IC(0) breaks down at some pivots: without local pivots the factorisation fails;
// with them (the default) each failing pivot block becomes its row's own A_ii, and the
// preconditioner is SPD (M^-1 symmetric, PCG converges to the dense solution of R).
// factor() itself replaces no pivot where the unshifted IC(0) succeeds (M = R on the pattern:
// the tests above).
template <class Exec, int DIM>
void ic0_local_pivots(int domains, double kAlpha) {
  using Mem = typename Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  auto s = hydro_test::jittered_scene<Exec>(DIM, 41 + DIM);
  auto R = hydro_test::operator_of<Exec, DIM>(s);
  const int n = s.parts.n, nr = n * ND;
  BlockIC0<Exec, DIM> M;
  if (domains > 1) M.set_chunk_rows(n / domains);
  REQUIRE(M.factor(R));
  CHECK(M.local_pivots() == 0);
  CHECK(M.shift() == 0.0);
  M.set_local_pivots(false);
  CHECK_FALSE(M.numeric(R, kAlpha));
  M.set_local_pivots(true);
  REQUIRE(M.numeric(R, kAlpha));
  INFO("pivots replaced: " << M.local_pivots() << " of " << n << ", domains " << M.chunks());
  CHECK(M.local_pivots() > 0);
  CHECK(M.local_pivots() < n);
  auto Mi = hydro_test::dense_of<Exec>(InverseOf<Exec, DIM>{M}, nr);
  CHECK(relative_asymmetry(Mi, nr) <= 1e-10);
  auto A = hydro_test::dense_of<Exec>(R, nr);
  MultiVec<Mem> b("b", nr, 2), x("x", nr, 2);
  std::vector<double> x0, x1;
  REQUIRE(hydro_test::dense_solutions(A, hydro_test::fill_random(b, 23), x0, x1));
  CGWorkspace<Exec> ws;
  IC0PreconditionedOperator<Exec, DIM> op{R, M};
  const auto res = pcg_solve<Exec>(op, b, x, 2, 1e-12, 10000, ws);
  REQUIRE(res.converged);
  CHECK_FALSE(res.breakdown);
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), x);
  CHECK(hydro_test::rel_error(hx, 0, x0) < 1e-9);
  CHECK(hydro_test::rel_error(hx, 1, x1) < 1e-9);
}

BACKEND_TEST_CASE("block IC(0) breakdown: local pivots keep M SPD in one factorisation (1, 2, 4 domains)",
                  "[hydro][ic0]") {
  // alpha -0.3: 6 of 16 pivots replaced in 2D, 11 of 27 in 3D (the scenes of this seed)
  ic0_local_pivots<Exec, 2>(1, -0.3);
  ic0_local_pivots<Exec, 2>(2, -0.3);
  ic0_local_pivots<Exec, 2>(4, -0.3);
  ic0_local_pivots<Exec, 3>(1, -0.3);
  ic0_local_pivots<Exec, 3>(2, -0.3);
}

// factor() as one host team (set_team, the default) and as Kokkos regions: the same pattern,
// separator and factor bitwise (integer sums only), on any host thread count; on Serial and on
// a device both are the Kokkos path
BACKEND_TEST_CASE("block IC(0): the factor as one host team = as Kokkos regions", "[hydro][ic0][host_team]") {
  for (int domains : {1, 2, 4}) {
    auto s = hydro_test::jittered_scene<Exec>(2, 41);
    auto R = hydro_test::operator_of<Exec, 2>(s);
    BlockIC0<Exec, 2> a, b;
    a.set_chunk_rows(s.parts.n / domains);
    b.set_chunk_rows(s.parts.n / domains);
    b.set_team(false);
    REQUIRE(a.factor(R));
    REQUIRE(b.factor(R));
    INFO(Exec::name() << " x" << Exec().concurrency() << ", " << domains << " domains");
    REQUIRE(a.chunks() == domains);
    CHECK(a.separator_size() == b.separator_size());
    CHECK((domains == 1 || a.separator_size() > 0));
    REQUIRE(a.lower_blocks() == b.lower_blocks());
    CHECK(a.lower_blocks() == R.active_pairs());  // each active pair: one lower block
    CHECK(a.shift() == b.shift());
    const int n = s.parts.n, nnz = a.lower_blocks();
    auto h = [](const auto& v) { return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v); };
    auto ao = h(a.lo_offsets), bo = h(b.lo_offsets), ac = h(a.lo_col), bc = h(b.lo_col);
    auto as = h(a.sep), bs = h(b.sep), aw = h(a.W), bw = h(b.W), ad = h(a.Dinv), bd = h(b.Dinv);
    int unequal = 0;
    for (int i = 0; i <= n; ++i) unequal += ao(i) != bo(i);
    for (int i = 0; i < n; ++i) unequal += as(i) != bs(i);
    for (int q = 0; q < nnz; ++q) unequal += ac(q) != bc(q);
    for (int q = 0; q < nnz; ++q)
      for (int x = 0; x < 3; ++x)
        for (int y = 0; y < 3; ++y) unequal += aw(q, x, y) != bw(q, x, y);
    for (int i = 0; i < n; ++i)
      for (int x = 0; x < 3; ++x)
        for (int y = 0; y < 3; ++y) unequal += ad(i, x, y) != bd(i, x, y);
    CHECK(unequal == 0);
  }
}
