// Resistance-operator benchmark: matrix-free apply (gather over the full CSR, two
// columns) vs the assembled KokkosSparse::CrsMatrix + spmv, block build and assembly times, and
// PCG iterations and time with each preconditioner side by side: block Jacobi and block IC(0)
// (factorisation and sweep times too), each with the fused CG and with the Kokkos Kernels
// BLAS-1 CG (pcg_solve_kkblas) -- and point ILU(0) of the assembled matrix through Kokkos
// Kernels (spiluk symbolic + numeric, level-scheduled sptrsv, SEQLVLSCHD_TP1), the portable
// alternative the block IC(0) was chosen over -- for 2D bidisperse packings at a few N.
//
//   OMP_NUM_THREADS=2 OMP_PROC_BIND=false ./perf/bench_operator [--sizes 500,2000,8000]
//       [--phi 0.76] [--reps 50] [--tol 1e-8] [--csv file] [--generator-order]
//
// Particles are put in the Simulation's internal spatial order (src/initial_config.hpp
// spatial_order) unless --generator-order keeps the generator's (spatially random) order.
//
// Scene: generate_bidisperse(2, N, 1.4, 0.5, phi, seed 1) (its overlaps, if any, become
// dashpot contacts), tangential lubrication delta = 1e-3, dashpots c_n = 40, c_t = ln(1/delta),
// sd = 1. PCG right-hand sides: R_FE:E^ (column 0) and a fixed pseudo-random force (column 1),
// zero initial guess.
#include <Kokkos_Core.hpp>
// Kokkos_Core before any Kokkos Kernels header
#include <KokkosKernels_Handle.hpp>
#include <KokkosSparse_spiluk.hpp>
#include <KokkosSparse_spmv.hpp>
#include <KokkosSparse_sptrsv.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "kernels/cg.hpp"
#include "perf/bench_util.hpp"
#include "kernels/contact.hpp"
#include "kernels/ic0.hpp"
#include "kernels/neighbor_list.hpp"
#include "kernels/resistance.hpp"
#include "src/initial_config.hpp"

using namespace lfdem;

namespace {
// Point ILU(0) of the assembled operator via Kokkos Kernels (spiluk + sptrsv); for an SPD
// matrix with a symmetric pattern ILU(0) = IC(0) in LDU form. Rows are sorted by column first
// (assemble() writes the diagonal block first).
template <class Exec>
struct KKIlu0 {
  using Mem = typename Exec::memory_space;
  using Handle = KokkosKernels::Experimental::KokkosKernelsHandle<int, int, double, Exec, Mem, Mem>;
  using IV = Kokkos::View<int*, Mem>;
  using DV = Kokkos::View<double*, Mem>;
  Handle kh, khL, khU;
  IV Ar, Ae, Lr, Le, Ur, Ue;
  DV Av, Lv, Uv;
  MultiVec<Mem> tmp;
  int nrows = 0;
  template <class Crs>
  void symbolic(const Crs& A) {
    nrows = A.numRows();
    const int nnz = A.nnz();
    Ar = IV("Ar", nrows + 1);
    Ae = IV("Ae", nnz);
    Av = DV("Av", nnz);
    auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), A.graph.row_map);
    auto he = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), A.graph.entries);
    auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), A.values);
    auto sr = Kokkos::create_mirror_view(Ar);
    auto se = Kokkos::create_mirror_view(Ae);
    auto sv = Kokkos::create_mirror_view(Av);
    std::vector<std::pair<int, double>> row;
    for (int r = 0; r <= nrows; ++r) sr(r) = hr(r);
    for (int r = 0; r < nrows; ++r) {
      row.clear();
      for (int k = hr(r); k < hr(r + 1); ++k) row.push_back({he(k), hv(k)});
      std::sort(row.begin(), row.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
      for (int k = hr(r); k < hr(r + 1); ++k) {
        se(k) = row[k - hr(r)].first;
        sv(k) = row[k - hr(r)].second;
      }
    }
    Kokkos::deep_copy(Ar, sr);
    Kokkos::deep_copy(Ae, se);
    Kokkos::deep_copy(Av, sv);
    kh.create_spiluk_handle(KokkosSparse::Experimental::SPILUKAlgorithm::SEQLVLSCHD_TP1, nrows, nnz, nnz);
    auto h = kh.get_spiluk_handle();
    Lr = IV("Lr", nrows + 1);
    Le = IV("Le", h->get_nnzL());
    Ur = IV("Ur", nrows + 1);
    Ue = IV("Ue", h->get_nnzU());
    KokkosSparse::Experimental::spiluk_symbolic(&kh, 0, Ar, Ae, Lr, Le, Ur, Ue);
    Kokkos::fence();
    Kokkos::resize(Le, h->get_nnzL());
    Kokkos::resize(Ue, h->get_nnzU());
    Lv = DV("Lv", h->get_nnzL());
    Uv = DV("Uv", h->get_nnzU());
    khL.create_sptrsv_handle(KokkosSparse::Experimental::SPTRSVAlgorithm::SEQLVLSCHD_TP1, nrows, true);
    khU.create_sptrsv_handle(KokkosSparse::Experimental::SPTRSVAlgorithm::SEQLVLSCHD_TP1, nrows, false);
    KokkosSparse::Experimental::sptrsv_symbolic(&khL, Lr, Le);
    KokkosSparse::Experimental::sptrsv_symbolic(&khU, Ur, Ue);
    tmp = MultiVec<Mem>("tmp", nrows, 2);
  }
  void numeric() { KokkosSparse::Experimental::spiluk_numeric(&kh, 0, Ar, Ae, Av, Lr, Le, Lv, Ur, Ue, Uv); }
  int levels() { return kh.get_spiluk_handle()->get_num_levels(); }
  // as a pcg_solve operator's preconditioner
  void solve(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) {
    for (int c = 0; c < ncols; ++c) {
      auto rc = Kokkos::subview(r, Kokkos::ALL(), c);
      auto tc = Kokkos::subview(tmp, Kokkos::ALL(), c);
      auto zc = Kokkos::subview(z, Kokkos::ALL(), c);
      KokkosSparse::Experimental::sptrsv_solve(&khL, Lr, Le, Lv, rc, tc);
      KokkosSparse::Experimental::sptrsv_solve(&khU, Ur, Ue, Uv, tc, zc);
    }
  }
};
template <class Exec, int DIM>
struct KKIlu0Op {
  using Mem = typename Exec::memory_space;
  const ResistanceOperator<Exec, DIM>& R;
  KKIlu0<Exec>& M;
  void apply(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int ncols) const { R.apply(x, y, ncols); }
  void precondition(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const { M.solve(r, z, ncols); }
};

using lfdem_bench::mean_seconds;
using lfdem_bench::now;

struct Row {
  int N, npairs, active, lub, dash, cg_it0, cg_it1;
  double t_build, t_mf, t_asm, t_spmv, t_cg, res0, res1;
  int ic_it0, ic_it1;
  double t_ic_factor, t_ic_apply, t_cg_ic, t_cg_kk, t_cg_ic_kk, t_prec_bj;
  int kk_it0, kk_it1, kk_levels;
  double t_kk_sym, t_kk_num, t_kk_apply, t_cg_kkilu;
};

template <int DIM>
Row run(int N, double phi, int reps, double tol, bool spatial) {
  using Exec = Kokkos::DefaultExecutionSpace;
  using Mem = Exec::memory_space;
  constexpr int ND = DimTraits<DIM>::ndof;
  InitialConfig c = generate_bidisperse(DIM, N, 1.4, 0.5, phi, 1);
  if (spatial) c = reordered(c, spatial_order(c, 2 * 1.4));  // the Simulation's internal order
  Particles<Mem> p = lfdem_bench::particles_from_config<Mem>(c);
  const Box box = lfdem_bench::box_from_config(c);
  NeighborList<Exec, DIM> nl(0.5);
  PairTable<Mem> pt;
  nl.build(p, box, 0.0, pt);
  ContactParams cp;
  auto hist = make_contact_history<Exec>(pt.npairs, false);
  coulomb_update<Exec, DIM>(pt, p, hist, cp);
  const HydroSettings hs = lfdem_bench::bench_hydro_settings();
  ResistanceOperator<Exec, DIM> R;
  Row row{};
  row.N = p.n;
  row.npairs = pt.npairs;
  R.build(p, pt, hist.state, hs);  // warm-up (allocation)
  row.t_build = mean_seconds(reps, [&] { R.build(p, pt, hist.state, hs); });
  double t0 = 0;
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
  row.t_mf = mean_seconds(reps, [&] { R.apply(x, y, 2); });
  auto A = lfdem_bench::assemble_and_time_spmv(R, x, z, reps, row.t_asm, row.t_spmv);
  // check
  {
    double d, m;
    lfdem_bench::max_difference(y, z, 2, d, m);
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
  Kokkos::deep_copy(y, 0.0);
  t0 = now();
  pcg_solve_kkblas<Exec>(R, b, y, 2, tol, 100000, ws);
  Kokkos::fence();
  row.t_cg_kk = now() - t0;
  row.t_prec_bj = mean_seconds(reps, [&] { R.precondition(x, z, 2); });
  // block IC(0)
  BlockIC0<Exec, DIM> M;
  M.factor(R);  // warm-up (allocation)
  row.t_ic_factor = mean_seconds(reps, [&] { M.factor(R); });
  row.t_ic_apply = mean_seconds(reps, [&] { M.apply(x, z, 2); });
  IC0PreconditionedOperator<Exec, DIM> op{R, M};
  Kokkos::deep_copy(y, 0.0);
  t0 = now();
  auto ric = pcg_solve<Exec>(op, b, y, 2, tol, 100000, ws);
  Kokkos::fence();
  row.t_cg_ic = now() - t0;
  row.ic_it0 = ric.iterations[0];
  row.ic_it1 = ric.iterations[1];
  Kokkos::deep_copy(y, 0.0);
  t0 = now();
  pcg_solve_kkblas<Exec>(op, b, y, 2, tol, 100000, ws);
  Kokkos::fence();
  row.t_cg_ic_kk = now() - t0;
  // Kokkos Kernels point ILU(0) + level-scheduled triangular solves
  {
    KKIlu0<Exec> K;
    t0 = now();
    K.symbolic(A);
    Kokkos::fence();
    row.t_kk_sym = now() - t0;
    K.numeric();
    const int nrep = std::max(1, reps / 5);
    row.t_kk_num = mean_seconds(nrep, [&] { K.numeric(); });
    row.kk_levels = K.levels();
    row.t_kk_apply = mean_seconds(nrep, [&] { K.solve(x, z, 2); });
    KKIlu0Op<Exec, DIM> kop{R, K};
    Kokkos::deep_copy(y, 0.0);
    t0 = now();
    auto rk = pcg_solve<Exec>(kop, b, y, 2, tol, 100000, ws);
    Kokkos::fence();
    row.t_cg_kkilu = now() - t0;
    row.kk_it0 = rk.iterations[0];
    row.kk_it1 = rk.iterations[1];
    if (!rk.converged) std::fprintf(stderr, "WARNING: PCG with Kokkos Kernels ILU(0) did not converge\n");
  }
  return row;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<int> sizes = {500, 2000, 8000};
  double phi = 0.76, tol = 1e-8;
  int reps = 50;
  bool spatial = true;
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
    else if (!std::strcmp(argv[i], "--generator-order")) spatial = false;
    else if (argv[i][0] == '-' && argv[i][1] == '-') {
      std::fprintf(stderr, "usage: %s [--sizes a,b,c] [--phi x] [--reps n] [--tol t] [--csv file]\n", argv[0]);
      return 2;
    }
  }
  Kokkos::initialize(argc, argv);
  {
    std::printf("# bench_operator: 2D, %s, concurrency %d, phi %.3g, reps %d, cg tol %.1e, %s particle order\n",
                Kokkos::DefaultExecutionSpace::name(), Kokkos::DefaultExecutionSpace().concurrency(), phi,
                reps, tol, spatial ? "spatial" : "generator");
    std::printf("%7s %8s %7s %6s %6s %9s %9s %9s %9s | %6s %8s %8s %8s | %7s %7s %8s %8s %8s %8s\n", "N", "pairs",
                "active", "lub", "dash", "build", "mf_2col", "spmv_2c", "assemble", "BJ_it", "BJ_prec", "BJ_cg",
                "BJ_cgKK", "IC_it", "IC_fact", "IC_sweep", "IC_cg", "IC_cgKK", "IC/BJ");
    std::printf("%7s   %9s %6s %9s %9s %9s %9s\n", "", "KKilu_it", "levels", "KK_symb", "KK_num", "KK_sweep",
                "KK_cg");
    std::printf("# times in ms; *_it = PCG iterations of the two columns (R_FE:E^, random force) as a/b; *_cg = "
                "whole solve from x = 0 with the fused CG, *_cgKK with the Kokkos Kernels BLAS-1 CG; IC_cg "
                "includes no factorisation (IC_fact); IC/BJ = (IC_fact + IC_cg) / BJ_cg; second line per N: Kokkos "
                "Kernels point ILU(0) (spiluk levels, symbolic, numeric, 2-column sptrsv L+U sweep, whole PCG)\n");
    FILE* f = csv.empty() ? nullptr : std::fopen(csv.c_str(), "w");
    if (f)
      std::fprintf(f, "N,pairs,active,lub,dash,build_s,mf_apply_s,spmv_s,assemble_s,cg_iter_rp,cg_iter_rand,cg_s,"
                      "res_rp,res_rand,bj_prec_s,cg_kkblas_s,ic0_iter_rp,ic0_iter_rand,ic0_factor_s,ic0_sweeps_s,"
                      "ic0_cg_s,ic0_cg_kkblas_s,kkilu_iter_rp,kkilu_iter_rand,kkilu_levels,kkilu_symbolic_s,kkilu_numeric_s,"
                      "kkilu_sweeps_s,kkilu_cg_s\n");
    for (int N : sizes) {
      Row r = run<2>(N, phi, reps, tol, spatial);
      char bj[32], ic[32];
      std::snprintf(bj, sizeof bj, "%d/%d", r.cg_it0, r.cg_it1);
      std::snprintf(ic, sizeof ic, "%d/%d", r.ic_it0, r.ic_it1);
      std::printf("%7d %8d %7d %6d %6d %9.3f %9.3f %9.3f %9.3f | %6s %8.3f %8.2f %8.2f | %7s %7.3f %8.3f %8.2f %8.2f %8.2f\n",
                  r.N, r.npairs, r.active, r.lub, r.dash, 1e3 * r.t_build, 1e3 * r.t_mf, 1e3 * r.t_spmv,
                  1e3 * r.t_asm, bj, 1e3 * r.t_prec_bj, 1e3 * r.t_cg, 1e3 * r.t_cg_kk, ic, 1e3 * r.t_ic_factor,
                  1e3 * r.t_ic_apply, 1e3 * r.t_cg_ic, 1e3 * r.t_cg_ic_kk, (r.t_ic_factor + r.t_cg_ic) / r.t_cg);
      char kk[32];
      std::snprintf(kk, sizeof kk, "%d/%d", r.kk_it0, r.kk_it1);
      std::printf("%7s   %9s %6d %9.3f %9.3f %9.3f %9.2f\n", "", kk, r.kk_levels, 1e3 * r.t_kk_sym, 1e3 * r.t_kk_num,
                  1e3 * r.t_kk_apply, 1e3 * r.t_cg_kkilu);
      std::fflush(stdout);
      if (f)
        std::fprintf(f, "%d,%d,%d,%d,%d,%.6e,%.6e,%.6e,%.6e,%d,%d,%.6e,%.3e,%.3e,%.6e,%.6e,%d,%d,%.6e,%.6e,%.6e,%.6e,%d,%d,%d,%.6e,%.6e,%.6e,%.6e\n",
                     r.N, r.npairs, r.active, r.lub, r.dash, r.t_build, r.t_mf, r.t_spmv, r.t_asm, r.cg_it0, r.cg_it1,
                     r.t_cg, r.res0, r.res1, r.t_prec_bj, r.t_cg_kk, r.ic_it0, r.ic_it1, r.t_ic_factor, r.t_ic_apply,
                     r.t_cg_ic, r.t_cg_ic_kk, r.kk_it0, r.kk_it1, r.kk_levels, r.t_kk_sym, r.t_kk_num, r.t_kk_apply,
                     r.t_cg_kkilu);
    }
    if (f) std::fclose(f);
  }
  Kokkos::finalize();
  return 0;
}
