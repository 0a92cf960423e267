// Backend agreement of whole trajectories: the same scene stepped side by side on the
// default execution space (OpenMP or CUDA) and on Serial, compared every --every steps.
//
//   ./perf/bench_trajectory [--dim 2] [--N 500] [--steps 100] [--every 10] [--precond auto|block_jacobi|ic0]
//       [--integrator euler|pc] [--cg-tol 1e-10] [--tol 1e-10] [--csv bench_trajectory.csv]
//
// Scene: the seed's 2D system (3D: scenes/bulk-3d.toml's phi, sigma, mu), generate_bidisperse(seed 3),
// with --cg-tol (default 1e-10, tighter than the seed's 1e-8: the backends' solutions then differ
// by ~cg_tol, not by the tolerance's slack). --precond picks the preconditioner of both runs; with
// "auto" the default space uses its own default (block Jacobi on CUDA, IC(0) on hosts) and Serial
// IC(0), so the two solve with different preconditioners and agree only to ~cg_tol per step.
// Per checkpoint it prints and writes as CSV: the step, strain of both, max |dpos| (box frame,
// minimum image in the periodic directions), max |dvel| relative to the shear rate's scale
// (max |vel| of the Serial run), |d eta_r| / eta_r, CG iterations of each backend so far.
// Exit status 0 if the final max |dpos| <= --tol and the strains agree to --tol, 1 if not, 2 on
// bad arguments: the GPU check uses it as a pass/fail.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "src/core/frame.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"
#include "src/simulation.hpp"
#include "perf/bench_util.hpp"
#include "src/terms.hpp"

using namespace lfdem;

namespace {
double min_image(double d, double l) {
  if (l > 0) d -= l * std::round(d / l);
  return std::fabs(d);
}
}  // namespace

int main(int argc, char** argv) {
  int dim = 2, N = 500, steps = 100, every = 10;
  std::string precond = "auto", integrator = "euler", csv = "bench_trajectory.csv";
  double cg_tol = 1e-10, tol = 1e-10;
  for (int i = 1; i < argc; ++i) {
    auto is = [&](const char* o) { return !std::strcmp(argv[i], o) && i + 1 < argc; };
    if (is("--dim")) dim = std::atoi(argv[++i]);
    else if (is("--N")) N = std::atoi(argv[++i]);
    else if (is("--steps")) steps = std::atoi(argv[++i]);
    else if (is("--every")) every = std::max(1, std::atoi(argv[++i]));
    else if (is("--precond")) precond = argv[++i];
    else if (is("--integrator")) integrator = argv[++i];
    else if (is("--cg-tol")) cg_tol = std::atof(argv[++i]);
    else if (is("--tol")) tol = std::atof(argv[++i]);
    else if (is("--csv")) csv = argv[++i];
    else if (std::strncmp(argv[i], "--kokkos", 8) != 0) {
      std::fprintf(stderr,
                   "usage: %s [--dim 2|3] [--N n] [--steps n] [--every n] [--precond auto|block_jacobi|ic0] "
                   "[--integrator euler|pc] [--cg-tol x] [--tol x] [--csv file]\n",
                   argv[0]);
      return 2;
    }
  }
  if (dim != 2 && dim != 3) {
    std::fprintf(stderr, "bench_trajectory: --dim must be 2 or 3, got %d\n", dim);
    return 2;
  }
  SimParams p = lfdem_bench::bench_params(dim, N);  // the seed's 2D system or bulk-3d
  p.cg_tol = cg_tol;
  if (integrator == "euler") p.integrator = Integrator::Euler;
  else if (integrator == "pc") p.integrator = Integrator::PredictorCorrector;
  else {
    std::fprintf(stderr, "bench_trajectory: --integrator must be euler or pc, got '%s'\n", integrator.c_str());
    return 2;
  }
  if (precond == "auto") p.preconditioner = Preconditioner::Auto;
  else if (precond == "block_jacobi") p.preconditioner = Preconditioner::BlockJacobi;
  else if (precond == "ic0") p.preconditioner = Preconditioner::IC0;
  else {
    std::fprintf(stderr, "bench_trajectory: --precond must be auto, block_jacobi or ic0, got '%s'\n",
                 precond.c_str());
    return 2;
  }
  int rc = 0;
  Kokkos::initialize(argc, argv);
  {
    const InitialConfig c = generate_bidisperse(p.dim, p.N, p.size_ratio, p.large_share, p.phi, 3);
    SimParams ps = p;
    ps.backend = "serial";
    Simulation a(p, c), s(ps, c);
    std::printf("# bench_trajectory: %s vs Serial, dim %d, N %d, %d steps, precond %s, %s, cg_tol %g\n",
                Kokkos::DefaultExecutionSpace::name(), dim, c.n(), steps, precond.c_str(), integrator.c_str(),
                cg_tol);
    std::printf("# default: %s\n# serial:  %s\n", a.active_terms().c_str(), s.active_terms().c_str());
    std::printf("%6s %12s %10s %10s %10s %10s %8s %8s\n", "step", "strain", "dstrain", "max|dpos|", "dvel/vmax",
                "deta/eta", "cg_def", "cg_ser");
    FILE* f = std::fopen(csv.c_str(), "w");
    if (!f) std::fprintf(stderr, "bench_trajectory: cannot write %s\n", csv.c_str());
    if (f)
      std::fprintf(f, "backend,dim,N,precond,integrator,cg_tol,step,strain_default,strain_serial,max_dpos,"
                      "max_dvel_over_vmax,rel_deta,cg_default,cg_serial\n");
    long cga = 0, cgs = 0;
    double last_dpos = 0, last_dstrain = 0;
    for (int k = 1; k <= steps; ++k) {
      a.step();
      s.step();
      cga += a.observables().cg_iterations;
      cgs += s.observables().cg_iterations;
      if (k % every != 0 && k != steps) continue;
      HostFrame fa, fs;
      a.snapshot(fa);
      s.snapshot(fs);
      const double L[3] = {fs.lx, fs.ly, fs.lz};
      double dpos = 0, dvel = 0, vmax = 0;
      for (size_t i = 0; i < fa.pos.size(); ++i) {
        // x: Lees-Edwards, shear_disp of both runs agree to dstrain; y, z periodic / in plane
        dpos = std::max(dpos, min_image(fa.pos[i] - fs.pos[i], L[i % 3]));
        dvel = std::max(dvel, std::fabs(fa.vel[i] - fs.vel[i]));
        vmax = std::max(vmax, std::fabs(fs.vel[i]));
      }
      const double dstrain = std::fabs(a.strain() - s.strain());
      const double eta = s.observables().viscosity;
      const double deta = eta != 0 ? std::fabs(a.observables().viscosity - eta) / std::fabs(eta) : 0;
      const double dv = vmax > 0 ? dvel / vmax : dvel;
      std::printf("%6d %12.6e %10.2e %10.2e %10.2e %10.2e %8ld %8ld\n", k, s.strain(), dstrain, dpos, dv, deta, cga,
                  cgs);
      if (f)
        std::fprintf(f, "%s,%d,%d,%s,%s,%g,%d,%.15e,%.15e,%.6e,%.6e,%.6e,%ld,%ld\n",
                     Kokkos::DefaultExecutionSpace::name(), dim, c.n(), precond.c_str(), integrator.c_str(), cg_tol, k,
                     a.strain(), s.strain(), dpos, dv, deta, cga, cgs);
      last_dpos = dpos;
      last_dstrain = dstrain;
    }
    if (f) std::fclose(f);
    const bool ok = last_dpos <= tol && last_dstrain <= tol;
    std::printf("# %s: after %d steps max|dpos| %.3g, |dstrain| %.3g (tolerance %g)\n", ok ? "PASS" : "FAIL", steps,
                last_dpos, last_dstrain, tol);
    rc = ok ? 0 : 1;
  }
  Kokkos::finalize();
  return rc;
}
