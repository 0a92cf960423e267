// Work-precision benchmark: cost against accuracy for the numerical knobs, one at a
// time, on the seed's 2D scene (phi 0.76, sigma/sigma0 100, mu 100, kn 1e4, lambda 0.05) at
// small N.
//
//   OMP_NUM_THREADS=1 OMP_PROC_BIND=false ./perf/bench_work_precision [--N 500] [--strain 0.005]
//       [--window 0.01] [--knobs cg_tol,disp_max,integrator,lub_delta] [--csv work_precision.csv]
//   /usr/bin/python3 perf/plot_work_precision.py work_precision.csv work_precision.png
//
// Knobs and values: cg_tol 1e-3 1e-4 1e-6 1e-8 1e-10 1e-12; disp_max 5e-4 1e-3 2e-3 5e-3 1e-2;
// integrator euler, pc; lub_delta 1e-2 3e-3 1e-3 3e-4 1e-4. While one knob varies the others
// sit at their tightest values: cg_tol 1e-12, disp_max 5e-4, predictor-corrector, lub_delta
// 1e-3 (lub_delta changes the model, not only the numerics: its reference is 1e-4).
// The reference run of a knob is its tightest value (the run with all tightest settings).
// Each setting is ONE run from the same configuration (generate_bidisperse(2, N, 1.4, 0.5,
// 0.76, seed 1)) that measures
//   (a) strain 0: gamma_dot and eta_r of the fixed configuration; relative error vs reference;
//   (b) after --strain: max over particles of |x - x_ref| (minimum image, Lees-Edwards aware),
//       in units of a_small; and the wall time per unit strain of this part;
//   (c) then --window more strain: mean eta_r and Z over the window's steps with a standard
//       error from 8 block means (set --window 0 to skip); difference vs the reference's mean
//       and its error bar sqrt(se^2 + se_ref^2).
// A setting that stops with DivergenceError is reported with its message (errors NaN).
//
// --restart CKPT starts every setting from a checkpoint of `lfdem run` instead (its scene,
// N and exact state, contact history included): use a checkpoint in the steady state (e.g.
// the seed scene at strain >= 1) so that (c) measures steady-state bias. Strains (b) and (c)
// are then counted from the checkpoint's strain; (a) is a fresh evaluation of the
// checkpoint's configuration (positions; contacts from overlaps, no tangential history),
// since the imported state carries the observables of the run that wrote it.
// Extra knobs: preconditioner (ic0 = reference, block_jacobi) and defaults (the tightest
// settings = reference, then the scene's own numerics: what a user gets without tuning).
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

namespace {

struct Setting {
  std::string knob, value;
  SimParams p;
};

struct Result {
  bool ok = true;
  std::string message;
  double gdot0 = 0, eta0 = 0;
  HostFrame frame;  // after --strain
  long steps_b = 0;
  double wall_b = 0, strain_b = 0, cg_per_step = 0;
  double eta_mean = NAN, eta_se = NAN, z_mean = NAN, z_se = NAN;
  long steps_c = 0;
  double wall_c = 0;
};

void mean_se(const std::vector<double>& v, double& mean, double& se) {
  const int nb = 8;
  if ((int)v.size() < 2 * nb) {
    mean = se = NAN;
    if (!v.empty()) {
      mean = 0;
      for (double x : v) mean += x / v.size();
    }
    return;
  }
  const size_t bl = v.size() / nb;
  std::vector<double> bm(nb, 0.0);
  for (int b = 0; b < nb; ++b) {
    for (size_t k = 0; k < bl; ++k) bm[b] += v[b * bl + k];
    bm[b] /= bl;
  }
  mean = 0;
  for (double x : bm) mean += x / nb;
  double s2 = 0;
  for (double x : bm) s2 += (x - mean) * (x - mean);
  se = std::sqrt(s2 / (nb - 1) / nb);
}

Result run_setting(const SimParams& p, const InitialConfig& c, const RestartState* st, double strain_b,
                   double window) {
  Result r;
  try {
    if (st) {  // (a): a fresh evaluation of the checkpoint's configuration under these settings
      Simulation s0(p, c);
      r.gdot0 = s0.observables().shear_rate;
      r.eta0 = s0.observables().viscosity;
    }
    Simulation sim(p, c);
    if (st) sim.import_state(*st);
    const double s_start = sim.strain();
    const long n_start = sim.steps();
    strain_b += s_start;
    if (!st) {
      r.gdot0 = sim.observables().shear_rate;
      r.eta0 = sim.observables().viscosity;
    }
    long cg = 0;
    double t0 = now();
    sim.set_next_stop_strain(strain_b);
    while (sim.strain() < strain_b * (1 - 1e-12)) {
      sim.step();
      cg += sim.observables().cg_iterations;
    }
    r.wall_b = now() - t0;
    r.steps_b = sim.steps() - n_start;
    r.strain_b = sim.strain() - s_start;
    r.cg_per_step = r.steps_b > 0 ? double(cg) / r.steps_b : 0;
    sim.snapshot(r.frame);
    if (window > 0) {
      std::vector<double> eta, z;
      t0 = now();
      const long s0 = sim.steps();
      while (sim.strain() < strain_b + window) {
        sim.step();
        eta.push_back(sim.observables().viscosity);
        z.push_back(sim.observables().Z);
      }
      r.wall_c = now() - t0;
      r.steps_c = sim.steps() - s0;
      mean_se(eta, r.eta_mean, r.eta_se);
      mean_se(z, r.z_mean, r.z_se);
    }
  } catch (std::exception& e) {
    r.ok = false;
    r.message = e.what();
  }
  return r;
}

double max_dev(const HostFrame& a, const HostFrame& b) {
  if (a.N != b.N || a.pos.size() != b.pos.size()) return NAN;
  double m = 0;
  for (int i = 0; i < a.N; ++i) {
    double dx = a.pos[3 * i] - b.pos[3 * i], dy = a.pos[3 * i + 1] - b.pos[3 * i + 1],
           dz = a.pos[3 * i + 2] - b.pos[3 * i + 2];
    // a particle may sit on the other side of the LE boundary in one run
    if (dz > 0.5 * a.lz) { dz -= a.lz; dx -= a.shear_disp; }
    if (dz < -0.5 * a.lz) { dz += a.lz; dx += a.shear_disp; }
    dx -= a.lx * std::round(dx / a.lx);
    m = std::max(m, std::sqrt(dx * dx + dy * dy + dz * dz));
  }
  return m;
}

}  // namespace

int main(int argc, char** argv) {
  int N = 500;
  double strain_b = 0.005, window = 0.01;
  std::string knobs = "cg_tol,disp_max,integrator,lub_delta", csv = "work_precision.csv", restart;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--N") && i + 1 < argc) N = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--strain") && i + 1 < argc) strain_b = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--window") && i + 1 < argc) window = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--knobs") && i + 1 < argc) knobs = argv[++i];
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (!std::strcmp(argv[i], "--restart") && i + 1 < argc) restart = argv[++i];
    else if (argv[i][0] == '-' && argv[i][1] == '-' && std::strncmp(argv[i], "--kokkos", 8) != 0) {
      std::fprintf(stderr, "usage: %s [--N n] [--strain s] [--window w] [--knobs a,b] [--csv file] [--restart CKPT]\n", argv[0]);
      return 2;
    }
  }
  Kokkos::initialize(argc, argv);
  {
    SimParams base;  // the seed's 2D scene (or the checkpoint's scene)
    base.dim = 2;
    base.N = N;
    InitialConfig c;
    Checkpoint ck;
    const RestartState* st = nullptr;
    if (!restart.empty()) {
      try {
        ck = read_checkpoint(restart);
        base = parse_scene(ck.scene_toml, restart + " (scene)", "", false);
      } catch (std::exception& e) {
        std::fprintf(stderr, "bench_work_precision: %s\n", e.what());
        Kokkos::finalize();
        return 2;
      }
      c = ck.config;
      st = &ck.state;
      N = base.N;
    } else {
      c = generate_bidisperse(2, N, base.size_ratio, base.large_share, base.phi, 1);
    }
    SimParams tight = base;  // the tightest numerics
    tight.cg_tol = 1e-12;
    tight.cg_max_iter = 50000;
    tight.disp_max = 5e-4;
    tight.integrator = Integrator::PredictorCorrector;
    tight.lub_delta = 1e-3;
    tight.preconditioner = Preconditioner::IC0;
    std::printf("# bench_work_precision: %dD %s N %d, %s concurrency %d, strain (b) %.3g, window (c) %.3g\n",
                base.dim, restart.empty() ? "seed scene from the generated configuration" : restart.c_str(), N,
                Kokkos::DefaultExecutionSpace::name(), Kokkos::DefaultExecutionSpace().concurrency(), strain_b,
                window);
    std::vector<Setting> all;
    // a knob's values, tightest first: each a copy of the tightest numerics with one member set
    auto values = [&](const std::string& k, std::initializer_list<double> vs, double SimParams::*member) {
      for (double v : vs) {
        Setting s{k, "", tight};
        char b[32];
        std::snprintf(b, sizeof b, "%.0e", v);
        s.value = b;
        s.p.*member = v;
        all.push_back(s);
      }
    };
    // two settings: the tightest numerics as `a`, and `b` = the same with one change
    auto two = [&](const std::string& k, const char* a, const char* b, void (*change)(SimParams&)) {
      Setting x{k, a, tight}, y{k, b, tight};
      change(y.p);
      all.push_back(x);
      all.push_back(y);
    };
    for (const std::string& k : split(knobs)) {
      if (k == "cg_tol")
        values(k, {1e-12, 1e-10, 1e-8, 1e-6, 1e-4, 1e-3}, &SimParams::cg_tol);
      else if (k == "disp_max")
        values(k, {5e-4, 1e-3, 2e-3, 5e-3, 1e-2}, &SimParams::disp_max);
      else if (k == "integrator") {
        two(k, "pc", "euler", [](SimParams& q) { q.integrator = Integrator::Euler; });
      } else if (k == "lub_delta") {
        values(k, {1e-4, 3e-4, 1e-3, 3e-3, 1e-2}, &SimParams::lub_delta);
      } else if (k == "preconditioner") {
        two(k, "ic0", "bjacobi", [](SimParams& q) { q.preconditioner = Preconditioner::BlockJacobi; });
      } else if (k == "defaults") {
        Setting a{k, "tightest", tight};
        Setting b{k, "scene", base};
        all.push_back(a);
        all.push_back(b);
      } else {
        std::fprintf(stderr, "unknown knob %s\n", k.c_str());
        return 2;
      }
    }
    FILE* f = std::fopen(csv.c_str(), "w");
    if (f)
      std::fprintf(f,
                   "knob,value,is_reference,ok,N,steps_b,strain_b,wall_b_s,time_per_strain_s,cg_iter_per_step,"
                   "gdot0,eta0,err_gdot0_rel,err_eta0_rel,pos_dev_max,window,steps_c,eta_mean,eta_se,z_mean,z_se,"
                   "d_eta_mean,d_eta_err,d_z_mean,d_z_err,message\n");
    std::printf("%-10s %6s %4s %6s %11s %8s %10s %10s %10s | %9s %9s %9s %9s %9s\n", "knob", "value", "ok", "steps",
                "t/strain[s]", "cg/step", "err_gdot0", "err_eta0", "pos_dev", "<eta_r>", "+-", "d<eta>", "<Z>", "d<Z>");
    std::string cur;
    Result ref;
    for (const Setting& s : all) {
      const bool is_ref = s.knob != cur;  // the first value of each knob is its tightest
      Result r = run_setting(s.p, c, st, strain_b, window);
      if (is_ref) {
        cur = s.knob;
        ref = r;
      }
      const double tps = r.strain_b > 0 ? r.wall_b / r.strain_b : NAN;
      const double eg = r.ok && ref.ok ? std::fabs(r.gdot0 - ref.gdot0) / std::fabs(ref.gdot0) : NAN;
      const double ee = r.ok && ref.ok ? std::fabs(r.eta0 - ref.eta0) / std::fabs(ref.eta0) : NAN;
      const double pd = r.ok && ref.ok ? max_dev(r.frame, ref.frame) : NAN;
      const double de = r.eta_mean - ref.eta_mean, dee = std::sqrt(r.eta_se * r.eta_se + ref.eta_se * ref.eta_se);
      const double dz = r.z_mean - ref.z_mean, dze = std::sqrt(r.z_se * r.z_se + ref.z_se * ref.z_se);
      std::printf("%-10s %6s %4s %6ld %11.3g %8.1f %10.2e %10.2e %10.2e | %9.4g %9.2g %9.2g %9.3g %9.2g%s%s\n",
                  s.knob.c_str(), s.value.c_str(), r.ok ? "yes" : "NO", r.steps_b, tps, r.cg_per_step, eg, ee, pd,
                  r.eta_mean, r.eta_se, de, r.z_mean, dz, r.ok ? "" : "  # ", r.message.c_str());
      std::fflush(stdout);
      if (f) {
        std::string m = r.message;
        for (char& ch : m)
          if (ch == '"' || ch == ',') ch = ' ';
        std::fprintf(f, "%s,%s,%d,%d,%d,%ld,%.6e,%.6e,%.6e,%.2f,%.10e,%.10e,%.4e,%.4e,%.4e,%.4e,%ld,%.8e,%.4e,%.6e,%.4e,"
                        "%.4e,%.4e,%.4e,%.4e,\"%s\"\n",
                     s.knob.c_str(), s.value.c_str(), (int)is_ref, (int)r.ok, N, r.steps_b, r.strain_b, r.wall_b, tps,
                     r.cg_per_step, r.gdot0, r.eta0, eg, ee, pd, window, r.steps_c, r.eta_mean, r.eta_se, r.z_mean,
                     r.z_se, de, dee, dz, dze, m.c_str());
        std::fflush(f);
      }
    }
    if (f) std::fclose(f);
    std::printf("# CSV: %s\n", csv.c_str());
  }
  Kokkos::finalize();
  return 0;
}
