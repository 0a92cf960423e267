// Stiff and extreme cases (docs/physics.md §9.3): analytic few-body checks and parameter sweeps.
//
// Tags: "[stiff]" = the fast subset CI runs (small N, short strains, < 90 s on 2 cores);
//       "[.long][stiff_long]" = the long set (hidden; run with  lfdem_tests "[stiff_long]").
//       (Not "[.long][stiff]": Catch2 runs a hidden test when a tag of it is named, so the
//       filter "[stiff]" would run the long set too.)
// Backends: every case is a BACKEND_TEST_CASE (tests/test_backend.hpp). The analytic few-body
// cases run in every backend configuration; the parameter sweeps are "[heavy]": serial and
// openmp2 only (tests/CMakeLists.txt). Measured per configuration (serial / openmp1 / openmp2 /
// openmp4, seconds, ctest -j1 on the 2-core VM with 4 background simulations, load average
// 7.7): kn 0.6 / 0.9 / 3.7 / 10.8, delta 0.3 / 0.3 / 1.6 / 2.6, phi 0.5 / 0.6 / 1.6 / 6.4,
// gamma_dot <= 0 3.4 / 4.2 / 23.4 / 44.9, friction 0.4 / 0.5 / 1.8 / 5.1, overlaps
// 0.3 / 0.4 / 1.6 / 3.4: the sweeps on openmp1 and openmp4 would add 80 s to the CI run; the
// few-body cases take 0.9 / 1.2 / 6.9 / 13.9 s together.
//
// Every sweep case is run by run_case(): it either reaches its strain (or step cap) or stops
// with a DivergenceError whose message names what happened and the strain. Each step's
// observables must be finite; dt must be > 0; the maximum overlap and the CG iteration
// statistics are reported on one "STIFF|" line per case (the table in docs/stiff-cases.md is
// made from these lines).
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <cstdio>
#include <functional>
#include <string>
#include <vector>

#include "src/core/errors.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"
#include "src/simulation.hpp"
#include "tests/test_backend.hpp"
#include "src/terms.hpp"

using namespace lfdem;

namespace {

bool finite_obs(const Observables& o) {
  const double v[] = {o.strain, o.time, o.dt, o.shear_rate, o.viscosity, o.viscosity_contact,
                      o.viscosity_hydro, o.viscosity_repulsive, o.N1, o.N2, o.Z, o.min_gap,
                      o.max_overlap, o.cg_residual};
  for (double x : v)
    if (!std::isfinite(x)) return false;
  return true;
}

enum class Expect { Complete, MayDiverge };

struct Outcome {
  std::string name;
  bool constructed = false, completed = false, diverged = false, nonfinite = false, bad_dt = false;
  std::string message;  // DivergenceError / InputError text
  long steps = 0;
  double strain = 0, dt_min = 1e300, dt_max = 0, dt_mean = 0, max_overlap = 0, eta_mean = 0, z_mean = 0;
  double rate_mean = 0;
  long cg_total = 0;
  int cg_max = 0;
  double wall = 0;
};

double wall_now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

void print_outcome(const Outcome& r) {
  std::printf(
      "STIFF| %-34s | %-9s | steps %6ld | strain %.4g | dt %.3g..%.3g (mean %.3g) | max_overlap %.3g | "
      "cg/step %.1f (max %d) | eta_r %.4g | Z %.3g | gdot %.3g | %.1f s%s%s\n",
      r.name.c_str(),
      !r.constructed ? (r.diverged ? "DIVERGE@0" : "SKIP")
                     : (r.completed ? "completed" : (r.diverged ? "DIVERGED" : "FAILED")),
      r.steps, r.strain, r.dt_min < 1e299 ? r.dt_min : 0.0, r.dt_max, r.dt_mean, r.max_overlap,
      r.steps > 0 ? (double)r.cg_total / r.steps : 0.0, r.cg_max, r.eta_mean, r.z_mean, r.rate_mean,
      r.wall, r.message.empty() ? "" : " | ", r.message.c_str());
  std::fflush(stdout);
}

// Advance to strain_end or max_steps.
Outcome run_case(const std::string& name, const SimParams& p, const InitialConfig& c,
                 double strain_end, long max_steps) {
  Outcome r;
  r.name = name;
  const double w0 = wall_now();
  std::unique_ptr<Simulation> sim;
  try {
    sim = std::make_unique<Simulation>(p, c);
  } catch (DivergenceError& e) {
    r.diverged = true;
    r.message = e.what();
    return r;
  }
  r.constructed = true;
  if (!finite_obs(sim->observables())) r.nonfinite = true;
  r.max_overlap = sim->observables().max_overlap;
  double dsum = 0, esum = 0, zsum = 0, gsum = 0;
  try {
    while (sim->strain() < strain_end && sim->steps() < max_steps) {
      sim->step();
      const Observables& o = sim->observables();
      if (!finite_obs(o)) r.nonfinite = true;
      if (!(o.dt > 0)) r.bad_dt = true;
      r.dt_min = std::min(r.dt_min, o.dt);
      r.dt_max = std::max(r.dt_max, o.dt);
      dsum += o.dt;
      esum += o.viscosity;
      zsum += o.Z;
      gsum += o.shear_rate;
      r.max_overlap = std::max(r.max_overlap, o.max_overlap);
      r.cg_total += o.cg_iterations;
      r.cg_max = std::max(r.cg_max, o.cg_iterations);
    }
    r.completed = true;
  } catch (DivergenceError& e) {
    r.diverged = true;
    r.message = e.what();
  }
  r.steps = sim->steps();
  r.strain = sim->strain();
  r.wall = wall_now() - w0;
  if (r.steps > 0) {
    r.dt_mean = dsum / r.steps;
    r.eta_mean = esum / r.steps;
    r.z_mean = zsum / r.steps;
    r.rate_mean = gsum / r.steps;
  }
  return r;
}

// The common checks of every case.
void check_outcome(Outcome r, Expect ex, double overlap_bound) {
  CHECK(r.max_overlap >= 0);  // 0 when no pair is in contact
  print_outcome(r);
  INFO("case " << r.name << ": " << r.message);
  CHECK_FALSE(r.nonfinite);
  CHECK_FALSE(r.bad_dt);
  if (r.diverged) {
    // a specific diagnosis: names the strain, and what
    CHECK(r.message.find("at strain") != std::string::npos);
    const bool named = r.message.find("CG") != std::string::npos ||
                       r.message.find("jammed") != std::string::npos ||
                       r.message.find("overlap") != std::string::npos ||
                       r.message.find("non-finite") != std::string::npos;
    CHECK(named);
  }
  if (ex == Expect::Complete) CHECK(r.completed);
  if (r.completed) {
    CHECK(r.steps > 0);
    CHECK(r.max_overlap <= overlap_bound);
  }
}

SimParams base2d() {
  SimParams p = lfdem_test::backend_params();  // the seed's 2D system
  p.dim = 2;
  p.N = 32;
  p.phi = 0.76;
  p.cg_tol = 1e-8;
  return p;
}

InitialConfig config_of(const SimParams& p, std::uint64_t seed = 5) {
  return generate_bidisperse(p.dim, p.N, p.size_ratio, p.large_share, p.phi, seed);
}

struct Case {
  std::string name;
  std::function<void(SimParams&)> set;
  Expect ex = Expect::Complete;
  double overlap_bound = 0.1;
  double strain = 0.02;
  long max_steps = 400;
};

void run_cases(const std::vector<Case>& cases, const SimParams& base, std::vector<Outcome>* out = nullptr) {
  for (const Case& k : cases) {
    SimParams p = base;
    k.set(p);
    InitialConfig c;
    try {
      c = config_of(p);
    } catch (InputError& e) {
      WARN("case " << k.name << " skipped: the generator refused the configuration: " << e.what());
      continue;
    }
    Outcome r = run_case(k.name, p, c, k.strain, k.max_steps);
    check_outcome(r, k.ex, k.overlap_bound);
    if (out) out->push_back(r);
  }
}

// two or three particles in an explicit box
InitialConfig few_body(int dim, double L, const std::vector<double>& pos, const std::vector<double>& rad,
                       double shear_disp = 0) {
  InitialConfig c;
  c.dim = dim;
  c.lx = L;
  c.ly = dim == 3 ? L : 0;
  c.lz = L;
  c.shear_disp = shear_disp;
  c.pos = pos;
  c.radius = rad;
  for (double a : rad) c.species.push_back(a > 1.0 ? 1 : 0);
  return c;
}

double pair_gap(const HostFrame& f, int i, int j) {
  // minimum image with the LE offset (enough for the small displacements here)
  double dx = f.pos[3 * j] - f.pos[3 * i], dy = f.pos[3 * j + 1] - f.pos[3 * i + 1],
         dz = f.pos[3 * j + 2] - f.pos[3 * i + 2];
  if (dz > 0.5 * f.lz) { dz -= f.lz; dx -= f.shear_disp; }
  if (dz < -0.5 * f.lz) { dz += f.lz; dx += f.shear_disp; }
  dx -= f.lx * std::round(dx / f.lx);
  if (f.dim == 3) dy -= f.ly * std::round(dy / f.ly);
  const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
  return 2 * r / (f.radius[i] + f.radius[j]) - 2;
}

}  // namespace

// ------------------------------------------------------------------------------------------
// Analytic few-body cases
// ------------------------------------------------------------------------------------------

// Two equal discs (a = 1) on a vertical line of centres, pushed apart by a repulsion that is
// constant to 1e-5 over the gap range (lambda = 1e4: F = exp(-h/lambda) = 1 - O(h/lambda)),
// squeeze lubrication (normal model: X^A, c_X = 1/(xi+delta)) plus Stokes drag only, a
// negligible imposed stress (sigma/sigma0 = 1e-6: the affine motion is 1e-6 of the normal one).
// Force balance on each disc: F = u (1 + 2 X^A) with X^A = 1/(4(xi+delta)), and dxi/dt = 2u:
//   dxi/dt = 4F (xi+delta)/(1 + 2(xi+delta))                      (docs/physics.md §12, sign reversed)
//   t(xi)  = [ln((xi+delta)/(xi0+delta)) + 2(xi - xi0)] / (4F).
namespace {
void squeeze_case(int dim, double delta) {
  {
      SimParams p = lfdem_test::backend_params();
      p.dim = dim;
      p.N = 2;
      p.control = Control::Stress;
      p.control_value = 1e-6;
      p.lubrication = LubModel::Normal;
      p.lub_delta = delta;
      p.friction = FrictionModel::None;
      set_term_value(p, "repulsion", "amplitude", 1.0);
      set_term_value(p, "repulsion", "length", 1e4);
      p.integrator = Integrator::PredictorCorrector;
      p.disp_max = 2e-4;
      p.cg_tol = 1e-13;
      p.apply_seed_conventions();  // F = 1 between unit discs (the seed's D* = 1; LF_DEM's 1/2)
      p.einstein_term = false;
      const double L = 20, xi0 = 0.01;
      const double y = dim == 3 ? 10.0 : 0.0;
      auto c = few_body(dim, L, {10, y, 9, 10, y, 11 + xi0}, {1, 1});
      Simulation sim(p, c);
      HostFrame f;
      double worst = 0, xi = xi0;
      long steps = 0;
      while (xi < 0.3 && steps < 200000) {
        sim.step();
        ++steps;
        sim.snapshot(f);
        xi = pair_gap(f, 0, 1);
        const double t_exact = (std::log((xi + delta) / (xi0 + delta)) + 2 * (xi - xi0)) / 4.0;
        worst = std::max(worst, std::fabs(sim.time() - t_exact) / std::max(t_exact, 0.05));
      }
      std::printf("STIFF| N=2 squeeze %dD delta=%g: %ld steps to xi=%.3f, t=%.6g, max rel. error of t(xi) %.3g, cg/step %d\n",
                  dim, delta, steps, xi, sim.time(), worst, sim.observables().cg_iterations);
      INFO("dim " << dim << " delta " << delta);
      CHECK(xi >= 0.3);
      CHECK(worst < 2e-3);
  }
}
}  // namespace

BACKEND_TEST_CASE("N=2: squeeze lubrication + drag separation follows the analytic t(xi)", "[stiff]") {
  for (int dim : {2, 3}) squeeze_case(dim, 1e-3);
}
BACKEND_TEST_CASE("long: N=2 squeeze for delta = 1e-2 and 1e-4", "[.long][stiff_long]") {
  for (int dim : {2, 3})
    for (double delta : {1e-2, 1e-4}) squeeze_case(dim, delta);
}

// Particles far apart (no pair within the lubrication range): the motion is affine, the spin
// is the vorticity, eta_r = 1 + 2.5 phi with the Einstein term (1 without), and under stress
// control gamma_dot = (sigma/sigma0) / eta_r. A triangle straddling the Lees-Edwards boundary
// at D_x = L_x/2 checks the LE wrap of affine motion.
BACKEND_TEST_CASE("N=2, N=3 free particles: affine motion, Omega = gamma_dot/2, eta_r = 1 + 2.5 phi", "[stiff]") {
  for (int dim : {2, 3}) {
    for (bool einstein : {true, false}) {
      SimParams p = lfdem_test::backend_params();
      p.dim = dim;
      p.N = 3;
      p.control = Control::Stress;
      p.control_value = 2.0;
      p.apply_seed_conventions();  // the switches one by one
      p.einstein_term = einstein;
      p.integrator = Integrator::Euler;
      p.disp_max = 1e-2;
      const double L = 30, y = dim == 3 ? 15.0 : 0.0;
      // z = 0.5 and z = L - 0.7 are near the LE boundary (their images across it, shifted by
      // D_x = 15, are 9 apart in x); the wrap is exercised as they move
      auto c = few_body(dim, L, {3, y, 0.5, 27, y, L - 0.7, 10, y, 15}, {1, 1.4, 1}, 0.5 * L);
      Simulation sim(p, c);
      HostFrame f0, f;
      sim.snapshot(f0);
      double phi = 0;
      for (double a : c.radius) phi += dim == 2 ? M_PI * a * a : 4.0 / 3 * M_PI * a * a * a;
      phi /= dim == 2 ? L * L : L * L * L;
      const double eta = einstein ? 1 + 2.5 * phi : 1.0;
      INFO("dim " << dim << " einstein " << einstein);
      CHECK(std::fabs(sim.observables().viscosity - eta) < 1e-10);
      CHECK(std::fabs(sim.observables().shear_rate - 2.0 / eta) < 1e-10);
      sim.set_next_stop_strain(0.4);
      while (sim.strain() < 0.4 - 1e-14) sim.step();
      sim.snapshot(f);
      const double g = sim.observables().shear_rate;
      double err_v = 0, err_w = 0, err_x = 0;
      for (int i = 0; i < 3; ++i) {
        err_v = std::max(err_v, std::fabs(f.vel[3 * i] - g * f.pos[3 * i + 2]));
        err_v = std::max(err_v, std::fabs(f.vel[3 * i + 2]));
        err_w = std::max(err_w, std::fabs(f.omega[3 * i + 1] - 0.5 * g));
        // affine displacement x0 + strain z0 (z does not change), modulo lx
        double dx = f.pos[3 * i] - (f0.pos[3 * i] + 0.4 * f0.pos[3 * i + 2]);
        dx -= L * std::round(dx / L);
        err_x = std::max(err_x, std::fabs(dx) + std::fabs(f.pos[3 * i + 2] - f0.pos[3 * i + 2]));
      }
      std::printf("STIFF| N=3 free %dD einstein=%d: eta_r %.12g (exact %.12g), |v-gdot z| %.2g, |w-gdot/2| %.2g, |x-affine| %.2g\n",
                  dim, (int)einstein, sim.observables().viscosity, eta, err_v, err_w, err_x);
      CHECK(err_v < 1e-10);
      CHECK(err_w < 1e-10);
      CHECK(err_x < 1e-9);
      CHECK(std::fabs(sim.strain() - 0.4) < 1e-12);
      // the LE offset followed the strain
      CHECK(std::fabs(std::fmod(f.shear_disp - f0.shear_disp - 0.4 * L + 10 * L, L)) < 1e-9);
    }
  }
}

// An equilateral triangle of equal discs exactly at contact, infinite friction, no repulsion.
// Pair forces are equal and opposite and the drags are equal, so the centroid has no
// non-affine velocity; by the triangle's D3 symmetry the strain cannot drive the rotational
// (A2) modes, so the cluster rotation rate and the mean spin are the vorticity gamma_dot/2.
BACKEND_TEST_CASE("N=3: rigid triangle at contact rotates with Omega = gamma_dot/2", "[stiff]") {
  for (double theta : {0.0, 0.3}) {
    SimParams p = lfdem_test::backend_params();
    p.dim = 2;
    p.N = 3;
    p.control = Control::Stress;
    p.control_value = 10.0;
    p.friction = FrictionModel::Infinite;
    set_term_value(p, "repulsion", "amplitude", 0);
    p.cg_tol = 1e-13;
    p.integrator = Integrator::PredictorCorrector;
    const double L = 20, cx = 10, cz = 10, R = 2.0 / std::sqrt(3.0);  // side 2 = contact
    std::vector<double> pos;
    for (int k = 0; k < 3; ++k) {
      const double a = theta + 2 * M_PI * k / 3;
      pos.insert(pos.end(), {cx + R * std::cos(a), 0.0, cz + R * std::sin(a)});
    }
    auto c = few_body(2, L, pos, {1, 1, 1});
    Simulation sim(p, c);
    HostFrame f;
    sim.snapshot(f);
    const double g = sim.observables().shear_rate;
    double mx = 0, mz = 0;
    for (int i = 0; i < 3; ++i) { mx += f.pos[3 * i] / 3; mz += f.pos[3 * i + 2] / 3; }
    double ux = 0, uz = 0, spin = 0, L2 = 0, Lz = 0;
    for (int i = 0; i < 3; ++i) {
      const double vx = f.vel[3 * i] - g * f.pos[3 * i + 2], vz = f.vel[3 * i + 2];  // non-affine
      ux += vx / 3;
      uz += vz / 3;
      spin += f.omega[3 * i + 1] / 3;
      const double dx = f.pos[3 * i] - mx, dz = f.pos[3 * i + 2] - mz;
      const double vxr = f.vel[3 * i] - g * mz, vzr = f.vel[3 * i + 2];  // relative to the centroid's affine
      Lz += dz * vxr - dx * vzr;
      L2 += dx * dx + dz * dz;
    }
    const double Om = Lz / L2;
    std::printf("STIFF| N=3 triangle theta=%.1f: contacts %d, gdot %.6g, centroid |U~| %.2g, Omega_c/gdot %.10f, <w>/gdot %.10f, cg %d\n",
                theta, sim.observables().n_contacts, g, std::hypot(ux, uz), Om / g, spin / g,
                sim.observables().cg_iterations);
    INFO("theta " << theta);
    CHECK(g > 0);
    CHECK(std::hypot(ux, uz) < 1e-9 * g);
    CHECK(std::fabs(Om / g - 0.5) < 1e-7);
    CHECK(std::fabs(spin / g - 0.5) < 1e-7);
    // and it keeps going under shear: bounded overlap, finite observables
    Outcome r = run_case("N=3 triangle mu=inf theta=" + std::to_string(theta), p, c, 0.1, 20000);
    check_outcome(r, Expect::Complete, 0.05);
  }
}

// A near-contact pair straddling the LE boundary at D_x = L_x/2 must evolve exactly as the same
// pair in the bulk (translation invariance).
BACKEND_TEST_CASE("N=2: a pair across the Lees-Edwards boundary at D_x = L_x/2 = the same pair in the bulk", "[stiff]") {
  for (int dim : {2, 3}) {
    SimParams p = lfdem_test::backend_params();
    p.dim = dim;
    p.N = 2;
    p.control = Control::Stress;
    p.control_value = 5.0;
    p.mu = 1.0;
    p.cg_tol = 1e-13;
    p.integrator = Integrator::Euler;
    const double L = 12, y = dim == 3 ? 6.0 : 0.0;
    const double dx = -1.2, dz = std::sqrt(std::pow(2.005, 2) - dx * dx);  // gap 0.0025 -> compressed by shear
    auto bulk = few_body(dim, L, {6, y, 5, 6 + dx, y, 5 + dz}, {1, 1});
    // p0 just below the top; p1 above it, i.e. past z = L: the constructor wraps it to the
    // bottom with x shifted by -D_x.
    auto le = few_body(dim, L, {6, y, L - 0.8, 6 + dx, y, L - 0.8 + dz}, {1, 1}, 0.5 * L);
    Simulation a(p, bulk), b(p, le);
    double dmax = 0;
    for (int k = 0; k < 300; ++k) {
      a.step();
      b.step();
      const auto &oa = a.observables(), &ob = b.observables();
      dmax = std::max({dmax, std::fabs(oa.min_gap - ob.min_gap), std::fabs(oa.viscosity - ob.viscosity) / oa.viscosity,
                       std::fabs(oa.shear_rate - ob.shear_rate) / oa.shear_rate});
    }
    std::printf("STIFF| N=2 across LE %dD: min_gap bulk %.6g LE %.6g, eta_r %.8g vs %.8g, contacts %d/%d, max rel. diff %.2g\n",
                dim, a.observables().min_gap, b.observables().min_gap, a.observables().viscosity,
                b.observables().viscosity, a.observables().n_contacts, b.observables().n_contacts, dmax);
    INFO("dim " << dim);
    CHECK(a.observables().min_gap < 0.4);  // the pair interacted
    CHECK(dmax < 1e-8);
  }
}

// ------------------------------------------------------------------------------------------
// Parameter sweeps (2D seed system unless stated; N = 32, strain 0.02 or a step cap)
// ------------------------------------------------------------------------------------------

BACKEND_TEST_CASE("stiffness kn = 1e3..1e6: runs, overlap falls with kn, dt adapts", "[stiff][heavy]") {
  std::vector<Outcome> out;
  std::vector<Case> cs;
  for (double kn : {1e3, 1e4, 1e5, 1e6})
    cs.push_back({"kn=" + std::to_string((int)kn), [kn](SimParams& p) { p.kn = kn; p.kt = 0.5 * kn; },
                  kn >= 1e6 ? Expect::MayDiverge : Expect::Complete, 0.2, 0.02, 300});
  SimParams b = base2d();
  b.phi = 0.80;  // the generator leaves contacts at t = 0 here: the springs matter from step 1
  run_cases(cs, b, &out);
  REQUIRE(out.size() == 4);
  for (const auto& o : out) CHECK(o.z_mean > 0);  // contacts were present
  CHECK(out[3].max_overlap < out[0].max_overlap);  // overlap ~ 1/kn
  // dt adapts: it is not the same for the softest and the stiffest springs
  const double ratio = out[0].dt_mean / out[3].dt_mean;
  INFO("mean dt kn=1e3 / kn=1e6 = " << ratio);
  CHECK((ratio > 1.1 || ratio < 1 / 1.1));
}

BACKEND_TEST_CASE("lubrication delta = 1e-2..1e-4, Stokes drag 1 and 1e-3", "[stiff][heavy]") {
  std::vector<Case> cs;
  for (double d : {1e-2, 1e-3, 1e-4})
    cs.push_back({"delta=" + std::to_string(d), [d](SimParams& p) { p.lub_delta = d; }});
  cs.push_back({"sd=1e-3", [](SimParams& p) { p.sd_coeff = 1e-3; }, Expect::MayDiverge});
  cs.push_back({"sd=1e-3 delta=1e-4", [](SimParams& p) { p.sd_coeff = 1e-3; p.lub_delta = 1e-4; }, Expect::MayDiverge});
  run_cases(cs, base2d());
}

BACKEND_TEST_CASE("phi = 0.5 .. beyond jamming, stress 1e-2 .. 1e4", "[stiff][heavy]") {
  std::vector<Case> cs;
  for (double phi : {0.5, 0.70, 0.80})
    cs.push_back({"2D phi=" + std::to_string(phi), [phi](SimParams& p) { p.phi = phi; },
                  phi >= 0.79 ? Expect::MayDiverge : Expect::Complete});
  for (double s : {1e-2, 1.0, 1e2, 1e4})
    cs.push_back({"sigma=" + std::to_string(s), [s](SimParams& p) { p.control_value = s; },
                  s >= 1e4 ? Expect::MayDiverge : Expect::Complete, s >= 1e4 ? 0.5 : 0.1, 0.02, 300});
  cs.push_back({"sigma=1e4 kn=1e6", [](SimParams& p) { p.control_value = 1e4; p.kn = 1e6; p.kt = 5e5; },
                Expect::MayDiverge, 0.1, 0.02, 300});
  cs.push_back({"rate control gdot=1", [](SimParams& p) { p.control = Control::Rate; p.control_value = 1; }});
  run_cases(cs, base2d());
  SimParams b3 = base2d();
  b3.dim = 3;
  b3.N = 40;
  b3.mu = 1;
  std::vector<Case> c3;
  for (double phi : {0.5, 0.56, 0.62})
    c3.push_back({"3D phi=" + std::to_string(phi), [phi](SimParams& p) { p.phi = phi; },
                  phi >= 0.6 ? Expect::MayDiverge : Expect::Complete, 0.1, 0.01, 150});
  run_cases(c3, b3);
}

BACKEND_TEST_CASE("stress control: gamma_dot <= 0 is integrated through, shear jammed after jam_steps", "[stiff][heavy]") {
  // Beyond jamming at a stress far below the repulsive yield stress the imposed stress cannot
  // drive the flow: gamma_dot <= 0 from the start.
  SimParams p = base2d();
  p.N = 64;
  p.phi = 0.80;
  p.control_value = 1e-2;
  const InitialConfig c = generate_bidisperse(2, p.N, p.size_ratio, p.large_share, p.phi, p.seed);
  p.jam_steps = 0;  // stop at the first gamma_dot <= 0
  const Outcome a = run_case("sigma=1e-2 phi=0.80 jam_steps=0", p, c, 0.05, 100000);
  print_outcome(a);
  REQUIRE(a.diverged);
  CHECK(a.message.find("shear jammed: gamma_dot <= 0 at strain") != std::string::npos);
  p.jam_steps = 40;  // integrate through gamma_dot <= 0 for up to 40 consecutive steps
  const Outcome b = run_case("sigma=1e-2 phi=0.80 jam_steps=40", p, c, 0.05, 3000);
  check_outcome(b, Expect::MayDiverge, 0.1);
  CHECK(b.steps > a.steps + 40);  // it went on through the first gamma_dot <= 0
  if (b.diverged) CHECK(b.message.find("40 consecutive steps (jam_steps)") != std::string::npos);
}

BACKEND_TEST_CASE("friction mu = 0, 1, 100, infinite; size ratio 1.4 and 4", "[stiff][heavy]") {
  std::vector<Case> cs;
  // at phi = 0.80 (contacts from t = 0)
  cs.push_back({"mu=0 (frictionless)", [](SimParams& p) { p.friction = FrictionModel::None; p.mu = 0; }});
  cs.push_back({"mu=1", [](SimParams& p) { p.mu = 1; }});
  cs.push_back({"mu=100", [](SimParams& p) { p.mu = 100; }, Expect::MayDiverge});
  cs.push_back({"mu=inf (model 3)", [](SimParams& p) { p.friction = FrictionModel::Infinite; }, Expect::MayDiverge});
  SimParams b = base2d();
  b.phi = 0.80;  // contacts from t = 0
  run_cases(cs, b);
  std::vector<Case> sr;
  sr.push_back({"size ratio 4 phi=0.76", [](SimParams& p) { p.size_ratio = 4; }});
  sr.push_back({"size ratio 4 3D phi=0.5", [](SimParams& p) { p.size_ratio = 4; p.dim = 3; p.N = 40; p.phi = 0.5; },
                Expect::Complete, 0.1, 0.01, 200});
  run_cases(sr, base2d());
}

BACKEND_TEST_CASE("initial overlaps and particles exactly at contact", "[stiff][heavy]") {
  // (a) the generated configuration compressed by 2%: pair overlaps up to a few percent at t = 0
  SimParams p = base2d();
  auto c = config_of(p);
  for (double& x : c.pos) x *= 0.98;
  c.lx *= 0.98;
  c.lz *= 0.98;
  Outcome r = run_case("initial overlaps (box x0.98)", p, c, 0.02, 400);
  check_outcome(r, Expect::MayDiverge, 0.1);
  // (b) a square lattice of discs exactly at contact (xi = 0 for every neighbour pair)
  const int m = 4;
  InitialConfig s;
  s.dim = 2;
  s.lx = s.lz = 2.0 * m;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < m; ++j) {
      s.pos.insert(s.pos.end(), {1.0 + 2 * i, 0.0, 1.0 + 2 * j});
      s.radius.push_back(1.0);
      s.species.push_back(0);
    }
  SimParams q = base2d();
  q.N = m * m;
  for (auto fm : {FrictionModel::Coulomb, FrictionModel::Infinite}) {
    q.friction = fm;
    Outcome t = run_case(std::string("square lattice at contact ") + (fm == FrictionModel::Infinite ? "mu=inf" : "mu=100"),
                         q, s, 0.05, 2000);
    check_outcome(t, Expect::MayDiverge, 0.1);
  }
}

// ------------------------------------------------------------------------------------------
// The full set (hidden): larger N, longer strains, the extreme corners together.
// ------------------------------------------------------------------------------------------
BACKEND_TEST_CASE("long: N = 500 sweeps over kn, delta, phi, sigma, mu, size ratio", "[.long][stiff_long]") {
  SimParams b = base2d();
  b.N = 500;
  std::vector<Case> cs;
  for (double kn : {1e3, 1e4, 1e5, 1e6})
    cs.push_back({"L kn=" + std::to_string((int)kn), [kn](SimParams& p) { p.kn = kn; p.kt = 0.5 * kn; },
                  Expect::Complete, 0.2, 0.1, 5000});
  for (double d : {1e-2, 1e-4})
    cs.push_back({"L delta=" + std::to_string(d), [d](SimParams& p) { p.lub_delta = d; }, Expect::Complete, 0.2, 0.1, 5000});
  for (double phi : {0.5, 0.78, 0.80})
    cs.push_back({"L phi=" + std::to_string(phi), [phi](SimParams& p) { p.phi = phi; },
                  phi >= 0.78 ? Expect::MayDiverge : Expect::Complete, 0.2, 0.1, 5000});
  for (double s : {1e-2, 1e-1, 1e3, 1e4})
    cs.push_back({"L sigma=" + std::to_string(s), [s](SimParams& p) { p.control_value = s; },
                  Expect::MayDiverge, 0.5, 0.05, 5000});
  for (double mu : {0.0, 1.0})
    cs.push_back({"L mu=" + std::to_string(mu), [mu](SimParams& p) {
                    p.mu = mu;
                    if (mu == 0) p.friction = FrictionModel::None;
                  }, Expect::Complete, 0.2, 0.1, 5000});
  cs.push_back({"L mu=inf", [](SimParams& p) { p.friction = FrictionModel::Infinite; }, Expect::MayDiverge, 0.2, 0.1, 5000});
  cs.push_back({"L size ratio 4", [](SimParams& p) { p.size_ratio = 4; }, Expect::Complete, 0.2, 0.1, 5000});
  cs.push_back({"L sd=1e-3", [](SimParams& p) { p.sd_coeff = 1e-3; }, Expect::MayDiverge, 0.2, 0.1, 5000});
  run_cases(cs, b);
  SimParams b3 = base2d();
  b3.dim = 3;
  b3.N = 500;
  b3.mu = 1;
  b3.integrator = Integrator::PredictorCorrector;
  std::vector<Case> c3;
  for (double phi : {0.5, 0.58, 0.62})
    c3.push_back({"L 3D phi=" + std::to_string(phi), [phi](SimParams& p) { p.phi = phi; }, Expect::MayDiverge, 0.2, 0.05, 3000});
  run_cases(c3, b3);
}
