// Neighbour-list benchmark: build time, pairs per second and pair-geometry update
// time against N, 2D and 3D, on Kokkos' default execution space with the thread count it is
// run with (and, for reference, on Serial for N <= --serial-max).
//
//   OMP_NUM_THREADS=1 OMP_PROC_BIND=false ./perf/bench_neighbor [--max N] [--csv file] [--generated]
//   OMP_NUM_THREADS=2 OMP_PROC_BIND=false ./perf/bench_neighbor ...
//
// Configurations: uniform random positions in the box of the bidisperse (1 : 1.4, equal shares)
// mixture at phi = 0.76 (2D) / 0.55 (3D) -- same density and pair count per particle as a real
// packing, without the cost of generating one; indices ordered spatially within each species as
// generate_bidisperse leaves them. --generated uses generate_bidisperse (slower for
// 10^6). Lees-Edwards offset D_x = lx/3, skin 0.3, lub_max_gap 0.5.
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "kernels/neighbor_list.hpp"
#include "src/initial_config.hpp"

using namespace lfdem;

namespace {

double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

std::uint64_t mix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

InitialConfig random_config(int dim, int N, double phi) {
  InitialConfig c;
  c.dim = dim;
  const double r = 1.4, rd = dim == 2 ? r * r : r * r * r;
  const int nl = (int)std::llround(N * (0.5 / rd) / (0.5 / rd + 0.5));
  double s = 0;
  for (int i = 0; i < N; ++i) {
    const double a = i >= N - nl ? r : 1.0;
    c.radius.push_back(a);
    c.species.push_back(i >= N - nl);
    s += dim == 2 ? a * a : a * a * a;
  }
  const double pi = 3.14159265358979323846;
  const double L = dim == 2 ? std::sqrt(pi * s / phi) : std::cbrt(4 * pi / 3 * s / phi);
  c.lx = c.lz = L;
  c.ly = dim == 3 ? L : 0;
  c.pos.resize(3 * N);
  for (int i = 0; i < N; ++i)
    for (int k = 0; k < 3; ++k) {
      const double u = (double)(mix(((std::uint64_t)i << 2) + k) >> 11) / 9007199254740992.0;
      c.pos[3 * i + k] = (dim == 2 && k == 1) ? 0.0 : u * (k == 0 ? c.lx : k == 1 ? c.ly : c.lz);
    }
  order_within_species(c, 2 * 1.4 + 0.6);  // the index order generate_bidisperse leaves
  return c;
}

struct Row {
  std::string space;
  int threads, dim, N, npairs, rebuild_reps;
  double build_s, geom_s;
};

template <class Exec, int DIM>
Row bench(const InitialConfig& c, const char* name) {
  using Mem = typename Exec::memory_space;
  const int n = c.n();
  Particles<Mem> p = upload_particles<Mem>(n, c.pos.data(), c.radius.data());
  Box b;
  b.lx = c.lx;
  b.ly = c.ly;
  b.lz = c.lz;
  b.twod = DIM == 2;
  b.shear_disp = c.lx / 3.0;
  NeighborList<Exec, DIM> nl(0.5, 0.3);
  PairTable<Mem> pt;
  nl.build(p, b, 0.0, pt);  // warm-up
  Kokkos::fence();
  std::vector<double> tb, tg;
  const double t_start = now();
  int reps = 0;
  while (reps < 3 || (now() - t_start < 1.0 && reps < 50)) {
    double t0 = now();
    nl.build(p, b, 0.0, pt);
    Kokkos::fence();
    tb.push_back(now() - t0);
    t0 = now();
    update_pair_geometry<Exec, DIM>(p, b, pt);
    Kokkos::fence();
    tg.push_back(now() - t0);
    ++reps;
  }
  std::sort(tb.begin(), tb.end());
  std::sort(tg.begin(), tg.end());
  Row r;
  r.space = name;
  r.threads = Exec().concurrency();
  r.dim = DIM;
  r.N = n;
  r.npairs = pt.npairs;
  r.rebuild_reps = reps;
  r.build_s = tb[tb.size() / 2];
  r.geom_s = tg[tg.size() / 2];
  return r;
}

}  // namespace

int main(int argc, char* argv[]) {
  Kokkos::initialize(argc, argv);
  int rc = 0;
  {
    long nmax = 1000000, serial_max = 100000;
    std::string csv = "bench_neighbor.csv";
    bool generated = false;
    for (int i = 1; i < argc; ++i) {
      if (!std::strcmp(argv[i], "--max") && i + 1 < argc) nmax = std::atol(argv[++i]);
      else if (!std::strcmp(argv[i], "--serial-max") && i + 1 < argc) serial_max = std::atol(argv[++i]);
      else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
      else if (!std::strcmp(argv[i], "--generated")) generated = true;
    }
    std::vector<Row> rows;
    std::printf("# lfdem neighbour-list build (median of >= 3 builds), skin 0.3, D_x = lx/3\n");
    std::printf("%-8s %7s %3s %8s %10s %10s %12s %12s\n", "space", "threads", "dim", "N", "pairs",
                "build_ms", "pairs/s", "geom_ms");
    for (int dim : {2, 3}) {
      for (long N = 1000; N <= nmax; N *= 10) {
        const double phi = dim == 2 ? 0.76 : 0.55;
        InitialConfig c = generated ? generate_bidisperse(dim, (int)N, 1.4, 0.5, phi, 1)
                                    : random_config(dim, (int)N, phi);
        std::vector<Row> rr;
        if (dim == 2) rr.push_back(bench<Kokkos::DefaultExecutionSpace, 2>(c, Kokkos::DefaultExecutionSpace::name()));
        else rr.push_back(bench<Kokkos::DefaultExecutionSpace, 3>(c, Kokkos::DefaultExecutionSpace::name()));
#ifdef LFDEM_SERIAL_DIFFERENT
        if (N <= serial_max) {
          if (dim == 2) rr.push_back(bench<Kokkos::Serial, 2>(c, "Serial"));
          else rr.push_back(bench<Kokkos::Serial, 3>(c, "Serial"));
        }
#endif
        for (const Row& r : rr) {
          std::printf("%-8s %7d %3d %8d %10d %10.3f %12.4g %12.3f\n", r.space.c_str(), r.threads,
                      r.dim, r.N, r.npairs, 1e3 * r.build_s, r.npairs / r.build_s, 1e3 * r.geom_s);
          std::fflush(stdout);
          rows.push_back(r);
        }
      }
    }
    FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "cannot write %s\n", csv.c_str());
      rc = 1;
    } else {
      std::fprintf(f, "space,threads,dim,N,pairs,build_s,pairs_per_s,geometry_s,reps\n");
      for (const Row& r : rows)
        std::fprintf(f, "%s,%d,%d,%d,%d,%.6e,%.6e,%.6e,%d\n", r.space.c_str(), r.threads, r.dim, r.N,
                     r.npairs, r.build_s, r.npairs / r.build_s, r.geom_s, r.rebuild_reps);
      std::fclose(f);
      std::printf("# wrote %s\n", csv.c_str());
    }
  }
  Kokkos::finalize();
  return rc;
}
