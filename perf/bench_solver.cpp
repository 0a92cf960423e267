// Solver benchmark: full Simulation steps with each CG preconditioner side by side,
// from the same state, with the per-phase breakdown of Simulation::phase_times().
//
//   OMP_NUM_THREADS=2 OMP_PROC_BIND=false ./perf/bench_solver [--restart CKPT | --N 2000]
//       [--strain 0.01] [--tols 1e-8] [--precs block_jacobi,ic0] [--csv bench_solver.csv]
//
// --restart CKPT: every variant starts from the checkpoint's exact state (use a steady-state
// checkpoint of the seed scene, e.g. `lfdem run --strain 2` then its .ckpt.h5); without it,
// the seed's 2D scene from generate_bidisperse(2, N, 1.4, 0.5, 0.76, seed 1) — no contacts
// yet, so the solver sees an easier operator than in the steady state.
// Each variant runs --strain of strain; the table gives wall time per step and per unit
// strain, CG iterations per step (summed over the two stress-control columns), the share of
// each phase, and the mean eta_r over the run (the trajectories separate by chaos after
// ~0.01 strain, so eta_r agrees only statistically; over a short run it is a sanity check).
#include <Kokkos_Core.hpp>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "perf/bench_util.hpp"
#include "src/checkpoint.hpp"
#include "src/core/errors.hpp"
#include "src/initial_config.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"

using namespace lfdem;
using lfdem_bench::now;
using lfdem_bench::split;

int main(int argc, char** argv) {
  std::string restart, precs = "block_jacobi,ic0", tols = "1e-8", csv = "bench_solver.csv";
  int N = 2000;
  double strain = 0.01;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--restart") && i + 1 < argc) restart = argv[++i];
    else if (!std::strcmp(argv[i], "--N") && i + 1 < argc) N = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--strain") && i + 1 < argc) strain = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--precs") && i + 1 < argc) precs = argv[++i];
    else if (!std::strcmp(argv[i], "--tols") && i + 1 < argc) tols = argv[++i];
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (argv[i][0] == '-' && argv[i][1] == '-' && std::strncmp(argv[i], "--kokkos", 8) != 0) {
      std::fprintf(stderr,
                   "usage: %s [--restart CKPT | --N n] [--strain s] [--tols a,b] [--precs block_jacobi,ic0] "
                   "[--csv file]\n",
                   argv[0]);
      return 2;
    }
  }
  Kokkos::initialize(argc, argv);
  int rc = 0;
  {
    SimParams base;
    base.N = N;
    InitialConfig c;
    Checkpoint ck;
    const RestartState* st = nullptr;
    try {
      if (!restart.empty()) {
        ck = read_checkpoint(restart);
        base = parse_scene(ck.scene_toml, restart + " (scene)", "", false);
        c = ck.config;
        st = &ck.state;
      } else {
        c = generate_bidisperse(2, N, base.size_ratio, base.large_share, base.phi, 1);
      }
    } catch (std::exception& e) {
      std::fprintf(stderr, "bench_solver: %s\n", e.what());
      Kokkos::finalize();
      return 2;
    }
    std::printf("# bench_solver: %dD N %d phi %.3g, %s, concurrency %d, from %s, %.3g strain per variant\n", base.dim,
                base.N, base.phi, Kokkos::DefaultExecutionSpace::name(), Kokkos::DefaultExecutionSpace().concurrency(),
                restart.empty() ? "the generated configuration" : restart.c_str(), strain);
    std::printf("%-13s %7s %6s %9s %11s %8s | %5s %5s %5s %5s %5s %5s %5s | %9s %s\n", "precond", "cg_tol", "steps",
                "ms/step", "s/strain", "cg/step", "nl%", "frc%", "R%", "ic0%", "cg%", "str%", "oth%", "<eta_r>",
                "note");
    FILE* f = std::fopen(csv.c_str(), "w");
    if (f)
      std::fprintf(f,
                   "precond,cg_tol,threads,N,steps,strain,wall_s,ms_per_step,s_per_strain,cg_per_step,t_neighbor,"
                   "t_forces,t_resistance,t_ic0,t_cg,t_stress,t_other,ic0_shifted,ic0_failed,eta_mean,message\n");
    for (const std::string& tol_s : split(tols))
      for (const std::string& pc : split(precs)) {
        SimParams p = base;
        p.cg_tol = std::atof(tol_s.c_str());
        if (pc == "block_jacobi") p.preconditioner = Preconditioner::BlockJacobi;
        else if (pc == "ic0") p.preconditioner = Preconditioner::IC0;
        else if (pc == "auto") p.preconditioner = Preconditioner::Auto;
        else {
          std::fprintf(stderr, "bench_solver: unknown preconditioner %s\n", pc.c_str());
          rc = 2;
          break;
        }
        std::string msg;
        double wall = 0, ds = 0, eta_w = 0;
        long steps = 0;
        PhaseTimes ph;
        try {
          Simulation sim(p, c);
          if (st) sim.import_state(*st);
          const double s0 = sim.strain();
          const long n0 = sim.steps();
          sim.reset_phase_times();
          const double t0 = now();
          while (sim.strain() < s0 + strain) {
            const double sb = sim.strain();
            sim.step();
            eta_w += sim.observables().viscosity * (sim.strain() - sb);
          }
          wall = now() - t0;
          ds = sim.strain() - s0;
          steps = sim.steps() - n0;
          ph = sim.phase_times();
        } catch (std::exception& e) {
          msg = e.what();
        }
        const double tt = ph.total() > 0 ? ph.total() : 1;
        const double cgps = steps ? double(ph.cg_iterations) / steps : 0;
        const double eta = ds > 0 ? eta_w / ds : NAN;
        std::printf("%-13s %7s %6ld %9.3f %11.1f %8.1f | %5.1f %5.1f %5.1f %5.1f %5.1f %5.1f %5.1f | %9.4g %s\n",
                    pc.c_str(), tol_s.c_str(), steps, steps ? 1e3 * wall / steps : 0.0, ds > 0 ? wall / ds : 0.0,
                    cgps, 100 * ph.neighbor / tt, 100 * ph.forces / tt, 100 * ph.resistance / tt,
                    100 * ph.precond / tt, 100 * ph.solve / tt, 100 * ph.stress / tt, 100 * ph.update / tt, eta,
                    msg.c_str());
        std::fflush(stdout);
        if (f) {
          for (char& ch : msg)
            if (ch == '"' || ch == ',') ch = ' ';
          std::fprintf(f, "%s,%s,%d,%d,%ld,%.6e,%.6e,%.6e,%.6e,%.3f,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%.6e,%ld,%ld,%.6e,\"%s\"\n",
                       pc.c_str(), tol_s.c_str(), Kokkos::DefaultExecutionSpace().concurrency(), base.N, steps, ds,
                       wall, steps ? wall / steps * 1e3 : 0.0, ds > 0 ? wall / ds : 0.0, cgps, ph.neighbor, ph.forces,
                       ph.resistance, ph.precond, ph.solve, ph.stress, ph.update, ph.ic0_shifted, ph.ic0_failed, eta,
                       msg.c_str());
          std::fflush(f);
        }
      }
    if (f) std::fclose(f);
    std::printf("# CSV: %s\n", csv.c_str());
  }
  Kokkos::finalize();
  return rc;
}
