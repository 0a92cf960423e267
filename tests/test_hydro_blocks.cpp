// Pair blocks of R_FU (docs/physics.md §4.6, §5.2): symmetric PSD, rigid-body motions in the null space,
// the right rank; the 2D 3x3 form is the in-plane part of the 3D operator; R_SU = R_FE^T with
// Y^H; the right-hand side identities of docs/physics.md §4.7 and §5.2.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>
#include <algorithm>
#include <type_traits>

#include "kernels/resistance.hpp"
#include "kernels/stress.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_hydro_util.hpp"

using namespace lfdem;
using Catch::Approx;

namespace {
// two particles p0 at the centre, p1 at distance (2 + xi) abar along n
template <class Exec, int DIM>
hydro_test::Scene<Exec> pair_scene(double a0, double a1, double xi, const double n[3]) {
  const double L = 20;
  const double r = (2 + xi) * 0.5 * (a0 + a1);
  std::vector<double> pos = {10, DIM == 3 ? 10.0 : 0.0, 10, 10 + r * n[0], DIM == 3 ? 10 + r * n[1] : 0.0,
                             10 + r * n[2]};
  return hydro_test::make_scene<Exec>(DIM, pos, {a0, a1}, L, L, L, 0.0);
}
// What a 2D operator built for s gives: its dense matrix, the first column of hydro_rhs and
// the hydrodynamic stresslet sums of ncols random columns (the first affine), in one vector
template <class Exec>
std::vector<double> operator_outputs(ResistanceOperator<Exec, 2>& R, const hydro_test::Scene<Exec>& s,
                                     int ncols, unsigned long long seed) {
  using Mem = typename Exec::memory_space;
  R.build(s.parts, s.pt, IView1D<Mem>(), hydro_test::settings(2, 1.0));
  const int nr = 3 * s.parts.n;
  std::vector<double> out = hydro_test::dense_of<Exec>(R, nr);
  MultiVec<Mem> b("b", nr, 2), U("U", nr, 2);
  R.hydro_rhs(b, 0, false);
  auto hb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b);
  for (int i = 0; i < nr; ++i) out.push_back(hb(i, 0));
  hydro_test::fill_random(U, seed);
  StressColumn cols[2];
  cols[0].affine = 1;
  auto ss = stress_sums<Exec, 2>(R, U, ncols, cols, StressForces<Mem>());
  for (int c = 0; c < ncols; ++c)
    for (int k = 0; k < 6; ++k) out.push_back(ss.v[c][GroupHydro][k]);
  return out;
}
double maxabs(const std::vector<double>& v) {
  double m = 0;
  for (double x : v) m = std::max(m, std::fabs(x));
  return m;
}
}  // namespace

BACKEND_TEST_CASE("pair blocks are symmetric PSD with rigid motions in the null space (3D)", "[hydro][blocks]") {
  using Mem = typename Exec::memory_space;
  const double nn[3] = {0.48, -0.6, 0.64};  // unit
  for (double l : {1.0, 1.4, 1 / 1.4, 3.0})
    for (int mode = 0; mode < 3; ++mode) {  // 0 tangential lub, 1 normal lub, 2 dashpot
      INFO("lambda " << l << " mode " << mode);
      const double xi = mode == 2 ? -0.01 : 0.05;
      auto s = pair_scene<Exec, 3>(1.0, l, xi, nn);
      ResistanceOperator<Exec, 3> R;
      R.build(s.parts, s.pt, IView1D<Mem>(), hydro_test::settings(mode == 1 ? 1 : 2, 0.0));
      REQUIRE(R.active_pairs() == 1);
      auto M = hydro_test::dense_of<Exec>(R, 12);
      const double mx = maxabs(M);
      for (int i = 0; i < 12; ++i)
        for (int j = 0; j < 12; ++j) CHECK(std::fabs(M[i * 12 + j] - M[j * 12 + i]) <= 1e-14 * mx);
      auto ev = hydro_test::sym_eigenvalues(M, 12);
      int rank = 0;
      for (double e : ev) {
        CHECK(e >= -1e-12 * mx);
        rank += e > 1e-9 * mx ? 1 : 0;
      }
      CHECK(rank == (mode == 1 ? 1 : 5));
      // rigid motions: translations, and rotations about p0's centre with p1 at the contact
      // distance a0 + a1 (the truncated blocks use contact geometry: Y^A_12 (a0+a1) = Y^B_11 +
      // Y^B_21, so a rotation at r != a0 + a1 leaves an O(xi) residual)
      const double r = 1 + l;
      const double dr[3] = {r * nn[0], r * nn[1], r * nn[2]};
      for (int m = 0; m < 6; ++m) {
        double v[12] = {0};
        if (m < 3) {
          v[m] = 1;
          v[6 + m] = 1;
        } else {
          double w[3] = {0, 0, 0};
          w[m - 3] = 1;
          v[3 + m - 3] = 1;
          v[9 + m - 3] = 1;
          v[6] = w[1] * dr[2] - w[2] * dr[1];
          v[7] = w[2] * dr[0] - w[0] * dr[2];
          v[8] = w[0] * dr[1] - w[1] * dr[0];
        }
        for (int i = 0; i < 12; ++i) {
          double y = 0;
          for (int j = 0; j < 12; ++j) y += M[i * 12 + j] * v[j];
          CHECK(std::fabs(y) <= 1e-12 * mx);
        }
      }
    }
}

BACKEND_TEST_CASE("2D 3x3 blocks are the in-plane part of the 3D blocks", "[hydro][blocks]") {
  using Mem = typename Exec::memory_space;
  const double nn[3] = {0.8, 0.0, -0.6};
  for (double l : {1.0, 1.4, 1 / 1.4})
    for (int mode = 0; mode < 2; ++mode) {
      INFO("lambda " << l << " mode " << mode);
      const double xi = mode == 1 ? -0.02 : 0.03;
      auto s3 = pair_scene<Exec, 3>(1.0, l, xi, nn);
      auto s2 = pair_scene<Exec, 2>(1.0, l, xi, nn);
      ResistanceOperator<Exec, 3> R3;
      ResistanceOperator<Exec, 2> R2;
      R3.build(s3.parts, s3.pt, IView1D<Mem>(), hydro_test::settings(2, 1.0));
      R2.build(s2.parts, s2.pt, IView1D<Mem>(), hydro_test::settings(2, 1.0));
      auto M3 = hydro_test::dense_of<Exec>(R3, 12);
      auto M2 = hydro_test::dense_of<Exec>(R2, 6);
      const int map[6] = {0, 2, 4, 6, 8, 10};
      const double mx = maxabs(M3);
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) CHECK(std::fabs(M2[i * 6 + j] - M3[map[i] * 12 + map[j]]) <= 1e-14 * mx);
      // out-of-plane dofs decouple from the in-plane ones
      const int outp[6] = {1, 3, 5, 7, 9, 11};
      for (int i = 0; i < 6; ++i)
        for (int j = 0; j < 6; ++j) CHECK(M3[map[i] * 12 + outp[j]] == 0.0);
      auto ev = hydro_test::sym_eigenvalues(M2, 6);
      CHECK(ev[0] > 0);  // with drag: SPD
    }
}

BACKEND_TEST_CASE("R_FE:E right-hand side identities and R_SU = R_FE^T with Y^H", "[hydro][blocks]") {
  using Mem = typename Exec::memory_space;
  const double nn[3] = {0.6, 0.0, 0.8};
  // equal spheres: the X^G force equals the squeeze resistance against affine approach
  {
    auto s = pair_scene<Exec, 3>(1.0, 1.0, 0.05, nn);
    ResistanceOperator<Exec, 3> R;
    R.build(s.parts, s.pt, IView1D<Mem>(), hydro_test::settings(1, 1.0));  // normal model: X^G only
    MultiVec<Mem> b("b", 12, 2);
    R.hydro_rhs(b, 0, false);
    auto hb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b);
    double cX, cY;
    lub::gap_functions(0.05, 1e-3, cX, cY);
    const double nEn = nn[0] * nn[2];
    const double expect = 0.25 * cX * 2 * 1.0 * nEn;  // X^A_11 * 2a * nEn, along n on p0
    for (int a = 0; a < 3; ++a) {
      CHECK(hb(a, 0) == Approx(expect * nn[a]).margin(1e-12));
      CHECK(hb(6 + a, 0) == Approx(-expect * nn[a]).margin(1e-12));
    }
  }
  // symmetry: S(U):E^ summed over particles = -U . (R_FE:E^)
  for (double l : {1.0, 1.4, 1 / 1.4})
    for (int ym = 0; ym < 2; ++ym) {
      const double n3[3] = {0.36, 0.48, 0.8};
      auto s = pair_scene<Exec, 3>(1.0, l, 0.04, n3);
      ResistanceOperator<Exec, 3> R;
      auto hs = hydro_test::settings(2, 1.0);
      hs.ym_in_su = ym == 1;
      R.build(s.parts, s.pt, IView1D<Mem>(), hs);
      MultiVec<Mem> b("b", 12, 2), U("U", 12, 2);
      R.hydro_rhs(b, 0, false);
      auto hu = Kokkos::create_mirror_view(U);
      const double uu[12] = {0.3, -0.2, 0.5, 0.7, -0.4, 0.1, -0.6, 0.25, 0.05, -0.3, 0.9, -0.8};
      for (int i = 0; i < 12; ++i) hu(i, 0) = uu[i];
      Kokkos::deep_copy(U, hu);
      StressColumn cols[2];
      auto ss = stress_sums<Exec, 3>(R, U, 1, cols, StressForces<Mem>());
      auto hb = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), b);
      double uf = 0;
      for (int i = 0; i < 12; ++i) uf += uu[i] * hb(i, 0);
      const double sE = ss.v[0][GroupHydro][2];  // S:E^ = S_xz
      INFO("lambda " << l << " ym_in_su " << ym);
      if (ym == 0 || l == 1.0) {
        // Y^H: exact symmetry. Y^M for lambda = 1: the 11 and 12 entries are swapped, but the
        // box stress only sees their column sums, which coincide (docs/physics.md §4.8)
        CHECK(sE == Approx(-uf).epsilon(1e-12));
      } else {
        // Y^M (LF_DEM) breaks the symmetry for lambda != 1 (docs/physics.md §4.8 [DISC])
        CHECK(std::fabs(sE + uf) > 1e-6 * std::fabs(uf));
      }
    }
}

BACKEND_TEST_CASE("dashpot -R_dash U_inf: exact by default, LF_DEM's approximate torque on request", "[hydro][blocks]") {
  using Mem = typename Exec::memory_space;
  const double nn[3] = {0.6, 0.0, 0.8};
  for (double l : {1.0, 1.4}) {
    auto s = pair_scene<Exec, 3>(1.0, l, -0.02, nn);
    ResistanceOperator<Exec, 3> Re, Ra;
    auto hs = hydro_test::settings(2, 1.0);
    Re.build(s.parts, s.pt, IView1D<Mem>(), hs);
    hs.approx_dashpot_torque = true;
    Ra.build(s.parts, s.pt, IView1D<Mem>(), hs);
    REQUIRE(Re.dashpot_pairs() == 1);
    MultiVec<Mem> be("be", 12, 2), ba("ba", 12, 2);
    Re.hydro_rhs(be, 0, false);
    Ra.hydro_rhs(ba, 0, false);
    auto he = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), be);
    auto ha = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), ba);
    // exact: -M u_aff with the dense block and the affine field (U^inf(r) = z x^, W = y^/2)
    auto M = hydro_test::dense_of<Exec>(Re, 12);
    auto hp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.parts.pos);
    double u[12] = {hp(0, 2), 0, 0, 0, 0.5, 0, hp(1, 2), 0, 0, 0, 0.5, 0};
    for (int i = 0; i < 12; ++i) {
      double y = 0;
      for (int j = 0; j < 12; ++j) {
        // remove the drag (diagonal of the 1-body part) : only the pair block acts on U_inf
        double mij = M[i * 12 + j];
        if (i == j) mij -= (i % 6 < 3 ? (i < 6 ? 1.0 : l) : (i < 6 ? 4.0 / 3 : 4.0 / 3 * l * l * l));
        y += mij * u[j];
      }
      CHECK(he(i, 0) == Approx(-y).margin(1e-10));
    }
    // forces agree; torques agree only for equal spheres
    for (int a = 0; a < 3; ++a) {
      CHECK(ha(a, 0) == Approx(he(a, 0)).margin(1e-10));
      CHECK(ha(6 + a, 0) == Approx(he(6 + a, 0)).margin(1e-10));
    }
    double dt = 0, nt = 0;
    for (int a = 3; a < 6; ++a) {
      dt += std::fabs(ha(a, 0) - he(a, 0)) + std::fabs(ha(6 + a, 0) - he(6 + a, 0));
      nt += std::fabs(he(a, 0)) + std::fabs(he(6 + a, 0));
    }
    INFO("lambda " << l << " torque difference " << dt / nt);
    if (l == 1.0) CHECK(dt <= 1e-12 * nt);
    else CHECK(dt > 1e-3 * nt);
  }
}

BACKEND_TEST_CASE("the per-pair coefficient cache follows the pair table it was made for", "[hydro][blocks]") {
  // ResistanceOperator keeps the size-ratio coefficients of a numbered pair table
  // (PairTable::generation) until it sees another: an operator reused over tables, radii and
  // geometries gives bitwise the blocks, right-hand side and stresslets of a fresh one
  using Mem = typename Exec::memory_space;
  auto A = hydro_test::jittered_scene<Exec>(2, 11), B = hydro_test::jittered_scene<Exec>(2, 12);
  A.pt.generation = next_pair_generation();
  B.pt.generation = next_pair_generation();
  CHECK(A.pt.generation != B.pt.generation);
  auto blocks_of = [&](ResistanceOperator<Exec, 2>& R, const hydro_test::Scene<Exec>& s) {
    return operator_outputs<Exec>(R, s, 1, 5);
  };
  ResistanceOperator<Exec, 2> fa, fb, reused;
  const auto ra = blocks_of(fa, A), rb = blocks_of(fb, B);
  REQUIRE(ra.size() == rb.size());  // same particle count
  CHECK(ra != rb);
  CHECK(blocks_of(reused, A) == ra);
  CHECK(blocks_of(reused, B) == rb);  // another table: recomputed
  CHECK(blocks_of(reused, A) == ra);
  // the same table with other radii must be a new table (made by NeighborList::build): a table
  // made by hand (generation 0) is recomputed every time
  auto C = A;
  C.pt.generation = 0;
  C.parts = hydro_test::jittered_scene<Exec>(2, 11).parts;
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), C.parts.radius);
  for (int i = 0; i < C.parts.n; ++i) hr(i) = 2.2 - hr(i);  // 1.0 <-> 1.2
  Kokkos::deep_copy(C.parts.radius, hr);
  ResistanceOperator<Exec, 2> fc;
  const auto rc = blocks_of(fc, C);
  CHECK(rc != ra);
  CHECK(blocks_of(reused, C) == rc);
  CHECK(blocks_of(reused, C) == rc);
}

BACKEND_TEST_CASE("size-ratio coefficients: a table per pair of radii gives the bits of one entry per pair", "[hydro][blocks]") {
  // With few distinct radii the operator keeps one coefficient entry per ordered pair of radii
  // instead of one per pair (ResistanceOperator::coef_index): the same expressions of the same
  // radii, so blocks, right-hand side and stresslets are bitwise those of the per-pair entries;
  // a polydisperse scene (every radius its own) the same the other way round
  using Mem = typename Exec::memory_space;
  auto all_of = [&](ResistanceOperator<Exec, 2>& R, const hydro_test::Scene<Exec>& s) {
    return operator_outputs<Exec>(R, s, 2, 9);
  };
  auto bi = hydro_test::jittered_scene<Exec>(2, 21, 5);  // radii 1 and 1.2
  auto poly = hydro_test::jittered_scene<Exec>(2, 21, 5);
  {
    auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), poly.parts.radius);
    for (int i = 0; i < poly.parts.n; ++i) hr(i) *= 1.0 + 0.01 * i;  // 24 distinct radii
    Kokkos::deep_copy(poly.parts.radius, hr);
  }
  auto distinct = [](const hydro_test::Scene<Exec>& s) {
    auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.parts.radius);
    std::vector<double> v(hr.data(), hr.data() + s.parts.n);
    std::sort(v.begin(), v.end());
    return (int)(std::unique(v.begin(), v.end()) - v.begin());
  };
  REQUIRE(distinct(bi) == 2);
  REQUIRE(distinct(poly) > ResistanceOperator<Exec, 2>::kMaxRadiusClasses);
  for (auto* s : {&bi, &poly}) {
    ResistanceOperator<Exec, 2> deflt, per_pair, table;
    per_pair.set_max_radius_classes(0);
    table.set_max_radius_classes(64);
    const auto a = all_of(deflt, *s), b = all_of(per_pair, *s), c = all_of(table, *s);
    CHECK(deflt.lubricated_pairs() > 0);
    CHECK(a == b);
    CHECK(a == c);
    // the two paths hold what they should
    CHECK(per_pair.rcoef.extent(0) == (size_t)s->pt.npairs);
    const int m = distinct(*s);
    CHECK(table.rcoef.extent(0) == (size_t)(m * m));
    CHECK(deflt.rcoef.extent(0) == (size_t)(s == &bi ? 4 : s->pt.npairs));
  }
  // one operator over both scenes (radii it has not seen: counted again) gives fresh results
  ResistanceOperator<Exec, 2> fb, fp, reused;
  const auto rb = all_of(fb, bi), rp = all_of(fp, poly);
  CHECK(all_of(reused, bi) == rb);
  CHECK(all_of(reused, poly) == rp);
  CHECK(all_of(reused, bi) == rb);
  CHECK(all_of(reused, poly) == rp);
}

BACKEND_TEST_CASE("stress sums: the per-pair sums are the particles' stresslets visit by visit (host reference)", "[hydro][blocks]") {
  // stress_sums forms each pair's terms once for both particles; the reference is the
  // definition: every particle's stresslet from each of its pairs (particle alpha reads the
  // entries (alpha,1), (alpha,2) of the strain coefficients), in long double on the host.
  // Lubrication and dashpot pairs, both columns (affine / with forces), a force term of each
  // split, 2D and 3D; and the xz-only sums are bitwise the full tensor's xz.
  using Mem = typename Exec::memory_space;
  auto run = [&](auto dimc) {
    constexpr int D = decltype(dimc)::value;
    constexpr int ND = DimTraits<D>::ndof;
    auto s = hydro_test::jittered_scene<Exec>(D, 31, D == 2 ? 5 : 3);
    auto hs = hydro_test::settings(2, 1.0);
    hs.ym_in_su = D == 2;
    ResistanceOperator<Exec, D> R;
    R.build(s.parts, s.pt, IView1D<Mem>(), hs);
    REQUIRE(R.lubricated_pairs() > 0);
    REQUIRE(R.dashpot_pairs() > 0);
    const int n = s.parts.n, np = s.pt.npairs;
    MultiVec<Mem> U("U", ND * n, 2);
    auto hU = hydro_test::fill_random(U, 17);
    Vec3View<Mem> f1("f1", np), f2("f2", np);
    {
      auto h1 = Kokkos::create_mirror_view(f1), h2 = Kokkos::create_mirror_view(f2);
      unsigned long long seed = 3;
      for (int k = 0; k < np; ++k)
        for (int a = 0; a < 3; ++a) {
          h1(k, a) = hydro_test::urand(seed) - 0.5;
          h2(k, a) = hydro_test::urand(seed) - 0.5;
        }
      Kokkos::deep_copy(f1, h1);
      Kokkos::deep_copy(f2, h2);
    }
    StressForces<Mem> sf;
    sf.add(f1, GroupRepulsive, true);
    sf.add(f2, GroupContact, false);
    StressColumn cols[2];
    cols[0].affine = 1;
    cols[1].forces = 1;
    const StressSums full = stress_sums<Exec, D>(R, U, 2, cols, sf);
    const StressSums xz = stress_sums<Exec, D>(R, U, 2, cols, sf, true);
    // host copies
    auto H = [](const auto& v) { return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v); };
    auto p0 = H(s.pt.p0), p1 = H(s.pt.p1), kd = H(R.kind);
    auto nv = H(s.pt.nvec);
    auto dist = H(s.pt.dist);
    auto rad = H(s.parts.radius);
    auto sx = H(R.sx), sy = H(R.sy);
    auto D0 = H(R.d0), OF = H(R.off);
    auto h1 = H(f1), h2 = H(f2);
    long double ref[2][kNumStressGroups][6] = {};
    auto add = [](long double* t, long double w, const long double a[3], const long double b[3]) {
      t[0] += w * a[0] * b[0];
      t[1] += w * 0.5L * (a[0] * b[1] + a[1] * b[0]);
      t[2] += w * 0.5L * (a[0] * b[2] + a[2] * b[0]);
      t[3] += w * a[1] * b[1];
      t[4] += w * 0.5L * (a[1] * b[2] + a[2] * b[1]);
      t[5] += w * a[2] * b[2];
    };
    auto uw = [&](int j, int c, long double u[3], long double w[3]) {
      double du[3], dw[3];
      load_uw<D>(hU, j, c, du, dw);
      for (int a = 0; a < 3; ++a) { u[a] = du[a]; w[a] = dw[a]; }
    };
    for (int k = 0; k < np; ++k) {
      const int j0 = p0(k), j1 = p1(k);
      const long double n[3] = {nv(k, 0), nv(k, 1), nv(k, 2)}, r = dist(k);
      const long double dr[3] = {r * n[0], r * n[1], r * n[2]};
      lub::StrainCoeffs sc;
      lub::strain_coeffs(rad(j0), rad(j1), sc);
      for (int alpha = 0; alpha < 2; ++alpha) {  // the stresslet of particle j0, then j1
        const long double share = (alpha == 0 ? rad(j0) : rad(j1)) / (long double)(rad(j0) + rad(j1));
        for (int c = 0; c < 2; ++c) {
          if (cols[c].forces) {
            const long double F1[3] = {h1(k, 0), h1(k, 1), h1(k, 2)}, F2[3] = {h2(k, 0), h2(k, 1), h2(k, 2)};
            add(ref[c][GroupRepulsive], share, dr, F1);
            add(ref[c][GroupContact], 0.5L, dr, F2);
          }
          if (kd(k) == PairNone) continue;
          long double u0[3], w0[3], u1[3], w1[3];
          uw(j0, c, u0, w0);
          uw(j1, c, u1, w1);
          if (kd(k) == PairDashpot) {
            if (cols[c].affine) {
              w0[1] += 0.5L;
              w1[1] += 0.5L;
              u1[0] += dr[2];
            }
            long double x0[ND], x1[ND], f[ND];
            if (D == 3) {
              for (int a = 0; a < 3; ++a) { x0[a] = u0[a]; x0[3 + a] = w0[a]; x1[a] = u1[a]; x1[3 + a] = w1[a]; }
            } else {
              x0[0] = u0[0]; x0[1] = u0[2]; x0[2] = w0[1];
              x1[0] = u1[0]; x1[1] = u1[2]; x1[2] = w1[1];
            }
            for (int a = 0; a < ND; ++a) {
              long double t = 0;
              for (int b = 0; b < ND; ++b) t += D0(k, a, b) * x0[b] + OF(k, b, a) * x1[b];
              f[a] = -t;
            }
            const long double F[3] = {f[0], D == 3 ? f[1] : 0.0L, D == 3 ? f[2] : f[1]};
            add(ref[c][GroupContact], share, dr, F);
            continue;
          }
          const int qa = 2 * alpha;
          const long double cX = sx(k), cY = sy(k);
          const long double nu0 = n[0] * u0[0] + n[1] * u0[1] + n[2] * u0[2];
          const long double nu1 = n[0] * u1[0] + n[1] * u1[1] + n[2] * u1[2];
          long double* g = ref[c][GroupHydro];
          add(g, -(sc.XG[qa] * nu0 + sc.XG[qa + 1] * nu1) * cX, n, n);
          const long double g0 = -2 * sc.YG[qa] * cY, g1 = -2 * sc.YG[qa + 1] * cY;
          add(g, g0, n, u0);
          add(g, -g0 * nu0, n, n);
          add(g, g1, n, u1);
          add(g, -g1 * nu1, n, n);
          const double* cr = hs.ym_in_su ? sc.YM : sc.YH;
          auto wxn = [&](const long double w[3], long double o[3]) {
            o[0] = w[1] * n[2] - w[2] * n[1];
            o[1] = w[2] * n[0] - w[0] * n[2];
            o[2] = w[0] * n[1] - w[1] * n[0];
          };
          long double a0[3], a1[3];
          wxn(w0, a0);
          wxn(w1, a1);
          add(g, -2 * cr[qa] * cY, n, a0);
          add(g, -2 * cr[qa + 1] * cY, n, a1);
          if (cols[c].affine) {
            const long double En[3] = {0.5L * n[2], 0, 0.5L * n[0]}, nEn = n[0] * n[2];
            add(g, 1.5L * nEn * (sc.XM[qa] + sc.XM[qa + 1]) * cX, n, n);
            const long double ym2 = 2 * (sc.YM[qa] + sc.YM[qa + 1]) * cY;
            add(g, ym2, n, En);
            add(g, -ym2 * nEn, n, n);
          }
        }
      }
    }
    for (int c = 0; c < 2; ++c)
      for (int g : {(int)GroupHydro, (int)GroupContact, (int)GroupRepulsive}) {
        long double scale = 0;
        for (int k = 0; k < 6; ++k) scale = std::max(scale, std::fabs(ref[c][g][k]));
        for (int k = 0; k < 6; ++k) {
          INFO("dim " << D << " column " << c << " group " << g << " component " << k);
          CHECK(std::fabs(full.v[c][g][k] - ref[c][g][k]) <= 1e-12L * scale + 1e-300L);
          if (k == 2) CHECK(xz.v[c][g][k] == full.v[c][g][k]);
          else CHECK(std::isnan(xz.v[c][g][k]));
        }
      }
    CHECK(std::fabs(ref[0][GroupHydro][2]) > 0);
    CHECK(std::fabs(ref[1][GroupContact][2]) > 0);
  };
  run(std::integral_constant<int, 2>());
  run(std::integral_constant<int, 3>());
}

// build() as one host team (set_team, the default) and as Kokkos regions: the same kinds,
// counts, diagonal blocks, inverses and row copy, bitwise, on any host thread count. A fresh
// operator's first build has no row copy yet (it is grown between the two phases, after the
// team); its second build of the same scene fits (both phases in the team).
BACKEND_TEST_CASE("resistance build: one host team = Kokkos regions, with and without a grown row copy",
                  "[hydro][blocks][host_team]") {
  for (int dim : {2, 3}) {
    auto s = hydro_test::jittered_scene<Exec>(dim, 17 + dim);
    auto check = [&](auto tag) {
      constexpr int D = decltype(tag)::value;
      ResistanceOperator<Exec, D> a, b;
      b.set_team(false);
      const IView1D<typename Exec::memory_space> none;
      b.build(s.parts, s.pt, none, hydro_test::settings());
      for (int pass = 0; pass < 2; ++pass) {
        a.build(s.parts, s.pt, none, hydro_test::settings());
        INFO(Exec::name() << " x" << Exec().concurrency() << ", " << D << "D, build " << pass);
        REQUIRE(a.active_pairs() > 0);
        CHECK(a.active_pairs() == b.active_pairs());
        CHECK(a.lubricated_pairs() == b.lubricated_pairs());
        CHECK(a.dashpot_pairs() == b.dashpot_pairs());
        CHECK(a.failed_diagonal_inversions() == b.failed_diagonal_inversions());
        auto h = [](const auto& v) { return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v); };
        auto ak = h(a.kind), bk = h(b.kind), ao = h(a.rowoff), bo = h(b.rowoff), an = h(a.rownbr), bn = h(b.rownbr);
        auto ag = h(a.diag), bg = h(b.diag), ai = h(a.dinv), bi = h(b.dinv), ar = h(a.rowblk), br = h(b.rowblk);
        const int n = a.n(), np = a.npairs(), ne = ao(n);
        constexpr int ND = DimTraits<D>::ndof;
        int unequal = 0;
        for (int k = 0; k < np; ++k) unequal += ak(k) != bk(k);
        for (int i = 0; i <= n; ++i) unequal += ao(i) != bo(i);
        for (int q = 0; q < ne; ++q) {
          unequal += an(q) != bn(q);
          for (int x = 0; x < ND; ++x)
            for (int y = 0; y < ND; ++y) unequal += ar(q, x, y) != br(q, x, y);
        }
        for (int i = 0; i < n; ++i)
          for (int x = 0; x < ND; ++x)
            for (int y = 0; y < ND; ++y) unequal += ag(i, x, y) != bg(i, x, y) || ai(i, x, y) != bi(i, x, y);
        CHECK(unequal == 0);
      }
    };
    if (dim == 2) check(std::integral_constant<int, 2>{});
    else check(std::integral_constant<int, 3>{});
  }
}
