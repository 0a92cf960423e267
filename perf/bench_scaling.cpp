// Scaling benchmark: full Simulation steps and the pieces of one velocity evaluation
// for 2D and 3D bidisperse suspensions over N, on the thread count given by the environment.
//
//   OMP_NUM_THREADS=1 OMP_PROC_BIND=false ./perf/bench_scaling [--large] [--steps 10]
//       [--sizes2d 500,2000,8000|none] [--sizes3d 500,2000|none] [--reps 20] [--csv bench_scaling.csv]
//
// Default sizes: 2D N = 500, 2000, 8000; 3D N = 500, 2000. --large adds 2D 32000, 128000 and
// 3D 8000, 32000 (minutes to tens of minutes on a 2-core box).
//
// Per size it prints and writes as CSV:
//   * the whole step (Simulation::step(), which holds the neighbour-list update, contact
//     updates, forces, R build, the two-column PCG solve, stresses): seconds per step, per unit
//     strain, CG iterations per step (the sum over both right-hand sides), strain per step;
//   * the pieces, timed in isolation on the same configuration: neighbour-list build
//     (NeighborList::build), pair-block build (ResistanceOperator::build), matrix-free operator
//     apply (2 columns), the assembled CrsMatrix + KokkosSparse::spmv (2 columns), the block-
//     Jacobi preconditioner apply, and one BLAS-1 round of a CG iteration (2 dots + 3 axpby on
//     two-column multivectors, as in kernels/cg.hpp);
//   * the operator apply's effective bandwidth (bytes of a minimal-traffic model of the kernel:
//     diagonal blocks, the row-ordered copy of the active off-diagonal blocks -- each block
//     once per row it sits in -- with its column indices and row offsets, x read once, y
//     written once) and its ratio to a STREAM triad a = b + s c (3 arrays of 2^23 doubles,
//     bytes counted as 3 x 8 per element): 5 rounds of (triad best of 3, applies) alternate,
//     ratio = best apply / best triad of the same size's rounds (the header's triad is a
//     separate best of 10);
//   * memory per particle: the growth of the process' resident set (VmRSS, Linux) over the
//     Simulation's construction and first steps, divided by N; on CUDA the growth of the
//     device memory in use (cudaMemGetInfo) over the same span instead;
//   * steps per second (1 / seconds per step); the seconds of generate_bidisperse (host,
//     single-threaded) and of the Simulation's construction with its two warm-up steps.
// Each timed step runs inside the Kokkos profiling region "lfdem::step", so that a Kokkos Tools
// library (perf/tools/kp_copy_counter.cpp) can count the bytes deep-copied per step.
// Scenes: 2D = the seed's system (phi 0.76, sigma/sigma0 100, mu 100, kn 1e4, Euler,
// disp_max 1e-3, cg_tol 1e-8); 3D = scenes/bulk-3d.toml's (phi 0.56, sigma 50, mu 1, PC,
// relaxation time 2e-3, lambda 0.02). generate_bidisperse(seed 1).
#include <Kokkos_Core.hpp>
// Kokkos_Core before any Kokkos Kernels header
#include <KokkosBlas1_axpby.hpp>
#include <KokkosBlas1_dot.hpp>
#include <KokkosBlas1_nrm2.hpp>
#include <KokkosSparse_spmv.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <string>
#include <type_traits>
#include <vector>
#ifdef KOKKOS_ENABLE_CUDA
#include <cuda_runtime_api.h>
#endif

#include "kernels/cg.hpp"
#include "perf/bench_util.hpp"
#include "kernels/contact.hpp"
#include "kernels/neighbor_list.hpp"
#include "kernels/ic0.hpp"
#include "kernels/resistance.hpp"
#include "src/core/errors.hpp"
#include "src/initial_config.hpp"
#include "src/simulation.hpp"
#include "src/term_params.hpp"
#include "src/terms.hpp"

using namespace lfdem;

namespace {
using Exec = Kokkos::DefaultExecutionSpace;
using Mem = Exec::memory_space;

using lfdem_bench::mean_seconds;
using lfdem_bench::now;

double rss_bytes() {
  std::ifstream f("/proc/self/status");
  std::string line;
  while (std::getline(f, line))
    if (line.rfind("VmRSS:", 0) == 0) return 1024.0 * std::atof(line.c_str() + 6);
  return -1;
}
// bytes the run holds where the Simulation's arrays live: device memory in use on CUDA, the
// resident set on host backends
double mem_bytes() {
#ifdef KOKKOS_ENABLE_CUDA
  if (std::is_same<Mem, Kokkos::CudaSpace>::value || std::is_same<Mem, Kokkos::CudaUVMSpace>::value) {
    Kokkos::fence();
    size_t free_b = 0, total_b = 0;
    if (cudaMemGetInfo(&free_b, &total_b) != cudaSuccess) return -1;
    return double(total_b - free_b);
  }
#endif
  return rss_bytes();
}

std::vector<int> parse_list(const char* s) {
  std::vector<int> v;
  std::string t = s;
  size_t pos = 0;
  if (t == "none") return v;  // e.g. --sizes3d none: 2D only
  while (pos < t.size()) {
    size_t q = t.find(',', pos);
    v.push_back(std::atoi(t.substr(pos, q - pos).c_str()));
    if (q == std::string::npos) break;
    pos = q + 1;
  }
  return v;
}

// STREAM triad a = b + s c in the default execution space: 3 arrays of 2^23 doubles (far beyond
// the last-level cache), bytes counted as 3 x 8 per element; best() returns bytes/s, best of reps.
struct Triad {
  static constexpr size_t n = size_t(1) << 23;
  View1D<Mem> a{"a", n}, b{"b", n}, c{"c", n};
  Triad() {
    Kokkos::deep_copy(b, 1.0);
    Kokkos::deep_copy(c, 2.0);
  }
  double best(int reps) const {
    auto A = a, B = b, C = c;
    const double s = 3.0;
    double t = 1e300;
    for (int r = 0; r < reps; ++r) {
      Kokkos::fence();
      const double t0 = now();
      Kokkos::parallel_for(
          "stream_triad", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const size_t i) { A(i) = B(i) + s * C(i); });
      Kokkos::fence();
      t = std::min(t, now() - t0);
    }
    return 3.0 * 8.0 * n / t;
  }
};

SimParams params_for(int dim, int N) {
  SimParams p = lfdem_bench::bench_params(dim, N);  // the seed's 2D system or bulk-3d
  if (dim == 3) p.integrator = Integrator::PredictorCorrector;
  return p;
}

struct Row {
  int dim = 2, N = 0, threads = 1, npairs = 0, active = 0, steps = 0;
  double t_step = 0, strain_per_step = 0, cg_per_step = 0;
  double t_nl = 0, t_rbuild = 0, t_apply = 0, t_apply_best = 0, t_spmv = 0, t_asm = 0, t_prec = 0, t_blas = 0;
  double t_ic_factor = 0, t_ic_sweep = 0;
  double t_gen = 0, t_setup = 0;  // generate_bidisperse (host); Simulation construction + warm-up steps
  PhaseTimes ph;  // Simulation::phase_times() over the timed steps
  double bytes_apply = 0, bw_apply = 0, bw_stream = 0, mem_per_particle = 0;
  std::string note;
};

template <int DIM>
void pieces(const InitialConfig& c, const SimParams& q, int reps, const Triad& triad, Row& row) {
  constexpr int ND = DimTraits<DIM>::ndof;
  Particles<Mem> p = lfdem_bench::particles_from_config<Mem>(c);
  const Box box = lfdem_bench::box_from_config(c);
  NeighborList<Exec, DIM> nl(q.lub_max_gap);
  PairTable<Mem> pt;
  nl.build(p, box, 0.0, pt);
  row.t_nl = mean_seconds(std::max(1, reps / 4), [&] { nl.build(p, box, 0.0, pt); });
  double t0 = 0;
  row.npairs = pt.npairs;
  ContactParams cp = contact_params(q);
  auto hist = make_contact_history<Exec>(pt.npairs, false);
  coulomb_update<Exec, DIM>(pt, p, hist, cp);
  HydroSettings hs;
  hs.lub_model = 2;
  hs.delta = q.lub_delta;
  hs.lub_max_gap = q.lub_max_gap;
  hs.sd = q.sd_coeff;
  hs.dash_cn = 4 * q.kn * q.contact_relaxation_time;
  hs.dash_ct = std::log(1.0 / q.lub_delta);
  ResistanceOperator<Exec, DIM> R;
  R.build(p, pt, hist.state, hs);
  row.t_rbuild = mean_seconds(reps, [&] { R.build(p, pt, hist.state, hs); });
  row.active = R.active_pairs();
  const int nr = p.n * ND;
  MultiVec<Mem> x("x", nr, 2), y("y", nr, 2), z("z", nr, 2), w("w", nr, 2);
  Kokkos::parallel_for(
      "fill", Kokkos::RangePolicy<Exec>(0, nr), KOKKOS_LAMBDA(const int i) {
        x(i, 0) = 0.5 - ((i * 2654435761u) % 1000) / 1000.0;
        x(i, 1) = ((i * 40503u) % 997) / 997.0 - 0.5;
      });
  // Operator apply against STREAM: rounds of (triad, best of 3; applies, one fenced launch each)
  // alternate, so that both see the same state of the machine (a shared VM's bandwidth drifts
  // by tens of per cent within minutes); the bandwidth ratio is best apply over best triad, the
  // apply column of the table the mean.
  R.apply(x, y, 2);
  {
    const int rounds = 5, per = std::max(4, reps / rounds);
    double best = 1e300, sum = 0, bst = 0;
    for (int k = 0; k < rounds; ++k) {
      bst = std::max(bst, triad.best(3));
      for (int r = 0; r < per; ++r) {
        Kokkos::fence();
        t0 = now();
        R.apply(x, y, 2);
        Kokkos::fence();
        const double dt = now() - t0;
        best = std::min(best, dt);
        sum += dt;
      }
    }
    row.t_apply = sum / (rounds * per);
    row.t_apply_best = best;
    row.bw_stream = bst;
  }
  // Minimal traffic of this apply (kernels/resistance.cpp apply_dot_nc): the diagonal blocks,
  // the row-ordered copy of the active off-diagonal blocks (each block twice, once per row) with
  // its column indices and row offsets, x read once, y written once (two columns). Neighbour
  // x's re-read from cache are not counted.
  const double blk = ND * ND * 8.0;
  row.bytes_apply = p.n * blk + 2.0 * row.active * (blk + 4.0) + (p.n + 1) * 4.0 + 2.0 * nr * 2 * 8.0;
  row.bw_apply = row.bytes_apply / row.t_apply_best;
  auto A = lfdem_bench::assemble_and_time_spmv(R, x, z, reps, row.t_asm, row.t_spmv);
  {  // the two agree
    double d, m;
    lfdem_bench::max_difference(y, z, 2, d, m);
    if (d > 1e-11 * m) {
      char b[128];
      std::snprintf(b, sizeof b, "matrix-free vs spmv differ by %.2g (max %.2g)", d, m);
      row.note = b;
    }
  }
  row.t_prec = mean_seconds(reps, [&] { R.precondition(x, w, 2); });
  {  // block IC(0): factorisation and the two-column sweeps
    BlockIC0<Exec, DIM> M;
    M.factor(R);
    row.t_ic_factor = mean_seconds(reps, [&] { M.factor(R); });
    row.t_ic_sweep = mean_seconds(reps, [&] { M.apply(x, w, 2); });
  }
  // BLAS-1 of one CG iteration (kernels/cg.hpp): dot(p,q), x += a p, r -= a q, nrm2(r), dot(r,z),
  // p = z + b p on two-column multivectors, each reduction copied to the host
  Kokkos::View<double*, Mem> red("red", 2);
  auto hred = Kokkos::create_mirror_view(red);
  double sink = 0;
  Kokkos::fence();
  t0 = now();
  for (int r = 0; r < reps; ++r) {
    KokkosBlas::dot(red, x, y);
    Kokkos::deep_copy(hred, red);
    sink += hred(0);
    KokkosBlas::axpby(1e-3, y, 1.0, w);
    KokkosBlas::axpby(-1e-3, z, 1.0, w);
    KokkosBlas::nrm2(red, w);
    Kokkos::deep_copy(hred, red);
    sink += hred(0);
    KokkosBlas::dot(red, z, w);
    Kokkos::deep_copy(hred, red);
    sink += hred(1);
    KokkosBlas::axpby(1.0, z, 1e-3, w);
  }
  Kokkos::fence();
  if (!std::isfinite(sink)) row.note += " (blas1 sink not finite)";
  row.t_blas = (now() - t0) / reps;
}

template <int DIM>
Row run(int N, int nsteps, int reps, const Triad& triad) {
  Row row;
  row.dim = DIM;
  row.threads = Exec().concurrency();
  SimParams p = params_for(DIM, N);
  const double tg = now();
  InitialConfig c = generate_bidisperse(DIM, N, p.size_ratio, p.large_share, p.phi, 1);
  row.t_gen = now() - tg;
  row.N = c.n();
  const double rss0 = mem_bytes();
  try {
    const double ts = now();
    Simulation sim(p, c);
    for (int k = 0; k < 2; ++k) sim.step();  // warm-up (allocation of pair buffers)
    Kokkos::fence();
    row.t_setup = now() - ts;
    const double rss1 = mem_bytes();
    if (rss0 > 0 && rss1 > 0) row.mem_per_particle = (rss1 - rss0) / N;
    const double s0 = sim.strain();
    long cg = 0;
    sim.reset_phase_times();
    Kokkos::fence();
    const double t0 = now();
    for (int k = 0; k < nsteps; ++k) {
      Kokkos::Profiling::pushRegion("lfdem::step");
      sim.step();
      Kokkos::Profiling::popRegion();
      cg += sim.observables().cg_iterations;
    }
    Kokkos::fence();
    row.t_step = (now() - t0) / nsteps;
    row.steps = nsteps;
    row.strain_per_step = (sim.strain() - s0) / nsteps;
    row.cg_per_step = double(cg) / nsteps;
    row.ph = sim.phase_times();
  } catch (std::exception& e) {
    row.note = std::string("Simulation: ") + e.what();
  }
  pieces<DIM>(reordered(c, spatial_order(c, 2 * p.size_ratio)), p, reps, triad, row);  // the Simulation's order
  return row;
}
}  // namespace

int main(int argc, char** argv) {
  std::vector<int> s2 = {500, 2000, 8000}, s3 = {500, 2000};
  bool large = false;
  int nsteps = 10, reps = 20;
  std::string csv = "bench_scaling.csv";
  bool custom2 = false, custom3 = false;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--large")) large = true;
    else if (!std::strcmp(argv[i], "--steps") && i + 1 < argc) nsteps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--reps") && i + 1 < argc) reps = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--sizes2d") && i + 1 < argc) { s2 = parse_list(argv[++i]); custom2 = true; }
    else if (!std::strcmp(argv[i], "--sizes3d") && i + 1 < argc) { s3 = parse_list(argv[++i]); custom3 = true; }
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (argv[i][0] == '-' && argv[i][1] == '-' && std::strncmp(argv[i], "--kokkos", 8) != 0) {
      std::fprintf(stderr,
                   "usage: %s [--large] [--steps n] [--reps n] [--sizes2d a,b] [--sizes3d a,b] [--csv file]\n",
                   argv[0]);
      return 2;
    }
  }
  if (large) {
    if (!custom2) s2 = {500, 2000, 8000, 32000, 128000};
    if (!custom3) s3 = {500, 2000, 8000, 32000};
  }
  Kokkos::initialize(argc, argv);
  {
    const Triad triad;
    const double bw_stream = triad.best(10);
    std::printf("# bench_scaling: %s, concurrency %d, steps %d, reps %d; STREAM triad %.2f GB/s\n", Exec::name(),
                Exec().concurrency(), nsteps, reps, bw_stream * 1e-9);
    std::printf("%3s %7s %8s %7s %10s %12s %8s %9s | %8s %8s %8s %8s %8s %8s %8s | %7s %6s %8s\n", "dim", "N",
                "pairs", "active", "step[ms]", "t/strain[s]", "cg/step", "dstrain", "nl[ms]", "Rbld[ms]",
                "apply[ms]", "spmv[ms]", "asm[ms]", "prec[ms]", "blas1[ms]", "GB/s", "/STRM", "B/part");
    std::printf("%3s %7s   step phases [%% of step()]: %5s %5s %5s %5s %5s %5s %5s | %9s %9s\n", "", "", "nl", "frc",
                "R", "ic0f", "cg", "str", "oth", "ic0f[ms]", "ic0s[ms]");
    FILE* f = std::fopen(csv.c_str(), "w");
    if (f)
      std::fprintf(f,
                   "dim,N,threads,backend,pairs,active_pairs,steps,step_s,strain_per_step,time_per_strain_s,"
                   "cg_iter_per_step,nl_build_s,pair_block_build_s,apply_2col_s,spmv_2col_s,assemble_s,"
                   "precond_2col_s,blas1_round_s,apply_bytes,apply_GBps,stream_triad_GBps,apply_over_stream,"
                   "mem_bytes_per_particle,phase_neighbor_s,phase_forces_s,phase_resistance_s,phase_ic0_factor_s,phase_cg_s,"
                   "phase_stress_s,phase_other_s,ic0_factor_s,ic0_sweeps_2col_s,steps_per_s,generate_s,setup_s,note\n");
    std::vector<std::pair<int, int>> jobs;
    for (int n : s2) jobs.push_back({2, n});
    for (int n : s3) jobs.push_back({3, n});
    for (auto [dim, N] : jobs) {
      Row r = dim == 2 ? run<2>(N, nsteps, reps, triad) : run<3>(N, nsteps, reps, triad);
      const double tps = r.strain_per_step > 0 ? r.t_step / r.strain_per_step : 0;
      std::printf("%3d %7d %8d %7d %10.2f %12.3g %8.1f %9.2e | %8.3f %8.3f %8.3f %8.3f %8.2f %8.3f %8.3f | %7.2f %6.2f %8.0f%s%s\n",
                  r.dim, r.N, r.npairs, r.active, 1e3 * r.t_step, tps, r.cg_per_step, r.strain_per_step,
                  1e3 * r.t_nl, 1e3 * r.t_rbuild, 1e3 * r.t_apply, 1e3 * r.t_spmv, 1e3 * r.t_asm,
                  1e3 * r.t_prec, 1e3 * r.t_blas, 1e-9 * r.bw_apply, r.bw_apply / r.bw_stream,
                  r.mem_per_particle, r.note.empty() ? "" : "  # ", r.note.c_str());
      {
        const double tt = r.ph.total() > 0 ? r.ph.total() : 1;
        std::printf("%3s %7s   step phases [%% of step()]: %5.1f %5.1f %5.1f %5.1f %5.1f %5.1f %5.1f | %9.3f %9.3f\n", "",
                    "", 100 * r.ph.neighbor / tt, 100 * r.ph.forces / tt, 100 * r.ph.resistance / tt,
                    100 * r.ph.precond / tt, 100 * r.ph.solve / tt, 100 * r.ph.stress / tt, 100 * r.ph.update / tt,
                    1e3 * r.t_ic_factor, 1e3 * r.t_ic_sweep);
      }
      std::fflush(stdout);
      if (f) {
        std::fprintf(f, "%d,%d,%d,%s,%d,%d,%d,%.6e,%.6e,%.6e,%.3f,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.4f,%.4f,%.4f,%.1f,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.4f,%.3f,%.3f,\"%s\"\n",
                     r.dim, r.N, r.threads, Exec::name(), r.npairs, r.active, r.steps, r.t_step, r.strain_per_step,
                     tps, r.cg_per_step, r.t_nl, r.t_rbuild, r.t_apply, r.t_spmv, r.t_asm, r.t_prec, r.t_blas,
                     r.bytes_apply, 1e-9 * r.bw_apply, 1e-9 * r.bw_stream, r.bw_apply / r.bw_stream, r.mem_per_particle,
                     r.ph.neighbor, r.ph.forces, r.ph.resistance, r.ph.precond, r.ph.solve, r.ph.stress, r.ph.update,
                     r.t_ic_factor, r.t_ic_sweep, r.t_step > 0 ? 1.0 / r.t_step : 0.0, r.t_gen, r.t_setup, r.note.c_str());
        std::fflush(f);
      }
    }
    if (f) std::fclose(f);
    std::printf("# CSV: %s\n", csv.c_str());
  }
  Kokkos::finalize();
  return 0;
}
