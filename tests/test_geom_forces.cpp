// Contact springs, Coulomb friction, tangential history, repulsion.
#include <Kokkos_Core.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>
#include <map>
#include <random>
#include <vector>

#include "kernels/contact.hpp"
#include "kernels/neighbor_list.hpp"
#include "kernels/terms/repulsion.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_backend_tol.hpp"

using namespace lfdem;

namespace {

template <class Mem>
Particles<Mem> make_particles(int n) {  // zero positions and radii: the caller fills them
  const std::vector<double> zero(3 * (size_t)n, 0.0);
  return upload_particles<Mem>(n, zero.data(), zero.data());
}

template <class V>
auto host(const V& v) {
  return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
}

// A dense random configuration with overlaps (jittered lattice), random velocities.
template <class Exec, int DIM>
Particles<typename Exec::memory_space> dense_system(Box& b, int nside, unsigned seed, double vscale) {
  using Mem = typename Exec::memory_space;
  const int n = DIM == 2 ? nside * nside : nside * nside * nside;
  const double spacing = 2.1;
  b.lx = b.lz = nside * spacing;
  b.ly = DIM == 3 ? nside * spacing : 0.0;
  b.twod = DIM == 2;
  b.shear_disp = 0.37 * b.lx;
  auto p = make_particles<Mem>(n);
  auto hp = Kokkos::create_mirror_view(p.pos);
  auto hv = Kokkos::create_mirror_view(p.vel);
  auto ho = Kokkos::create_mirror_view(p.omega);
  auto hr = Kokkos::create_mirror_view(p.radius);
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  int k = 0;
  for (int a = 0; a < nside; ++a)
    for (int bb = 0; bb < (DIM == 3 ? nside : 1); ++bb)
      for (int c = 0; c < nside; ++c, ++k) {
        hr(k) = (k % 3 == 0) ? 1.4 : 1.0;
        hp(k, 0) = (a + 0.5) * spacing + 0.25 * u(g);
        hp(k, 1) = DIM == 3 ? (bb + 0.5) * spacing + 0.25 * u(g) : 0.0;
        hp(k, 2) = (c + 0.5) * spacing + 0.25 * u(g);
        // wrap (z may leave the box)
        b.wrap(hp(k, 0), hp(k, 1), hp(k, 2));
        hv(k, 0) = vscale * u(g);
        hv(k, 1) = DIM == 3 ? vscale * u(g) : 0.0;
        hv(k, 2) = vscale * u(g);
        ho(k, 0) = DIM == 3 ? vscale * u(g) : 0.0;
        ho(k, 1) = vscale * u(g);
        ho(k, 2) = DIM == 3 ? vscale * u(g) : 0.0;
      }
  Kokkos::deep_copy(p.pos, hp);
  Kokkos::deep_copy(p.vel, hv);
  Kokkos::deep_copy(p.omega, ho);
  Kokkos::deep_copy(p.radius, hr);
  return p;
}

// dense_system with its pair table (neighbour list: gap 0.5, skin 0.3)
template <class Exec, int DIM>
struct DenseScene {
  using Mem = typename Exec::memory_space;
  Box b;
  Particles<Mem> p;
  PairTable<Mem> pt;
  DenseScene(int nside, unsigned seed, double vscale) {
    p = dense_system<Exec, DIM>(b, nside, seed, vscale);
    NeighborList<Exec, DIM> nl(0.5, 0.3);
    nl.build(p, b, 0.0, pt);
  }
};

ContactParams contact_params(double kn, double kt, double mu_s, double mu_d) {
  ContactParams cp;
  cp.kn = kn;
  cp.kt = kt;
  cp.mu_s = mu_s;
  cp.mu_d = mu_d;
  return cp;
}

// The contact history of s: a Coulomb update, then `steps` tangential increments (dt, shear
// rate gdot) each followed by one.
template <class Exec, int DIM>
ContactHistory<typename Exec::memory_space> sheared_history(const DenseScene<Exec, DIM>& s, const ContactParams& cp,
                                                            int steps, double dt, double gdot) {
  auto hist = make_contact_history<Exec>(s.pt.npairs, false);
  coulomb_update<Exec, DIM>(s.pt, s.p, hist, cp);
  for (int k = 0; k < steps; ++k) {
    tangential_increment<Exec, DIM>(s.pt, s.p, hist, hist.ut, hist.ur, dt, gdot, s.b, cp);
    coulomb_update<Exec, DIM>(s.pt, s.p, hist, cp);
  }
  return hist;
}

// a Vec3View on the host, row-major
template <class V>
std::vector<double> host_vector(const V& v) {
  auto h = host(v);
  std::vector<double> out;
  for (size_t i = 0; i < h.extent(0); ++i)
    for (int c = 0; c < 3; ++c) out.push_back(h(i, c));
  return out;
}

// The dense 3D system's contact springs (after a tangential increment between Coulomb
// updates) plus repulsion, gathered twice into forces and torques, and the pair forces.
struct ManyBodyForces {
  int n = 0, npairs = 0;
  std::vector<double> F, T, F2, T2, f0;
  std::vector<int> p0, p1;
};
template <class Exec>
ManyBodyForces many_body_forces() {
  using Mem = typename Exec::memory_space;
  const DenseScene<Exec, 3> s(6, 7, 0.3);
  const auto& p = s.p;
  const auto& pt = s.pt;
  const ContactParams cp = contact_params(1e4, 5e3, 0.5, 0.5);
  auto hist = sheared_history(s, cp, 1, 0.01, 0.5);
  auto pf = make_pair_forces<Exec>(pt.npairs);
  contact_spring_forces<Exec, 3>(pt, p, hist, cp, pf);
  RepulsionParams rp;
  REQUIRE(repulsive_pair_forces<Exec, 3>(pt, p, rp, pf.f0, true));
  Vec3View<Mem> F("F", p.n), T("T", p.n), F2("F2", p.n), T2("T2", p.n);
  gather_pair_forces<Exec, 3>(pt, pf.f0, pf.t0, pf.t1, F, T, false);
  gather_pair_forces<Exec, 3>(pt, pf.f0, pf.t0, pf.t1, F2, T2, false);
  ManyBodyForces m;
  m.n = p.n;
  m.npairs = pt.npairs;
  m.F = host_vector(F);
  m.T = host_vector(T);
  m.F2 = host_vector(F2);
  m.T2 = host_vector(T2);
  m.f0 = host_vector(pf.f0);
  auto p0 = host(pt.p0), p1 = host(pt.p1);
  for (int k = 0; k < pt.npairs; ++k) {
    m.p0.push_back(p0(k));
    m.p1.push_back(p1(k));
  }
  return m;
}

template <class Exec, int DIM>
void coulomb_bound_case(double mu_s, double mu_d) {
  DenseScene<Exec, DIM> s(DIM == 2 ? 10 : 5, 42, 0.5);
  auto& p = s.p;
  auto& pt = s.pt;
  const ContactParams cp = contact_params(100, 50, mu_s, mu_d);
  auto hist = sheared_history(s, cp, 0, 0.0, 0.0);
  auto pf = make_pair_forces<Exec>(pt.npairs);
  int n_sliding = 0, n_static = 0;
  const double dt = 0.02;
  for (int step = 0; step < 8; ++step) {
    tangential_increment<Exec, DIM>(pt, p, hist, hist.ut, hist.ur, dt, 0.0, s.b, cp);
    update_pair_geometry<Exec, DIM>(p, s.b, pt);
    coulomb_update<Exec, DIM>(pt, p, hist, cp);
    contact_spring_forces<Exec, DIM>(pt, p, hist, cp, pf);
    auto st = host(hist.state);
    auto fn = host(pf.fn);
    auto ft = host(pf.ft);
    auto xi = host(pt.xi);
    auto ut = host(hist.ut);
    for (int k = 0; k < pt.npairs; ++k) {
      if (xi(k) > 0) {  // open: no history
        REQUIRE(st(k) == 0);
        REQUIRE(ut(k, 0) == 0.0);
        REQUIRE(ut(k, 2) == 0.0);
        continue;
      }
      REQUIRE(st(k) >= 2);
      const double f = std::sqrt(ft(k, 0) * ft(k, 0) + ft(k, 1) * ft(k, 1) + ft(k, 2) * ft(k, 2));
      const double mumax = mu_s > mu_d ? mu_s : mu_d;
      REQUIRE(f <= mumax * fn(k) * (1 + 1e-12) + 1e-300);
      if (st(k) == 3) {
        REQUIRE(std::fabs(f - mu_d * fn(k)) <= 1e-12 * mu_d * fn(k));
        ++n_sliding;
      } else {
        ++n_static;
      }
      if (DIM == 2) REQUIRE(ft(k, 1) == 0.0);
    }
  }
  // the test exercised both branches
  CHECK(n_sliding > 0);
  CHECK(n_static > 0);
}

// Two particles in contact across the sheared boundary; returns per-particle force/torque and
// checks balance.
template <class Exec, int DIM>
void two_body_balance(bool frictional, unsigned seed) {
  using Mem = typename Exec::memory_space;
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(-1, 1);
  Box b;
  b.lx = 12;
  b.lz = 10;
  b.ly = DIM == 3 ? 11 : 0;
  b.twod = DIM == 2;
  b.shear_disp = 4.1;
  auto p = make_particles<Mem>(2);
  auto hp = Kokkos::create_mirror_view(p.pos);
  auto hr = Kokkos::create_mirror_view(p.radius);
  auto hv = Kokkos::create_mirror_view(p.vel);
  auto ho = Kokkos::create_mirror_view(p.omega);
  hr(0) = 1.0;
  hr(1) = 1.4;
  // p0 near the top; p1 is placed through the boundary at distance 2.3 (overlap 0.1)
  double n[3] = {u(g), DIM == 3 ? u(g) : 0.0, 1.0};
  const double nl_ = std::sqrt(n[0] * n[0] + n[1] * n[1] + n[2] * n[2]);
  for (double& c : n) c /= nl_;
  const double r = 2.3;
  hp(0, 0) = 6.0; hp(0, 1) = DIM == 3 ? 5.0 : 0.0; hp(0, 2) = 9.5;
  double x1 = hp(0, 0) + r * n[0], y1 = hp(0, 1) + r * n[1], z1 = hp(0, 2) + r * n[2];
  b.wrap(x1, y1, z1);  // crosses the top: z1 < lz/2 afterwards
  hp(1, 0) = x1; hp(1, 1) = y1; hp(1, 2) = z1;
  for (int i = 0; i < 2; ++i) {
    hv(i, 0) = u(g); hv(i, 2) = u(g); ho(i, 1) = u(g);
    if (DIM == 3) { hv(i, 1) = u(g); ho(i, 0) = u(g); ho(i, 2) = u(g); }
  }
  Kokkos::deep_copy(p.pos, hp);
  Kokkos::deep_copy(p.radius, hr);
  Kokkos::deep_copy(p.vel, hv);
  Kokkos::deep_copy(p.omega, ho);
  NeighborList<Exec, DIM> nlist(0.5, 0.3);
  PairTable<Mem> pt;
  nlist.build(p, b, 0.0, pt);
  REQUIRE(pt.npairs == 1);
  auto img = host(pt.image);
  REQUIRE(img(0, 2) != 0);  // through the sheared boundary
  ContactParams cp;
  cp.kn = 1000;
  cp.kt = 400;
  cp.mu_s = cp.mu_d = 1.0;
  cp.friction = frictional ? FrictionModel::Coulomb : FrictionModel::None;
  auto hist = make_contact_history<Exec>(1, false);
  coulomb_update<Exec, DIM>(pt, p, hist, cp);
  tangential_increment<Exec, DIM>(pt, p, hist, hist.ut, hist.ur, 1e-3, 0.8, b, cp);
  coulomb_update<Exec, DIM>(pt, p, hist, cp);
  auto pf = make_pair_forces<Exec>(1);
  contact_spring_forces<Exec, DIM>(pt, p, hist, cp, pf);
  RepulsionParams rp;
  rp.amplitude = 3.0;
  rp.length = 0.05;
  REQUIRE(repulsive_pair_forces<Exec, DIM>(pt, p, rp, pf.f0, true));
  Vec3View<Mem> F("F", 2), T("T", 2);
  gather_pair_forces<Exec, DIM>(pt, pf.f0, pf.t0, pf.t1, F, T, false);
  auto hF = host(F);
  auto hT = host(T);
  auto ft = host(pf.ft);
  auto st = host(hist.state);
  REQUIRE(st(0) == (frictional ? 2 : 1));
  double fmag = 0;
  for (int c = 0; c < 3; ++c) fmag += std::fabs(hF(0, c));
  REQUIRE(fmag > 1.0);
  for (int c = 0; c < 3; ++c) CHECK(std::fabs(hF(0, c) + hF(1, c)) <= 1e-14 * fmag);
  // torque about the origin with p1 at its image position r0 + r n
  const double r0[3] = {hp(0, 0), hp(0, 1), hp(0, 2)};
  const double r1[3] = {r0[0] + r * n[0], r0[1] + r * n[1], r0[2] + r * n[2]};
  auto cross = [](const double* a, const double* bb, double* o) {
    o[0] = a[1] * bb[2] - a[2] * bb[1];
    o[1] = a[2] * bb[0] - a[0] * bb[2];
    o[2] = a[0] * bb[1] - a[1] * bb[0];
  };
  double F0[3] = {hF(0, 0), hF(0, 1), hF(0, 2)}, F1[3] = {hF(1, 0), hF(1, 1), hF(1, 2)};
  double c0[3], c1[3], tot[3];
  cross(r0, F0, c0);
  cross(r1, F1, c1);
  for (int c = 0; c < 3; ++c) tot[c] = c0[c] + c1[c] + hT(0, c) + hT(1, c);
  // Spec 4.1 torques a0 n x ft, a1 n x ft leave exactly -h n x ft (h = r - a0 - a1 < 0)
  const double h = r - hr(0) - hr(1);
  double ftv[3] = {ft(0, 0), ft(0, 1), ft(0, 2)}, nxf[3];
  cross(n, ftv, nxf);
  double ftm = std::sqrt(ftv[0] * ftv[0] + ftv[1] * ftv[1] + ftv[2] * ftv[2]);
  if (frictional) REQUIRE(ftm > 0);
  const double scale = fmag * (std::fabs(r0[0]) + std::fabs(r0[1]) + std::fabs(r0[2]) + r);
  for (int c = 0; c < 3; ++c) CHECK(std::fabs(tot[c] - (-h * nxf[c])) <= 1e-13 * scale);
  if (!frictional)
    for (int c = 0; c < 3; ++c) CHECK(std::fabs(tot[c]) <= 1e-13 * scale);
  if (DIM == 2) {
    CHECK(hF(0, 1) == 0.0);
    CHECK(hT(0, 0) == 0.0);
    CHECK(hT(0, 2) == 0.0);
  }
}

}  // namespace

BACKEND_TEST_CASE("contact + repulsion forces balance, torques per physics §5.1 across the LE boundary",
                  "[geom]") {
  for (unsigned seed : {1u, 2u, 3u}) {
    two_body_balance<Exec, 2>(true, seed);
    two_body_balance<Exec, 2>(false, seed);
    two_body_balance<Exec, 3>(true, seed);
    two_body_balance<Exec, 3>(false, seed);
  }
}

BACKEND_TEST_CASE("many-body contact + repulsion forces sum to zero; gathers are deterministic",
                  "[geom]") {
  const ManyBodyForces m = many_body_forces<Exec>();
  double sum[3] = {0, 0, 0}, mag = 0;
  for (int i = 0; i < m.n; ++i)
    for (int c = 0; c < 3; ++c) {
      sum[c] += m.F[3 * i + c];
      mag += std::fabs(m.F[3 * i + c]);
      REQUIRE(m.F[3 * i + c] == m.F2[3 * i + c]);  // bitwise repeatable
      REQUIRE(m.T[3 * i + c] == m.T2[3 * i + c]);
    }
  REQUIRE(mag > 10);
  for (int c = 0; c < 3; ++c) CHECK(std::fabs(sum[c]) <= 1e-13 * mag);
  // the gather equals a host pair loop
  std::vector<double> ref(3 * m.n, 0.0);
  for (int k = 0; k < m.npairs; ++k)
    for (int c = 0; c < 3; ++c) {
      ref[3 * m.p0[k] + c] += m.f0[3 * k + c];
      ref[3 * m.p1[k] + c] -= m.f0[3 * k + c];
    }
  for (int i = 0; i < m.n; ++i)
    for (int c = 0; c < 3; ++c) CHECK(std::fabs(m.F[3 * i + c] - ref[3 * i + c]) <= 1e-12 * (1 + mag / m.n));
}

// Serial gives the same bits on host backends; within 1e-12 of the largest force on a GPU
// (FMA contraction, device exp: tests/test_backend_tol.hpp)
TEST_CASE("many-body contact + repulsion forces: Serial = the default space", "[geom][backend]") {
  using Exec = Kokkos::DefaultExecutionSpace;
  const ManyBodyForces d = many_body_forces<Exec>(), s = many_body_forces<Kokkos::Serial>();
  REQUIRE(s.npairs == d.npairs);
  lfdem_test::MaxDiff mf, mt;
  for (int i = 0; i < d.n; ++i)
    for (int c = 0; c < 3; ++c) {
      mf.add(d.F[3 * i + c], s.F[3 * i + c]);
      mt.add(d.T[3 * i + c], s.T[3 * i + c]);
    }
  INFO(Exec::name() << ": forces " << mf.unequal << " differ (max " << mf.diff << " of " << mf.scale << "), torques "
                    << mt.unequal << " (max " << mt.diff << " of " << mt.scale << ")");
  CHECK(mf.ok<Exec>());
  CHECK(mt.ok<Exec>());
}

BACKEND_TEST_CASE("Coulomb bound |f_t| <= mu f_n holds after every update", "[geom]") {
  coulomb_bound_case<Exec, 2>(0.5, 0.5);
  coulomb_bound_case<Exec, 3>(0.5, 0.5);
  coulomb_bound_case<Exec, 2>(0.8, 0.4);  // mu_s > mu_d: hysteresis
}

BACKEND_TEST_CASE("friction models: mu = 0 frictionless, infinite friction always static", "[geom]") {
  const DenseScene<Exec, 2> s(8, 5, 0.5);
  const auto& p = s.p;
  const auto& pt = s.pt;
  for (int model = 0; model < 3; ++model) {
    const double mu = model == 0 ? 0.0 : 0.1;
    ContactParams cp = contact_params(100, 50, mu, mu);
    cp.friction = model == 0 ? FrictionModel::Coulomb
                             : (model == 1 ? FrictionModel::Infinite : FrictionModel::None);
    auto hist = sheared_history(s, cp, 5, 0.05, 0.0);
    auto pf = make_pair_forces<Exec>(pt.npairs);
    contact_spring_forces<Exec, 2>(pt, p, hist, cp, pf);
    auto st = host(hist.state);
    auto xi = host(pt.xi);
    auto ft = host(pf.ft);
    auto fn = host(pf.fn);
    int ncontact = 0, above = 0;
    for (int k = 0; k < pt.npairs; ++k) {
      if (xi(k) > 0) continue;
      ++ncontact;
      const double f = std::sqrt(ft(k, 0) * ft(k, 0) + ft(k, 2) * ft(k, 2));
      if (model != 1) {
        CHECK(st(k) == 1);
        CHECK(f == 0.0);
      } else {
        CHECK(st(k) == 2);
        above += f > 0.1 * fn(k);
      }
    }
    CHECK(ncontact > 5);
    if (model == 1) CHECK(above > 0);  // infinite friction exceeds any finite Coulomb bound
  }
}

BACKEND_TEST_CASE("tangential increment uses the image velocity and the physics §5.1 surface velocity",
                  "[geom]") {
  using Mem = typename Exec::memory_space;
  // p0 below the top boundary, p1 just above the bottom, touching through the boundary along z.
  Box b;
  b.lx = 10;
  b.lz = 10;
  b.twod = true;
  b.shear_disp = 3.0;
  const double gdot = 0.6, a0 = 1.0, a1 = 1.5, dt = 1e-3;
  auto p = make_particles<Mem>(2);
  auto hp = Kokkos::create_mirror_view(p.pos);
  auto hv = Kokkos::create_mirror_view(p.vel);
  auto ho = Kokkos::create_mirror_view(p.omega);
  auto hr = Kokkos::create_mirror_view(p.radius);
  hr(0) = a0;
  hr(1) = a1;
  hp(0, 0) = 4.0; hp(0, 2) = 9.0;
  hp(1, 0) = 4.0 - 3.0; hp(1, 2) = 1.5;  // image at (4, 11.5): distance 2.5 = a0 + a1
  // affine flow in the box frame: v = gdot z, omega = gdot/2
  for (int i = 0; i < 2; ++i) {
    hv(i, 0) = gdot * hp(i, 2);
    ho(i, 1) = 0.5 * gdot;
  }
  Kokkos::deep_copy(p.pos, hp);
  Kokkos::deep_copy(p.vel, hv);
  Kokkos::deep_copy(p.omega, ho);
  Kokkos::deep_copy(p.radius, hr);
  NeighborList<Exec, 2> nl(0.5, 0.3);
  PairTable<Mem> pt;
  nl.build(p, b, 0.0, pt);
  REQUIRE(pt.npairs == 1);
  auto img = host(pt.image);
  auto xi = host(pt.xi);
  REQUIRE(img(0, 2) == 1);
  REQUIRE(std::fabs(xi(0)) < 1e-14);
  ContactParams cp;
  cp.mu_s = cp.mu_d = 1e6;
  auto hist = make_contact_history<Exec>(1, false);
  coulomb_update<Exec, 2>(pt, p, hist, cp);
  REQUIRE(host(hist.state)(0) == 2);
  tangential_increment<Exec, 2>(pt, p, hist, hist.ut, hist.ur, dt, gdot, b, cp);
  auto ut = host(hist.ut);
  // w = gdot (a0 + a1) x  - (a0 + a1)(gdot/2) (y x z) = gdot (a0 + a1)/2 x
  CHECK(std::fabs(ut(0, 0) - gdot * (a0 + a1) / 2 * dt) < 1e-15);
  CHECK(std::fabs(ut(0, 2)) < 1e-15);
  // predictor-corrector: the increment restarts from the base u_t
  Vec3View<Mem> base("base", 1);
  tangential_increment<Exec, 2>(pt, p, hist, base, hist.ur, 2 * dt, gdot, b, cp);
  ut = host(hist.ut);
  CHECK(std::fabs(ut(0, 0) - gdot * (a0 + a1) / 2 * 2 * dt) < 1e-15);
  // rigid rotation of the touching pair about p0: v_i = W x (r_i - r0), omega = W -> w = 0
  const double W = 0.9;
  hv(0, 0) = 0; hv(0, 2) = 0;
  // r1_img - r0 = (0, 0, 2.5): W y x (0,0,2.5) = (2.5 W, 0, 0)
  hv(1, 0) = 2.5 * W; hv(1, 2) = 0;
  ho(0, 1) = W; ho(1, 1) = W;
  Kokkos::deep_copy(p.vel, hv);
  Kokkos::deep_copy(p.omega, ho);
  Kokkos::deep_copy(base, 0.0);
  tangential_increment<Exec, 2>(pt, p, hist, base, hist.ur, dt, 0.0, b, cp);
  ut = host(hist.ut);
  CHECK(std::fabs(ut(0, 0)) < 1e-15);
  CHECK(std::fabs(ut(0, 2)) < 1e-15);
}

BACKEND_TEST_CASE("tangential history survives a forced rebuild unchanged (re-attached by pair key)",
                  "[geom]") {
  using Mem = typename Exec::memory_space;
  DenseScene<Exec, 3> s(6, 9, 0.5);
  auto& p = s.p;
  auto& pt = s.pt;
  auto& b = s.b;
  NeighborList<Exec, 3> nl(0.5, 0.3);
  const auto hist = sheared_history(s, contact_params(100, 50, 0.3, 0.3), 3, 0.02, 0.3);
  // old keys -> (state, ut)
  std::map<std::pair<int, int>, std::vector<double>> old;
  {
    auto p0 = host(pt.p0), p1 = host(pt.p1);
    auto st = host(hist.state);
    auto ut = host(hist.ut);
    for (int k = 0; k < pt.npairs; ++k)
      if (st(k) > 0) old[{p0(k), p1(k)}] = {(double)st(k), ut(k, 0), ut(k, 1), ut(k, 2)};
  }
  REQUIRE(old.size() > 10);
  // a rebuild with a larger skin: more pairs, every index shifts
  PairTable<Mem> old_pt = pt;
  NeighborList<Exec, 3> nl2(0.5, 0.9);
  nl2.build(p, b, 0.0, pt);
  REQUIRE(pt.npairs > old_pt.npairs);
  auto nh = reattach_contact_history<Exec>(old_pt, hist, pt, p.n, false);
  auto p0 = host(pt.p0), p1 = host(pt.p1);
  auto st = host(nh.state);
  auto ut = host(nh.ut);
  size_t found = 0;
  for (int k = 0; k < pt.npairs; ++k) {
    auto it = old.find({p0(k), p1(k)});
    if (it == old.end()) {
      CHECK(st(k) == 0);
      CHECK(ut(k, 0) == 0.0);
      continue;
    }
    ++found;
    CHECK(st(k) == (int)it->second[0]);
    CHECK(ut(k, 0) == it->second[1]);
    CHECK(ut(k, 1) == it->second[2]);
    CHECK(ut(k, 2) == it->second[3]);
  }
  CHECK(found == old.size());
  // and back to the first list (a forced rebuild of the same list): identical
  PairTable<Mem> pt2 = pt;
  nl.build(p, b, 0.0, pt);
  auto back = reattach_contact_history<Exec>(pt2, nh, pt, p.n, false);
  auto st0 = host(hist.state), stb = host(back.state);
  auto ut0 = host(hist.ut), utb = host(back.ut);
  REQUIRE(pt.npairs == old_pt.npairs);
  for (int k = 0; k < pt.npairs; ++k) {
    CHECK(stb(k) == st0(k));
    for (int c = 0; c < 3; ++c) CHECK(utb(k, c) == ut0(k, c));
  }
}

BACKEND_TEST_CASE("repulsion: physics §6 magnitude, both prefactors, cut at r_c, off = not launched",
                  "[geom]") {
  using Mem = typename Exec::memory_space;
  Box b;
  b.lx = b.lz = 30;
  b.twod = true;
  // pairs (0,1): h = 0.1, (2,3): overlap, (4,5): beyond r_c but within the skin
  const double a[6] = {1.0, 1.4, 1.0, 1.0, 1.0, 1.4};
  const double d[3] = {2.5, 1.9, 3.05};  // r_c(1, 1.4) = 3.0
  auto p = make_particles<Mem>(6);
  auto hp = Kokkos::create_mirror_view(p.pos);
  auto hr = Kokkos::create_mirror_view(p.radius);
  for (int q = 0; q < 3; ++q) {
    hp(2 * q, 0) = 3 + 10 * q; hp(2 * q, 2) = 5;
    hp(2 * q + 1, 0) = 3 + 10 * q + 0.6 * d[q]; hp(2 * q + 1, 2) = 5 + 0.8 * d[q];
    hr(2 * q) = a[2 * q];
    hr(2 * q + 1) = a[2 * q + 1];
  }
  Kokkos::deep_copy(p.pos, hp);
  Kokkos::deep_copy(p.radius, hr);
  NeighborList<Exec, 2> nl(0.5, 0.3);
  PairTable<Mem> pt;
  nl.build(p, b, 0.0, pt);
  REQUIRE(pt.npairs == 3);
  for (bool lf : {false, true}) {
    RepulsionParams rp;
    rp.amplitude = 2.0;
    rp.length = 0.05;
    rp.lfdem_prefactor = lf;
    Vec3View<Mem> f0("f0", 3);
    REQUIRE(repulsive_pair_forces<Exec, 2>(pt, p, rp, f0, false));
    auto hf = host(f0);
    auto nv = host(pt.nvec);
    for (int q = 0; q < 3; ++q) {
      const double a0 = a[2 * q], a1 = a[2 * q + 1];
      const double G = lf ? a0 * a1 / (a0 + a1) : 2 * a0 * a1 / (a0 + a1);
      const double h = d[q] - a0 - a1;
      double F = 2.0 * G * (h > 0 ? std::exp(-h / 0.05) : 1.0);
      if (q == 2) F = 0;  // beyond r_c
      for (int c = 0; c < 3; ++c) CHECK(std::fabs(hf(q, c) - (-F * nv(q, c))) < 1e-12 * (1 + F));
    }
    // h <= 0: constant A G, along -n on p0 (repulsive)
    CHECK(hf(1, 0) < 0);
  }
  RepulsionParams off;
  off.amplitude = 0;
  Vec3View<Mem> f0("f0", 3);
  Kokkos::deep_copy(f0, 123.0);
  CHECK_FALSE(repulsive_pair_forces<Exec, 2>(pt, p, off, f0, false));
  auto hf = host(f0);
  CHECK(hf(0, 0) == 123.0);
}

BACKEND_TEST_CASE("reattach_contact_history refuses an unsorted old pair table", "[geom]") {
  using Mem = typename Exec::memory_space;
  PairTable<Mem> a;
  a.npairs = 3;
  a.p0 = IView1D<Mem>("p0", 3);
  a.p1 = IView1D<Mem>("p1", 3);
  auto h0 = Kokkos::create_mirror_view(a.p0);
  auto h1 = Kokkos::create_mirror_view(a.p1);
  const int q0[3] = {0, 2, 1}, q1[3] = {1, 3, 2};  // (2,3) before (1,2): unsorted
  for (int k = 0; k < 3; ++k) { h0(k) = q0[k]; h1(k) = q1[k]; }
  Kokkos::deep_copy(a.p0, h0);
  Kokkos::deep_copy(a.p1, h1);
  auto hist = make_contact_history<Exec>(3, false);
  CHECK_THROWS(reattach_contact_history<Exec>(a, hist, a, 4, false));
  // sorted: accepted, and every pair finds itself
  h0(1) = 1; h1(1) = 2; h0(2) = 2; h1(2) = 3;
  Kokkos::deep_copy(a.p0, h0);
  Kokkos::deep_copy(a.p1, h1);
  Kokkos::deep_copy(hist.state, 2);
  auto nh = reattach_contact_history<Exec>(a, hist, a, 4, false);
  auto st = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), nh.state);
  for (int k = 0; k < 3; ++k) CHECK(st(k) == 2);
}
