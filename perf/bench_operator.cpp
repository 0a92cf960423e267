// Resistance-operator benchmark (issue 4): matrix-free apply (gather over the full CSR, two
// columns) vs the assembled KokkosSparse::CrsMatrix + spmv, block build and assembly times, and
// block-Jacobi PCG iterations, for 2D bidisperse packings at a few N.
//
//   OMP_NUM_THREADS=2 OMP_PROC_BIND=false ./perf/bench_operator [--sizes 500,2000,8000]
//       [--phi 0.76] [--reps 50] [--tol 1e-8] [--csv file]
//
// Scene: generate_bidisperse(2, N, 1.4, 0.5, phi, seed 1) (its overlaps, if any, become
// dashpot contacts), tangential lubrication delta = 1e-3, dashpots c_n = 40, c_t = ln(1/delta),
// sd = 1. PCG right-hand sides: R_FE:E^ (column 0) and a fixed pseudo-random force (column 1),
// zero initial guess.
#include <Kokkos_Core.hpp>
// Kokkos_Core before any Kokkos Kernels header
#include <KokkosSparse_spmv.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "kernels/cg.hpp"
#include "kernels/contact.hpp"
#include "kernels/neighbor_list.hpp"
#include "kernels/resistance.hpp"
#include "src/initial_config.hpp"

using namespace lfdem;

namespace {
double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

struct Row {
  int N, npairs, active, lub, dash, cg_it0, cg_it1;
  double t_build, t_mf, t_asm, t_spmv, t_cg, res0, res1;
};

template <int DIM>
Row run(int N, double phi, int reps, double tol) {
  using Exec = Kokkos::DefaultExecutionSpace;
  using Mem = Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  InitialConfig c = generate_bidisperse(DIM, N, 1.4, 0.5, phi, 1);
  Particles<Mem> p;
  p.n = c.n();
  p.pos = Vec3View<Mem>("pos", p.n);
  p.vel = Vec3View<Mem>("vel", p.n);
  p.omega = Vec3View<Mem>("om", p.n);
  p.radius = View1D<Mem>("rad", p.n);
  p.species = IView1D<Mem>("sp", p.n);
  {
    auto hp = Kokkos::create_mirror_view(p.pos);
    auto hr = Kokkos::create_mirror_view(p.radius);
    for (int i = 0; i < p.n; ++i) {
      for (int a = 0; a < 3; ++a) hp(i, a) = c.pos[3 * i + a];
      hr(i) = c.radius[i];
    }
    Kokkos::deep_copy(p.pos, hp);
    Kokkos::deep_copy(p.radius, hr);
  }
  Box box;
  box.lx = c.lx;
  box.ly = DIM == 3 ? c.ly : 0.0;
  box.lz = c.lz;
  box.twod = DIM == 2;
  NeighborList<Exec, DIM> nl(0.5);
  PairTable<Mem> pt;
  nl.build(p, box, 0.0, pt);
  ContactParams cp;
  auto hist = make_contact_history<Exec>(pt.npairs, false);
  coulomb_update<Exec, DIM>(pt, p, hist, cp);
  HydroSettings hs;
  hs.lub_model = 2;
  hs.delta = 1e-3;
  hs.sd = 1.0;
  hs.dash_cn = 40;
  hs.dash_ct = std::log(1e3);
  ResistanceOperator<Exec, DIM> R;
  Row row{};
  row.N = p.n;
  row.npairs = pt.npairs;
  R.build(p, pt, hist.state, hs);  // warm-up (allocation)
  Kokkos::fence();
  double t0 = now();
  for (int r = 0; r < reps; ++r) R.build(p, pt, hist.state, hs);
  Kokkos::fence();
  row.t_build = (now() - t0) / reps;
  row.active = R.active_pairs();
  row.lub = R.lubricated_pairs();
  row.dash = R.dashpot_pairs();
  const int nr = p.n * ND;
  MultiVec<Mem> x("x", nr, 2), y("y", nr, 2), z("z", nr, 2), b("b", nr, 2);
  {
    auto hx = Kokkos::create_mirror_view(x);
    std::uint64_t s = 12345;
    for (int r = 0; r < nr; ++r)
      for (int k = 0; k < 2; ++k) {
        s = s * 6364136223846793005ULL + 1442695040888963407ULL;
        hx(r, k) = ((s >> 11) & 0xFFFFF) / double(0xFFFFF) - 0.5;
      }
    Kokkos::deep_copy(x, hx);
  }
  R.apply(x, y, 2);
  Kokkos::fence();
  t0 = now();
  for (int r = 0; r < reps; ++r) R.apply(x, y, 2);
  Kokkos::fence();
  row.t_mf = (now() - t0) / reps;
  t0 = now();
  auto A = R.assemble();
  Kokkos::fence();
  row.t_asm = now() - t0;
  KokkosSparse::spmv("N", 1.0, A, x, 0.0, z);
  Kokkos::fence();
  t0 = now();
  for (int r = 0; r < reps; ++r) KokkosSparse::spmv("N", 1.0, A, x, 0.0, z);
  Kokkos::fence();
  row.t_spmv = (now() - t0) / reps;
  // check
  {
    auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y);
    auto hz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), z);
    double d = 0, m = 0;
    for (int r = 0; r < nr; ++r)
      for (int k = 0; k < 2; ++k) {
        d = std::max(d, std::fabs(hy(r, k) - hz(r, k)));
        m = std::max(m, std::fabs(hy(r, k)));
      }
    if (d > 1e-12 * m) std::fprintf(stderr, "WARNING: matrix-free and spmv differ by %g (max %g)\n", d, m);
  }
  // PCG
  R.hydro_rhs(b, 0, false);
  Kokkos::deep_copy(Kokkos::subview(b, Kokkos::ALL(), 1), Kokkos::subview(x, Kokkos::ALL(), 0));
  Kokkos::deep_copy(y, 0.0);
  CGWorkspace<Exec> ws;
  t0 = now();
  auto res = pcg_solve<Exec>(R, b, y, 2, tol, 100000, ws);
  Kokkos::fence();
  row.t_cg = now() - t0;
  row.cg_it0 = res.iterations[0];
  row.cg_it1 = res.iterations[1];
  row.res0 = res.residual[0];
  row.res1 = res.residual[1];
  return row;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {500, 2000, 8000};
  double phi = 0.76, tol = 1e-8;
  int reps = 50;
  std::string csv;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) {
      sizes.clear();
      std::string s = argv[++i];
      size_t pos = 0;
      while (pos < s.size()) {
        size_t q = s.find(',', pos);
        sizes.push_back(std::atoi(s.substr(pos, q - pos).c_str()));
        if (q == std::string::npos) break;
        pos = q + 1;
      }
    } else if (!std::strcmp(argv[i], "--phi") && i + 1 < argc) phi = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--tol") && i + 1 < argc) tol = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (argv[i][0] == '-' && argv[i][1] == '-') {
      std::fprintf(stderr, "usage: %s [--sizes a,b,c] [--phi x] [--reps n] [--tol t] [--csv file]\n", argv[0]);
      return 2;
    }
  }
  Kokkos::initialize(argc, argv);
  {
    std::printf("# bench_operator: 2D, %s, concurrency %d, phi %.3g, reps %d, cg tol %.1e\n",
                Kokkos::DefaultExecutionSpace::name(), Kokkos::DefaultExecutionSpace().concurrency(), phi,
                reps, tol);
    std::printf("%7s %8s %7s %6s %6s %11s %11s %11s %11s %9s %9s %9s\n", "N", "pairs", "active", "lub",
                "dash", "build[ms]", "mf_2col[ms]", "spmv_2c[ms]", "assemble[ms]", "cg_it_RP", "cg_it_rnd",
                "cg[ms]");
    FILE* f = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
    if (f)
      std::fprintf(f, "N,pairs,active,lub,dash,build_s,mf_apply_s,spmv_s,assemble_s,cg_iter_rp,cg_iter_rand,cg_s,"
                      "res_rp,res_rand\n");
    for (int N : sizes) {
      Row r = run<2>(N, phi, reps, tol);
      std::printf("%7d %8d %7d %6d %6d %11.3f %11.3f %11.3f %11.3f %9d %9d %9.1f\n", r.N, r.npairs, r.active,
                  r.lub, r.dash, 1e3 * r.t_build, 1e3 * r.t_mf, 1e3 * r.t_spmv, 1e3 * r.t_asm, r.cg_it0,
                  r.cg_it1, 1e3 * r.t_cg);
      std::fflush(stdout);
      if (f)
        std::fprintf(f, "%d,%d,%d,%d,%d,%.6e,%.6e,%.6e,%.6e,%d,%d,%.6e,%.3e,%.3e\n", r.N, r.npairs, r.active,
                     r.lub, r.dash, r.t_build, r.t_mf, r.t_spmv, r.t_asm, r.cg_it0, r.cg_it1, r.t_cg, r.res0,
                     r.res1);
    }
    if (f) std::fclose(f);
  }
  Kokkos::finalize();
  return 0;
}
