// Host teams (kernels/host_team.hpp): the row loops of for_rows / reduce_rows shared by the
// members of one OpenMP region, with Kokkos Serial's reduction arithmetic; and pcg_solve_team
// (kernels/cg.hpp), a whole CG solve in one team, against pcg_solve on Serial.
#include <Kokkos_Core.hpp>
#include <catch2/catch_test_macros.hpp>
#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "kernels/cg.hpp"
#include "kernels/cg_guess.hpp"
#include "kernels/ic0.hpp"
#include "kernels/resistance.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_hydro_util.hpp"

using namespace lfdem;

namespace {
using Host = Kokkos::DefaultHostExecutionSpace;

// terms whose sum depends on the order of addition: the test fails if a team adds them in
// any other order than Serial's chunks
KOKKOS_INLINE_FUNCTION double term(int r) { return (r % 7 == 0 ? 1e16 : 1.0) * kx::sin(0.37 * r + 0.1) + 1e-3 * r; }
struct Visit {
  int* vis;
  KOKKOS_INLINE_FUNCTION void operator()(const int r) const { ++vis[r]; }
};
struct Sum1 {
  KOKKOS_INLINE_FUNCTION void operator()(const int r, double& a) const { a += term(r); }
};
struct Sum2 {
  KOKKOS_INLINE_FUNCTION void operator()(const int r, double& u0, double& u1) const {
    u0 += term(r);
    u1 += term(r) * term(r + 1);
  }
};

// for_rows and reduce_rows on the host space inside a team of nt members: every member's sums
struct TeamSums {
  std::vector<double> s0, s1, small;
  std::vector<int> visits;
};
TeamSums team_sums(int nt, int n) {
  TeamSums out;
  out.s0.assign(nt, 0);
  out.s1.assign(nt, 0);
  out.small.assign(nt, 0);
  out.visits.assign(n, 0);
  std::vector<int> ranks(nt, -1);
  const Visit visit{out.visits.data()};
  run_host_team(nt, [&]() {
    const int me = host_team_rank();
    ranks[me] = me;
    for_rows<Host>("test::team_for", n, visit);
    // a small reduction first, then the large one (the partials buffer grows inside the team)
    double t0 = 0, a = 0, b = 0;
    reduce_rows<Host>("test::team_small", 3, Sum1{}, t0);
    reduce_rows<Host>("test::team_reduce", n, Sum2{}, a, b);
    out.small[me] = t0;
    out.s0[me] = a;
    out.s1[me] = b;
  });
  for (int m = 0; m < nt; ++m) REQUIRE(ranks[m] == m);
  return out;
}
}  // namespace

TEST_CASE("host team: for_rows visits every row once, reduce_rows adds Serial's chunk sums in order",
          "[host_team]") {
#ifdef _OPENMP
  const int teams[] = {1, 2, 3, 4};
#else
  const int teams[] = {1};
#endif
  for (int n : {0, 1, 5, 64, 65, 200, 1000, 12345}) {
    double ref0 = 0, ref1 = 0, small = 0;
    reduce_rows<Kokkos::Serial>("test::serial_reduce", n, Sum2{}, ref0, ref1);
    reduce_rows<Kokkos::Serial>("test::serial_small", 3, Sum1{}, small);
    for (int nt : teams) {
      INFO("n = " << n << ", " << nt << " members");
      const TeamSums t = team_sums(nt, n);
      for (int r = 0; r < n; ++r) REQUIRE(t.visits[r] == 1);
      for (int m = 0; m < nt; ++m) {
        CHECK(t.s0[m] == ref0);  // bitwise: the same chunk sums in the same order
        CHECK(t.s1[m] == ref1);
        CHECK(t.small[m] == small);
      }
    }
  }
}

TEST_CASE("host team: fold_rows gives every member Serial's maxima, minima, counts and sums", "[host_team]") {
#ifdef _OPENMP
  const int teams[] = {1, 2, 3, 4};
#else
  const int teams[] = {1};
#endif
  const auto f = [](const int r, double& m, double& g, double& k, double& s) {
    const double v = term(r);
    if (v > m) m = v;
    if (v < g) g = v;
    if (v > 0) k += 1;
    s += v;  // order-dependent terms: bitwise only in Serial's chunk order
  };
  for (int n : {0, 1, 5, 64, 65, 200, 1000, 12345}) {
    double rm, rg, rk, rs;
    fold_rows<Kokkos::Serial>("test::serial_fold", n, f, fold_max(rm), fold_min(rg), fold_sum(rk), fold_sum(rs));
    for (int nt : teams) {
      INFO("n = " << n << ", " << nt << " members");
      std::vector<double> m(nt), g(nt), k(nt), s(nt);
      run_host_team(nt, [&]() {
        const int me = host_team_rank();
        double a = 0, b = 0, c = 0, d = 0;
        fold_rows<Host>("test::team_fold", n, f, fold_max(a), fold_min(b), fold_sum(c), fold_sum(d));
        m[me] = a, g[me] = b, k[me] = c, s[me] = d;
      });
      for (int q = 0; q < nt; ++q) {
        CHECK(m[q] == rm);
        CHECK(g[q] == rg);
        CHECK(k[q] == rk);
        CHECK(s[q] == rs);
      }
    }
  }
}

TEST_CASE("host team: an exception thrown by the members before any loop reaches the caller", "[host_team]") {
  CHECK_THROWS_AS(run_host_team(2, []() { throw std::invalid_argument("bad argument"); }), std::invalid_argument);
  // the calling thread is no team member afterwards
  CHECK(current_host_team() == nullptr);
  bool inside = false;
  run_host_team(2, [&]() {
    if (host_team_rank() == 0) inside = current_host_team() != nullptr;
  });
  CHECK(inside);
  CHECK(current_host_team() == nullptr);
}

namespace {
// pcg_solve_team on the backend under test against pcg_solve on Serial, both from the same
// scene, operator and preconditioner (IC(0) in `domains` domains, or block Jacobi)
template <class Exec, int DIM>
void team_vs_serial(int domains, bool ic0, int ncols) {
  using S = Kokkos::Serial;
  constexpr int ND = DimTraits<DIM>::ndof;
  auto se = hydro_test::jittered_scene<Exec>(DIM, 5 + DIM, DIM == 2 ? 20 : 7);
  auto ss = hydro_test::jittered_scene<S>(DIM, 5 + DIM, DIM == 2 ? 20 : 7);
  auto Re = hydro_test::operator_of<Exec, DIM>(se);
  auto Rs = hydro_test::operator_of<S, DIM>(ss);
  const int n = se.parts.n, nr = n * ND;
  BlockIC0<Exec, DIM> Me;
  BlockIC0<S, DIM> Ms;
  Me.set_chunk_rows(n / domains);
  Ms.set_chunk_rows(n / domains);
  REQUIRE(Me.factor(Re));
  REQUIRE(Ms.factor(Rs));
  REQUIRE(Me.chunks() == domains);
  MultiVec<typename Exec::memory_space> be("b", nr, 2), xe("x", nr, 2);
  MultiVec<Kokkos::HostSpace> bs("bs", nr, 2), xs("xs", nr, 2);
  auto hb = hydro_test::fill_random(be, 31);
  Kokkos::deep_copy(bs, hb);
  CGWorkspace<Exec> wse;
  CGWorkspace<S> wss;
  CGResult re, rs;
  if (ic0) {
    re = pcg_solve_team<Exec>(IC0PreconditionedOperator<Exec, DIM>{Re, Me}, be, xe, ncols, 1e-10, 1000, wse, true);
    rs = pcg_solve<S>(IC0PreconditionedOperator<S, DIM>{Rs, Ms}, bs, xs, ncols, 1e-10, 1000, wss);
  } else {
    re = pcg_solve_team<Exec>(Re, be, xe, ncols, 1e-10, 1000, wse, true);
    rs = pcg_solve<S>(Rs, bs, xs, ncols, 1e-10, 1000, wss);
  }
  INFO(Exec::name() << " x" << Exec().concurrency() << ", " << (ic0 ? "IC(0)" : "block Jacobi") << ", " << domains
                    << " domains, " << ncols << " columns: iterations " << re.iterations[0] << " "
                    << re.iterations[1] << " vs Serial " << rs.iterations[0] << " " << rs.iterations[1]);
  REQUIRE(rs.converged);
  CHECK(re.converged);
  CHECK(re.iterations[0] == rs.iterations[0]);
  CHECK(re.iterations[1] == rs.iterations[1]);
  CHECK(re.residual[0] == rs.residual[0]);
  CHECK(re.residual[1] == rs.residual[1]);
  auto hx = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), xe);
  int unequal = 0;
  for (int r = 0; r < nr; ++r)
    for (int c = 0; c < ncols; ++c) unequal += hx(r, c) != xs(r, c);
  CHECK(unequal == 0);
}
}  // namespace

// On a host backend with two or more threads this is the team itself; on one thread and on
// Serial pcg_solve_team is pcg_solve, the same arithmetic by construction
BACKEND_TEST_CASE("pcg_solve_team: bitwise the iterates of pcg_solve on Serial, any thread count",
                  "[hydro][solve][host_team]") {
  if constexpr (Kokkos::SpaceAccessibility<Exec, Kokkos::HostSpace>::accessible) {
    for (int domains : {1, 2, 4})
      for (int ncols : {1, 2}) team_vs_serial<Exec, 2>(domains, true, ncols);
    team_vs_serial<Exec, 2>(1, false, 2);
    team_vs_serial<Exec, 3>(2, true, 2);
  } else {
    SUCCEED("a device backend: pcg_solve_team is pcg_solve");
  }
}

// CGGuess inside a team (the solve phase of SimImpl::evaluate runs guess, solve and record as
// one team): every member's guess is bitwise Serial's, and a record moves the stored count
// once, not once per member (a count moved by each member made the guess combine a column it
// had not stored: the trajectory left Serial's at 1e-8 within 100 steps)
TEST_CASE("host team: CGGuess's guess and record as on Serial, the count moved once per record",
          "[host_team][hydro][solve]") {
  using S = Kokkos::Serial;
  constexpr int ND = DimTraits<2>::ndof;
  auto sc = hydro_test::jittered_scene<S>(2, 9);
  auto R = hydro_test::operator_of<S, 2>(sc);
  const int nr = sc.parts.n * ND;
  MultiVec<Kokkos::HostSpace> xs("xs", nr, 1), bs("bs", nr, 1), zero("zero", nr, 1), b("b", nr, 1);
  MultiVec<Kokkos::HostSpace> xref("xref", nr, 1), xteam("xteam", nr, 1);
  hydro_test::fill_random(b, 7);
#ifdef _OPENMP
  const int teams[] = {1, 2, 3, 4};
#else
  const int teams[] = {1};
#endif
  for (int nt : teams) {
    INFO(nt << " members");
    CGGuess<S> ref;
    CGGuess<Host> tg;
    ref.resize(nr, 3);
    tg.resize(nr, 3);
    for (int j = 0; j < 4; ++j) {
      hydro_test::fill_random(xs, 41 + j);
      R.apply(xs, bs, 1);
      const bool gr = ref.guess(b, 0, xref, 0);
      ref.record(xs, 0, bs, 0, zero, 0);
      std::vector<int> got(nt, -1);
      run_host_team(nt, [&]() {
        const bool g = tg.guess(b, 0, xteam, 0);
        tg.record(xs, 0, bs, 0, zero, 0);
        got[host_team_rank()] = g;
      });
      for (int m = 0; m < nt; ++m) REQUIRE(got[m] == (int)gr);
      REQUIRE(tg.count() == ref.count());
      REQUIRE(tg.count() == std::min(j + 1, 3));
      int unequal = 0;
      if (gr)
        for (int r = 0; r < nr; ++r) unequal += xteam(r, 0) != xref(r, 0);
      CHECK(unequal == 0);
    }
  }
}
