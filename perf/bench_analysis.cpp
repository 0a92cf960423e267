// Analysis benchmark, host only, one core (no Kokkos calls).
//
//   ./perf/bench_analysis [--max N] [--csv bench_analysis.csv] [--reps 3]
//
// Networks: "jammed-like" synthetic 2D contact networks -- a triangular lattice (spacing 2,
// unit disks, periodic) with positions perturbed by 0.05 spacing, each lattice bond kept as a
// frictional contact with probability Z/6 (Z = 3.0 .. 4.0 contacts per particle; 2 constraints
// per non-sliding contact gives Z constraints against 3 dof per particle: Z = 3 is isostatic,
// 3.5 strongly over-constrained), 5 % of kept contacts sliding. Frames add random non-affine
// velocities on top of the affine flow and a Lees-Edwards offset D = lx/4 (contact images by
// the minimum image, as Box::min_image).
// Reported: (1) (3,3) pebble game with components and over-constrained contacts, N = 10^4
// (target < 1 s); (2) the whole per-frame analysis (pebble game, 4 rigid readings, Omega_C,
// k >= 3 winding percolation, C_vx, C_vz, C_omega, C_omega(r, theta), PDFs) of one N = 2000
// frame with C(r) up to half the box (target < 0.2 s); (3) scaling to N = 10^6 (C(r) up to
// 10 a_s there).
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <random>
#include <string>
#include <vector>

#include "analysis/frame_analysis.hpp"
#include "analysis/network.hpp"
#include "analysis/pebble_game.hpp"

using namespace lfdem;
using namespace lfdem::analysis;

namespace {
double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// nx x nz triangular lattice frame (nz even), contacts kept with probability Z/6.
HostFrame lattice_frame(int nx, int nz, double Z, unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::normal_distribution<double> G(0, 1);
  HostFrame f;
  f.dim = 2;
  f.N = nx * nz;
  f.lx = 2.0 * nx;
  f.lz = std::sqrt(3.0) * nz;
  f.shear_disp = 0.25 * f.lx;
  f.shear_rate = 0.7;
  f.strain = 3;
  f.pos.assign(3 * (size_t)f.N, 0);
  f.vel.assign(3 * (size_t)f.N, 0);
  f.omega.assign(3 * (size_t)f.N, 0);
  f.radius.assign(f.N, 1.0);
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      int p = j * nx + i;
      double x = 2.0 * i + (j % 2) + 0.1 * (U(rng) - 0.5), z = std::sqrt(3.0) * j + 0.05 + 0.1 * U(rng);
      x = std::fmod(x + f.lx, f.lx);
      f.pos[3 * p] = x;
      f.pos[3 * p + 2] = std::min(z, f.lz * (1 - 1e-12));
      f.vel[3 * p] = 0.1 * G(rng) + f.shear_rate * f.pos[3 * p + 2];
      f.vel[3 * p + 2] = 0.1 * G(rng);
      f.omega[3 * p + 1] = 0.5 * f.shear_rate + 0.2 * G(rng);
    }
  auto add = [&](int a, int b) {
    if (U(rng) >= Z / 6.0) return;
    double dx = f.pos[3 * b] - f.pos[3 * a], dz = f.pos[3 * b + 2] - f.pos[3 * a + 2];
    int nxi = 0, nzi = 0;
    if (dz > 0.5 * f.lz) { dz -= f.lz; dx -= f.shear_disp; nzi = -1; }
    else if (dz < -0.5 * f.lz) { dz += f.lz; dx += f.shear_disp; nzi = 1; }
    while (dx > 0.5 * f.lx) { dx -= f.lx; --nxi; }
    while (dx < -0.5 * f.lx) { dx += f.lx; ++nxi; }
    f.c_p0.push_back(a);
    f.c_p1.push_back(b);
    f.c_state.push_back(U(rng) < 0.05 ? 3 : 2);
    f.c_image.insert(f.c_image.end(), {nxi, 0, nzi});
  };
  for (int j = 0; j < nz; ++j)
    for (int i = 0; i < nx; ++i) {
      int p = j * nx + i;
      int jn = (j + 1) % nz;
      int s = j % 2;  // odd rows are shifted right by one half spacing
      add(p, j * nx + (i + 1) % nx);
      add(p, jn * nx + (i + s) % nx);
      add(p, jn * nx + (i + s - 1 + nx) % nx);
    }
  return f;
}

struct Row {
  int N = 0;
  long M = 0;
  double Z = 0;
  double t_pebble = 0, t_kcl = 0, t_frame = 0;
  int n_clusters = 0, largest = 0;
  long long redundant = 0;
  bool perc = false;
};

Row measure(int nx, int nz, double Z, int reps, bool frame, double rmax) {
  Row r;
  HostFrame f = lattice_frame(nx, nz, Z, 1234 + nx);
  Network net = frame_network(f);
  r.N = f.N;
  r.M = (long)f.c_p0.size();
  r.Z = 2.0 * r.M / r.N;
  r.t_pebble = r.t_kcl = r.t_frame = 1e30;
  for (int k = 0; k < reps; ++k) {
    double t0 = now();
    PebbleResult pg = pebble_game_33(net.N, net.ci, net.cj, net.ncons, true);
    double t1 = now();
    KClusters kc = k_neighbour_clusters(net, 3);
    double t2 = now();
    r.t_pebble = std::min(r.t_pebble, t1 - t0);
    r.t_kcl = std::min(r.t_kcl, t2 - t1);
    r.n_clusters = pg.n_clusters;
    r.largest = *std::max_element(pg.cluster_size.begin(), pg.cluster_size.end());
    r.redundant = pg.redundant;
    r.perc = kc.percolating;
    if (frame) {
      AnalysisOptions opt;
      opt.from_strain = 0;
      opt.rmax = rmax;
      MotionAccumulator acc;
      double t3 = now();
      FrameResult fr = analyze_frame(f, opt, &acc);
      double t4 = now();
      (void)fr;
      r.t_frame = std::min(r.t_frame, t4 - t3);
    }
  }
  if (!frame) r.t_frame = NAN;
  return r;
}
}  // namespace

int main(int argc, char** argv) {
  long maxN = 1000000;
  int reps = 3;
  std::string csv = "bench_analysis.csv";
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--max") && i + 1 < argc) maxN = std::atol(argv[++i]);
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::max(1, std::atoi(argv[++i]));
    else { std::fprintf(stderr, "usage: bench_analysis [--max N] [--csv file] [--reps R]\n"); return 2; }
  }
  std::vector<std::pair<std::string, Row>> rows;
  std::printf("# (1) (3,3) pebble game with components + over-constrained contacts, N = 10^4, one core\n");
  std::printf("%8s %8s %6s %10s %10s %9s %8s %10s\n", "N", "M", "Z", "pebble_s", "kclust_s", "clusters", "largest", "redundant");
  for (double Z : {3.0, 3.2, 3.5, 4.0}) {
    Row r = measure(100, 100, Z, reps, false, 0);
    std::printf("%8d %8ld %6.3f %10.4f %10.4f %9d %8d %10lld %s\n", r.N, r.M, r.Z, r.t_pebble, r.t_kcl, r.n_clusters,
                r.largest, r.redundant, r.t_pebble < 1.0 ? "(target < 1 s: ok)" : "(target < 1 s: MISSED)");
    rows.push_back({"pebble_1e4", r});
  }
  std::printf("\n# (2) whole analysis of one N = 2000 frame (C(r) to half the box), one core\n");
  {
    Row r = measure(50, 40, 3.5, reps, true, -1);
    std::printf("N = %d, M = %ld: frame analysis %.4f s %s (pebble game %.4f s)\n", r.N, r.M, r.t_frame,
                r.t_frame < 0.2 ? "(target < 0.2 s: ok)" : "(target < 0.2 s: MISSED)", r.t_pebble);
    rows.push_back({"frame_2000", r});
  }
  std::printf("\n# (3) scaling, Z = 3.5 (frame analysis with C(r) to 10 a_s)\n");
  std::printf("%8s %8s %10s %10s %10s %9s %8s %5s\n", "N", "M", "pebble_s", "kclust_s", "frame_s", "clusters", "largest", "perc");
  for (int n : {32, 100, 316, 1000}) {
    int nz = n % 2 ? n + 1 : n;
    if ((long)n * nz > maxN * 11 / 10) break;
    Row r = measure(n, nz, 3.5, n >= 1000 ? 1 : reps, true, 10.0);
    std::printf("%8d %8ld %10.4f %10.4f %10.4f %9d %8d %5d\n", r.N, r.M, r.t_pebble, r.t_kcl, r.t_frame, r.n_clusters,
                r.largest, (int)r.perc);
    rows.push_back({"scaling", r});
  }
  FILE* f = std::fopen(csv.c_str(), "w");
  if (!f) { std::fprintf(stderr, "cannot write %s\n", csv.c_str()); return 1; }
  std::fprintf(f, "kind,N,M,Z,pebble_s,kclusters_s,frame_s,n_clusters,largest,redundant,percolating\n");
  for (auto& [k, r] : rows)
    std::fprintf(f, "%s,%d,%ld,%.4f,%.6f,%.6f,%.6f,%d,%d,%lld,%d\n", k.c_str(), r.N, r.M, r.Z, r.t_pebble, r.t_kcl,
                 r.t_frame, r.n_clusters, r.largest, r.redundant, (int)r.perc);
  std::fclose(f);
  std::printf("# wrote %s\n", csv.c_str());
  return 0;
}
