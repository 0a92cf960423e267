// Motion analyses with hand-computable answers: LE pair search, cluster rotation of a rigidly
// rotating patch across the Lees-Edwards boundary, correlations of uncorrelated and of
// known-length fields, moments and PDFs of known distributions.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <map>
#include <random>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "analysis/frame_analysis.hpp"
#include "analysis/motion.hpp"

using namespace lfdem::analysis;
using lfdem::HostFrame;
using Catch::Approx;

namespace {
// docs/physics.md §2 minimum image with image counts (as Box::min_image): d = r1 - r0 + n . (ax, ay, az).
void min_image_n(double lx, double lz, double D, double& dx, double& dz, int& nx, int& nz) {
  nz = 0;
  if (dz > 0.5 * lz) { dz -= lz; dx -= D; nz = -1; }
  else if (dz < -0.5 * lz) { dz += lz; dx += D; nz = 1; }
  nx = 0;
  while (dx > 0.5 * lx) { dx -= lx; --nx; }
  while (dx < -0.5 * lx) { dx += lx; ++nx; }
}
// wrap an unwrapped 2D position into the box (docs/physics.md §2): returns crossings through the top
int wrap(double lx, double lz, double D, double& x, double& z) {
  int c = 0;
  while (z >= lz) { z -= lz; x -= D; ++c; }
  while (z < 0) { z += lz; x += D; --c; }
  x = std::fmod(x, lx);
  if (x < 0) x += lx;
  return c;
}
HostFrame empty_frame(int N, double lx, double lz, double D, double rate) {
  HostFrame f;
  f.dim = 2;
  f.N = N;
  f.lx = lx;
  f.lz = lz;
  f.shear_disp = D;
  f.shear_rate = rate;
  f.strain = 3;
  f.pos.assign(3 * N, 0);
  f.vel.assign(3 * N, 0);
  f.omega.assign(3 * N, 0);
  f.radius.assign(N, 1.0);
  return f;
}
}  // namespace

TEST_CASE("cell-list pair search equals all-pairs Lees-Edwards minimum images", "[analysis]") {
  std::mt19937 rng(7);
  for (int dim : {2, 3}) {
    const double lx = 21, ly = dim == 3 ? 17 : 0, lz = 19, D = 7.7;
    const int N = 700;
    std::uniform_real_distribution<double> ux(0, lx), uy(0, dim == 3 ? ly : 1), uz(0, lz);
    std::vector<double> pos(3 * N);
    for (int i = 0; i < N; ++i) {
      pos[3 * i] = ux(rng);
      pos[3 * i + 1] = dim == 3 ? uy(rng) : 0;
      pos[3 * i + 2] = uz(rng);
    }
    LEBox box{lx, ly, lz, D, dim == 2};
    const double rmax = 3.1;
    std::map<std::pair<int, int>, double> ref, got;
    for (int i = 0; i < N; ++i)
      for (int j = i + 1; j < N; ++j) {
        double dx = pos[3 * j] - pos[3 * i], dy = pos[3 * j + 1] - pos[3 * i + 1], dz = pos[3 * j + 2] - pos[3 * i + 2];
        box.min_image(dx, dy, dz);
        double r = std::sqrt(dx * dx + dy * dy + dz * dz);
        if (r < rmax) ref[{i, j}] = r;
      }
    int dup = 0;
    for_each_pair(box, pos, N, rmax, [&](int i, int j, double, double, double, double r) {
      dup += got.count({i, j});
      got[{i, j}] = r;
    });
    CHECK(dup == 0);
    REQUIRE(ref.size() > 500);
    CHECK(got == ref);
  }
}

TEST_CASE("a rigidly rotating patch straddling the LE boundary has Omega_C = its rotation rate", "[analysis]") {
  const double lx = 20, lz = 20, D = 7.3, rate = 0.5, W = 0.37;
  // hexagonal patch of 7 unit disks (spacing 2) centred near the top boundary
  const double cx = 5.0, cz = 19.4;
  std::vector<std::array<double, 2>> u{{cx, cz}};
  for (int k = 0; k < 6; ++k) u.push_back({cx + 2 * std::cos(k * M_PI / 3 + 0.2), cz + 2 * std::sin(k * M_PI / 3 + 0.2)});
  const int N = 7;
  HostFrame f = empty_frame(N, lx, lz, D, rate);
  int crossed = 0;
  const double V[2] = {0.11, -0.05};
  for (int i = 0; i < N; ++i) {
    double x = u[i][0], z = u[i][1];
    crossed += wrap(lx, lz, D, x, z) != 0;
    f.pos[3 * i] = x;
    f.pos[3 * i + 2] = z;
    // non-affine rigid motion about the centre: v~ = V + W (dz, 0, -dx); lab v = v~ + rate z_box
    double ddx = u[i][0] - cx, ddz = u[i][1] - cz;
    f.vel[3 * i] = V[0] + W * ddz + rate * z;
    f.vel[3 * i + 2] = V[1] - W * ddx;
    f.omega[3 * i + 1] = 0.5 * rate;
  }
  REQUIRE(crossed >= 2);  // the patch really straddles the sheared boundary
  auto add = [&](int i, int j) {
    double dx = f.pos[3 * j] - f.pos[3 * i], dz = f.pos[3 * j + 2] - f.pos[3 * i + 2];
    int nx, nz;
    min_image_n(lx, lz, D, dx, dz, nx, nz);
    REQUIRE(std::hypot(dx, dz) == Approx(2.0).margin(1e-9));
    f.c_p0.push_back(i);
    f.c_p1.push_back(j);
    f.c_state.push_back(2);
    f.c_image.insert(f.c_image.end(), {nx, 0, nz});
  };
  for (int k = 1; k <= 6; ++k) add(0, k);
  for (int k = 1; k <= 6; ++k) add(k, k % 6 + 1);
  AnalysisOptions opt;
  FrameResult r = analyze_frame(f, opt);
  REQUIRE(r.n_clusters == 1);
  REQUIRE(r.largest_cluster == 7);
  REQUIRE(r.Omega_nonaffine.size() == 1);
  CHECK(r.Omega_nonaffine[0] == Approx(W).epsilon(1e-10));
  // lab frame: the affine part adds rate * sum w dz^2 / sum w (dx^2 + dz^2) (equal weights here)
  double mx = 0, mz = 0;
  for (auto& p : u) { mx += p[0] / N; mz += p[1] / N; }
  double sz = 0, sr = 0;
  for (auto& p : u) { sz += (p[1] - mz) * (p[1] - mz); sr += (p[0] - mx) * (p[0] - mx) + (p[1] - mz) * (p[1] - mz); }
  CHECK(r.Omega_lab[0] == Approx(W + rate * sz / sr).epsilon(1e-10));
  CHECK(r.Omega_wrap[0] == 0);
  // a general-weight check of cluster_rotation: rigid rotation with unequal weights
  std::vector<double> pu{0, 0, 0, 3, 0, 1, -1, 0, 2}, vel, w{1, 1.96, 1.44};
  const double Wt = -1.3;
  for (int i = 0; i < 3; ++i) vel.insert(vel.end(), {0.4 + Wt * pu[3 * i + 2], 0, 0.2 - Wt * pu[3 * i]});
  CHECK(cluster_rotation(pu, vel, w) == Approx(Wt).epsilon(1e-12));
}

TEST_CASE("uncorrelated velocities give C(r) ~ 0 beyond r = 0", "[analysis]") {
  std::mt19937 rng(11);
  const int N = 3000;
  const double lx = 60, lz = 60, D = 13.0, rate = 0.3;
  HostFrame f = empty_frame(N, lx, lz, D, rate);
  std::uniform_real_distribution<double> ux(0, lx), uz(0, lz);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < N; ++i) {
    f.pos[3 * i] = ux(rng);
    f.pos[3 * i + 2] = uz(rng);
    f.vel[3 * i] = g(rng) + rate * f.pos[3 * i + 2];
    f.vel[3 * i + 2] = g(rng);
    f.omega[3 * i + 1] = 0.5 * rate + rate * g(rng);
  }
  AnalysisOptions opt;
  opt.from_strain = 0;
  TrajectoryAnalysis ta(opt);
  REQUIRE(ta.add(f));
  const auto& acc = ta.motion();
  int checked = 0;
  for (const RadialCorrelation* c : {&acc.Cvx, &acc.Cvz, &acc.Cw}) {
    auto C = c->C();
    for (size_t b = 0; b < C.size(); ++b) {
      if (c->count[b] < 200) continue;
      CHECK(std::fabs(C[b]) < 5.0 / std::sqrt(c->count[b]));
      ++checked;
    }
  }
  CHECK(checked > 500);
  auto s = ta.summary();
  CHECK(std::fabs(s.C_omega_near) < 0.2);
}

TEST_CASE("a field with a known correlation length gives that r0", "[analysis]") {
  // v~x = cos(k x): C(r) = <cos(k r cos(phi))>_phi = J0(k r); first zero at 2.404826 / k
  std::mt19937 rng(5);
  const int N = 4000;
  const double lx = 60, lz = 60, rate = 0.2, lambda = 20, k = 2 * M_PI / lambda;
  HostFrame f = empty_frame(N, lx, lz, 0.0, rate);
  std::uniform_real_distribution<double> ux(0, lx), uz(0, lz);
  for (int i = 0; i < N; ++i) {
    f.pos[3 * i] = ux(rng);
    f.pos[3 * i + 2] = uz(rng);
    f.vel[3 * i] = std::cos(k * f.pos[3 * i]) + rate * f.pos[3 * i + 2];
    f.vel[3 * i + 2] = std::sin(k * f.pos[3 * i + 2] + 0.3);
    f.omega[3 * i + 1] = 0.5 * rate + rate * std::cos(k * f.pos[3 * i]);  // omega' = cos(k x)
  }
  AnalysisOptions opt;
  opt.from_strain = 0;
  TrajectoryAnalysis ta(opt);
  REQUIRE(ta.add(f));
  auto s = ta.summary();
  CHECK(s.r0_vx == Approx(2.404826 / k).epsilon(0.02));
  CHECK(s.r0_vz == Approx(2.404826 / k).epsilon(0.02));
  // C_omega(r, theta) = 1/2 cos(k r cos theta): +1/2 along z, -1/2 along x at r = lambda/2
  const auto& acc = ta.motion();
  const int nt = acc.nt;
  auto at = [&](double r, double th) {
    int br = (int)(r / acc.rt_dr);
    double t = std::fmod(th + M_PI, 2 * M_PI);
    int bt = (int)(t / (2 * M_PI / nt));
    size_t cell = (size_t)br * nt + bt;
    REQUIRE(acc.rt_cnt[0][cell] > 50);
    return acc.rt_sum[0][cell] / acc.rt_cnt[0][cell];
  };
  CHECK(at(9.9, 0.01) == Approx(-0.5).margin(0.08));
  CHECK(at(9.9, M_PI / 2 + 0.01) == Approx(0.5).margin(0.08));
  CHECK(at(9.9, M_PI + 0.01) == Approx(-0.5).margin(0.08));
  // no rigid clusters in a contact-free frame: the inside-inside population is empty
  double nin = 0;
  for (double c : acc.rt_cnt[1]) nin += c;
  CHECK(nin == 0);
}

TEST_CASE("moments, PDFs and r0 of known distributions", "[analysis]") {
  std::mt19937 rng(3);
  Moments mu, mg, ml;
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> G(2.0, 0.5);
  std::exponential_distribution<double> E(1.0);
  std::bernoulli_distribution B(0.5);
  Histogram h;
  h.init(-1, 1, 20);
  for (int i = 0; i < 400000; ++i) {
    double u = U(rng);
    mu.add(u);
    h.add(u);
    mg.add(G(rng));
    ml.add(B(rng) ? E(rng) : -E(rng));  // Laplace(0,1)
  }
  CHECK(mu.stddev() == Approx(1 / std::sqrt(3.0)).epsilon(0.005));
  CHECK(mu.excess_kurtosis() == Approx(-1.2).margin(0.01));
  CHECK(mg.mean() == Approx(2.0).margin(0.005));
  CHECK(mg.stddev() == Approx(0.5).epsilon(0.005));
  CHECK(mg.excess_kurtosis() == Approx(0.0).margin(0.03));
  CHECK(ml.stddev() == Approx(std::sqrt(2.0)).epsilon(0.01));
  CHECK(ml.excess_kurtosis() == Approx(3.0).margin(0.15));
  auto p = h.pdf();
  auto e = h.err();
  double integral = 0;
  for (size_t b = 0; b < p.size(); ++b) {
    integral += p[b] * 0.1;
    CHECK(p[b] == Approx(0.5).margin(5 * e[b]));
    CHECK(e[b] == Approx(std::sqrt(400000 * 0.05 * 0.95) / (400000 * 0.1)).epsilon(0.05));
  }
  CHECK(integral == Approx(1.0).epsilon(1e-12));
  // snapshot-to-snapshot error: all samples in bin 0, then all in bin 1 -> p = (10, 0), (0, 10)
  Histogram hf;
  hf.init(0, 1, 10);
  for (int i = 0; i < 50; ++i) hf.add(0.05);
  hf.end_frame();
  CHECK(std::isnan(hf.err_frames()[0]));
  for (int i = 0; i < 70; ++i) hf.add(0.15);
  hf.end_frame();
  CHECK(hf.err_frames()[0] == Approx(5.0));  // mean 5, sample std 7.07, / sqrt(2)
  CHECK(hf.err_frames()[1] == Approx(5.0));
  CHECK(hf.err_frames()[2] == Approx(0.0).margin(1e-12));
  CHECK(hf.pdf()[0] == Approx(50.0 / 120 / 0.1));
  // r0 by linear interpolation between bin centres
  RadialCorrelation c;
  c.init(1.0, 5.0);
  c.var_sum = 1;
  c.var_n = 1;
  double vals[5] = {0.8, 0.4, -0.2, -0.1, 0.05};
  for (int b = 0; b < 5; ++b) { c.sum[b] = vals[b]; c.count[b] = 1; }
  CHECK(c.r0() == Approx(1.5 + 0.4 / 0.6).epsilon(1e-12));
  // uniform omega' in a frame: std(omega') = 1/sqrt(3), kurtosis -1.2, omega~ scaled by the rate
  const int N = 20000;
  const double rate = 0.25;
  HostFrame f = empty_frame(N, 200, 200, 0, rate);
  std::uniform_real_distribution<double> ux(0, 200);
  for (int i = 0; i < N; ++i) {
    f.pos[3 * i] = ux(rng);
    f.pos[3 * i + 2] = ux(rng);
    f.omega[3 * i + 1] = 0.5 * rate + rate * U(rng);
  }
  AnalysisOptions opt;
  opt.from_strain = 0;
  opt.correlations = false;
  TrajectoryAnalysis ta(opt);
  ta.add(f);
  auto s = ta.summary();
  CHECK(s.omega_prime_std == Approx(1 / std::sqrt(3.0)).epsilon(0.02));
  CHECK(s.omega_std == Approx(rate / std::sqrt(3.0)).epsilon(0.02));
  CHECK(s.omega_kurtosis == Approx(-1.2).margin(0.05));
  CHECK(ta.frames()[0].omega_kurtosis == Approx(-1.2).margin(0.05));
}

TEST_CASE("contact numbers and rigid fractions of a frame", "[analysis]") {
  // two non-sliding triangles joined by one sliding contact, one frictionless contact, a loner
  HostFrame f = empty_frame(8, 50, 50, 0, 1.0);
  double xy[8][2] = {{5, 5}, {7, 5}, {6, 6.732}, {15, 5}, {17, 5}, {16, 6.732}, {9, 5}, {30, 30}};
  for (int i = 0; i < 8; ++i) { f.pos[3 * i] = xy[i][0]; f.pos[3 * i + 2] = xy[i][1]; }
  int c[][3] = {{0, 1, 2}, {1, 2, 2}, {0, 2, 2}, {3, 4, 2}, {4, 5, 2}, {3, 5, 2}, {1, 6, 3}, {6, 3, 1}};
  for (auto& q : c) {
    f.c_p0.push_back(q[0]);
    f.c_p1.push_back(q[1]);
    f.c_state.push_back(q[2]);
    f.c_image.insert(f.c_image.end(), {0, 0, 0});
  }
  AnalysisOptions opt;
  FrameResult r = analyze_frame(f, opt);
  CHECK(r.n_frictional == 7);
  CHECK(r.n_sliding == 1);
  CHECK(r.Z == Approx(14.0 / 8));
  CHECK(r.Z_net == Approx(14.0 / 7));
  CHECK(r.sliding_fraction == Approx(1.0 / 7));
  CHECK(r.n_clusters == 2);
  CHECK(r.m_rig[0] == Approx(6.0 / 8));  // member
  CHECK(r.m_rig[1] == Approx(5.0 / 8));  // interior: particle 1 has a contact leaving its cluster
  CHECK(r.m_rig[2] == Approx(5.0 / 8));  // all partners rigid: 1 touches floppy 6
  CHECK(r.m_rig[3] == Approx(3.0 / 8));  // isolated clusters: only the second triangle
  REQUIRE(r.kres.size() == 1);
  CHECK(r.kres[0].k == 3);
  CHECK(r.kres[0].n_kparticles == 1);  // deg counts frictional contacts: particle 1 has 3
  // 3D: the pebble game does not apply
  HostFrame g = f;
  g.dim = 3;
  g.ly = 50;
  FrameResult r3 = analyze_frame(g, opt);
  CHECK(!r3.rigidity);
  CHECK(r3.kres.size() == 2);
}

TEST_CASE("3D frames: k>=4 / k>=5 populations, no pebble game, correlations with LE images", "[analysis]") {
  std::mt19937 rng(9);
  const int N = 1500;
  HostFrame f = empty_frame(N, 24, 24, 5.5, 0.8);
  f.dim = 3;
  f.ly = 20;
  std::uniform_real_distribution<double> ux(0, 24), uy(0, 20);
  std::normal_distribution<double> g(0, 1);
  for (int i = 0; i < N; ++i) {
    f.pos[3 * i] = ux(rng);
    f.pos[3 * i + 1] = uy(rng);
    f.pos[3 * i + 2] = ux(rng);
    f.vel[3 * i] = g(rng) + 0.8 * f.pos[3 * i + 2];
    f.vel[3 * i + 1] = g(rng);
    f.vel[3 * i + 2] = g(rng);
    f.omega[3 * i + 1] = 0.4 + 0.8 * g(rng);
  }
  // particle 0 has 5 frictional contacts, 1..5 have one each
  for (int j = 1; j <= 5; ++j) {
    f.c_p0.push_back(0);
    f.c_p1.push_back(j);
    f.c_state.push_back(2);
    f.c_image.insert(f.c_image.end(), {0, 0, 0});
  }
  AnalysisOptions opt;
  opt.from_strain = 0;
  TrajectoryAnalysis ta(opt);
  REQUIRE(ta.add(f));
  const auto& fr = ta.frames()[0];
  CHECK(!fr.rigidity);
  REQUIRE(fr.kres.size() == 2);
  CHECK(fr.kres[0].k == 4);
  CHECK(fr.kres[0].n_kparticles == 1);
  CHECK(fr.kres[1].n_kparticles == 1);
  const auto& acc = ta.motion();
  REQUIRE(acc.pop_names == std::vector<std::string>{"k4", "k5"});
  CHECK(acc.mom_in[0].n == 1);
  CHECK(acc.mom_out[1].n == N - 1);
  auto C = acc.Cvy.C();
  int finite = 0;
  for (size_t b = 0; b < C.size(); ++b)
    if (acc.Cvy.count[b] > 300) { ++finite; CHECK(std::fabs(C[b]) < 5.0 / std::sqrt(acc.Cvy.count[b])); }
  CHECK(finite > 50);
}

TEST_CASE("the pebble game refuses 3D networks", "[analysis]") {
  Network net;
  net.N = 2;
  net.lattice = Lattice::box3d(10, 10, 10, 0);
  net.ci = {0};
  net.cj = {1};
  net.ncons = {2};
  CHECK_THROWS_AS(analyze_rigidity(net), std::invalid_argument);
}
