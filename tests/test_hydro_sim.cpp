// The Simulation driver on the backend under test: bitwise repeatability, bitwise restart,
// divergence handling, landing on output strains, 2D = in-plane part of 3D; and Serial = the
// default space.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>
#include <cmath>
#include <initializer_list>
#include <string>

#include "src/convert.hpp"
#include "src/core/errors.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"
#include "src/simulation.hpp"
#include "kernels/host_tasks.hpp"
#include "tests/test_backend.hpp"

using namespace lfdem;
using Catch::Approx;

namespace {
SimParams small_params() {
  SimParams p = lfdem_test::backend_params();
  p.dim = 2;
  p.N = 24;
  p.phi = 0.76;
  p.control = Control::Stress;
  p.control_value = 50.0;
  p.kn = 1e4;
  p.kt = 5e3;
  p.mu = 1.0;
  p.integrator = Integrator::PredictorCorrector;
  p.disp_max = 2e-3;
  p.cg_tol = 1e-10;
  return p;
}
InitialConfig small_config(const SimParams& p) {
  return generate_bidisperse(p.dim, p.N, p.size_ratio, p.large_share, p.phi, 3);
}
// n steps of each simulation in turn; the largest contact count of the first one
int run_steps(int n, std::initializer_list<Simulation*> sims) {
  int contacts = 0;
  for (int k = 0; k < n; ++k) {
    for (Simulation* s : sims) s->step();
    contacts = std::max(contacts, (*sims.begin())->observables().n_contacts);
  }
  return contacts;
}
// small_params() with Euler steps
SimParams euler_params() {
  SimParams p = small_params();
  p.integrator = Integrator::Euler;
  return p;
}
// `steps` steps of a, then its restart state
RestartState state_after(Simulation& a, int steps) {
  for (int k = 0; k < steps; ++k) a.step();
  RestartState st;
  a.export_state(st);
  return st;
}
// a and b in the same state, bit for bit (radii, positions, velocities, rotations, contacts,
// viscosity)
void check_same_state(const Simulation& a, const Simulation& b) {
  HostFrame fa, fb;
  a.snapshot(fa);
  b.snapshot(fb);
  CHECK(fa.radius == fb.radius);
  CHECK(fa.pos == fb.pos);
  CHECK(fa.vel == fb.vel);
  CHECK(fa.omega == fb.omega);
  CHECK(fa.c_p0 == fb.c_p0);
  CHECK(fa.c_ft == fb.c_ft);
  CHECK(a.observables().viscosity == b.observables().viscosity);
  CHECK(a.observables().energy == b.observables().energy);  // a sum over pairs (rounding: see evaluate.cpp)
}
// `steps` steps, a restart state, `steps` more; the same from the state: bitwise equal
void check_restart_continues(const SimParams& q, const InitialConfig& c, int steps) {
  Simulation a(q, c);
  const RestartState st = state_after(a, steps);
  for (int k = 0; k < steps; ++k) a.step();
  Simulation b(q, c);
  b.import_state(st);
  for (int k = 0; k < steps; ++k) b.step();
  check_same_state(a, b);
  CHECK(a.strain() == b.strain());
}
double maxdiff(const std::vector<double>& a, const std::vector<double>& b) {
  double m = 0;
  for (size_t i = 0; i < a.size(); ++i) m = std::max(m, std::fabs(a[i] - b[i]));
  return m;
}
}  // namespace

BACKEND_TEST_CASE("two runs on the backend under test are bitwise identical", "[hydro][sim]") {
  const auto p = euler_params();  // (PC is covered by the LF_DEM run and the stop-strain test)
  auto c = small_config(p);
  Simulation a(p, c), b(p, c);
  const int contacts = run_steps(100, {&a, &b});
  INFO(a.active_terms());
  CHECK(contacts > 0);  // the run exercises dashpots and friction
  check_same_state(a, b);
  CHECK(a.strain() == b.strain());
  CHECK(a.observables().cg_iterations > 0);
}

TEST_CASE("Serial and the default space give the same trajectory", "[hydro][sim][backend]") {
  auto p = euler_params();
  p.backend = "default";
  auto c = small_config(p);
  auto ps = p;
  ps.backend = "serial";
  Simulation a(p, c), s(ps, c);
  const int contacts = run_steps(100, {&a, &s});
  CHECK(contacts > 0);
  HostFrame fa, fs;
  a.snapshot(fa);
  s.snapshot(fs);
  CHECK(maxdiff(fa.pos, fs.pos) < 1e-10);
  CHECK(maxdiff(fa.vel, fs.vel) < 1e-10 * 50);
  CHECK(std::fabs(a.strain() - s.strain()) < 1e-10);
  CHECK(a.observables().viscosity == Approx(s.observables().viscosity).epsilon(1e-8));
  CHECK(a.observables().cg_iterations > 0);
}

BACKEND_TEST_CASE("export_state / import_state continue bit-identically", "[hydro][sim]") {
  const auto p = euler_params();
  auto c = small_config(p);
  Simulation a(p, c);
  const RestartState st = state_after(a, 30);
  for (int k = 0; k < 30; ++k) a.step();
  Simulation b(p, c);
  b.import_state(st);
  CHECK(b.steps() == 30);
  for (int k = 0; k < 30; ++k) b.step();
  check_same_state(a, b);
  CHECK(a.strain() == b.strain());
  CHECK(a.time() == b.time());
}

BACKEND_TEST_CASE("rate control: the restart state holds one solve column and continues bit-identically",
                  "[hydro][sim]") {
  auto p = small_params();
  p.control = Control::Rate;
  p.control_value = 2.0;
  auto c = small_config(p);
  Simulation a(p, c);
  RestartState st = state_after(a, 20);
  const size_t rows = (size_t)p.N * 3;  // 2D: three unknowns per particle
  REQUIRE(st.reals.at("cg_warm_start").size() == rows);  // one right-hand side under rate control
  REQUIRE(st.reals.at("u_nonaffine").size() == rows);
  for (int k = 0; k < 20; ++k) a.step();
  {
    Simulation b(p, st);
    CHECK(b.steps() == 20);
    for (int k = 0; k < 20; ++k) b.step();
    check_same_state(a, b);
    CHECK(a.strain() == b.strain());
  }
  // checkpoints written before held a second, unused column here: still read, same result
  RestartState old = st;
  auto& w = old.reals.at("cg_warm_start");
  w.resize(2 * rows, 123.0);
  Simulation b(p, old);
  for (int k = 0; k < 20; ++k) b.step();
  check_same_state(a, b);
  // a wrong size is refused, naming the entry
  w.resize(rows + 1);
  CHECK_THROWS_WITH(Simulation(p, old), Catch::Matchers::ContainsSubstring("cg_warm_start"));
}

BACKEND_TEST_CASE("a simulation built from a restart state evaluates nothing and continues bit-identically",
                  "[hydro][sim]") {
  for (auto integ : {Integrator::Euler, Integrator::PredictorCorrector}) {
    auto p = small_params();
    p.integrator = integ;
    auto c = small_config(p);
    Simulation a(p, c);
    CHECK(a.phase_times().evaluations == 1);  // a new run: the state at t = 0, once
    const RestartState st = state_after(a, 30);
    const Observables at30 = a.observables();
    Simulation b(p, st);
    CHECK(b.phase_times().evaluations == 0);
    CHECK(b.steps() == 30);
    CHECK(b.observables().viscosity == at30.viscosity);
    CHECK(b.observables().n_contacts == at30.n_contacts);
    // the configuration the state holds, in input order, is the run's at step 30
    const InitialConfig k = restart_configuration(st);
    HostFrame fa0;
    a.snapshot(fa0);
    CHECK(k.pos == fa0.pos);
    CHECK(k.radius == fa0.radius);
    CHECK(k.species == fa0.species);
    run_steps(30, {&a, &b});
    check_same_state(a, b);
    CHECK(a.strain() == b.strain());
  }
  RestartState broken;
  CHECK_THROWS_AS(restart_configuration(broken), InputError);
}

BACKEND_TEST_CASE("restart states store observables by name; the older fixed-position layout still restarts",
                  "[hydro][sim]") {
  const auto p = euler_params();
  auto c = small_config(p);
  Simulation a(p, c);
  RestartState st = state_after(a, 30);
  const Observables o = a.observables();
  CHECK(st.reals.at("obs.viscosity").at(0) == o.viscosity);
  CHECK(st.reals.at("obs.stress_contact_xz").at(0) == o.stress[1][2]);
  CHECK(st.reals.at("obs.step").at(0) == (double)o.step);
  CHECK(st.reals.count("observables") == 0);
  // the layout of checkpoints written before: "observables" (14), ints "observables" (3),
  // "observables_ext" (10 + 24)
  RestartState old = st;
  for (auto it = old.reals.begin(); it != old.reals.end();)
    it = it->first.rfind("obs.", 0) == 0 || it->first == "max_wna" ? old.reals.erase(it) : std::next(it);
  old.reals["observables"] = {o.strain, o.time, o.dt, o.shear_rate, o.viscosity, o.viscosity_contact,
                              o.viscosity_hydro, o.viscosity_repulsive, o.N1, o.N2, o.Z, o.min_gap,
                              o.max_overlap, o.cg_residual};
  old.ints["observables"] = {o.cg_iterations, o.n_contacts, o.step};
  std::vector<double> e = {o.contact_number, o.frictional_contact_number, (double)o.n_interactions,
                           o.max_velocity, o.max_angular_velocity, o.max_tangential_displacement,
                           o.pressure, o.pressure_contact, st.reals.at("max_wna").at(0), o.energy};
  for (int g = 0; g < 4; ++g)
    for (int k = 0; k < 6; ++k) e.push_back(o.stress[g][k]);
  old.reals["observables_ext"] = e;
  for (int k = 0; k < 30; ++k) a.step();
  for (const RestartState* s : {&st, &old}) {
    Simulation b(p, c);
    b.import_state(*s);
    CHECK(b.observables().viscosity == o.viscosity);
    CHECK(b.observables().n_interactions == o.n_interactions);
    CHECK(b.observables().stress[3][0] == o.stress[3][0]);
    for (int k = 0; k < 30; ++k) b.step();
    check_same_state(a, b);
  }
  // an entry a checkpoint lacks (an observable added after it was written) keeps its default
  RestartState missing = st;
  missing.reals.erase("obs.energy");
  Simulation m(p, c);
  m.import_state(missing);
  CHECK(m.observables().energy == 0);
  CHECK(m.observables().viscosity == o.viscosity);
}

BACKEND_TEST_CASE("particles are kept in a spatial order inside; I/O is in the input order", "[hydro][sim]") {
  auto p = euler_params();
  p.N = 200;
  auto c = small_config(p);
  Simulation a(p, c);
  HostFrame f;
  a.snapshot(f);
  REQUIRE((int)f.radius.size() == p.N);
  for (int i = 0; i < p.N; ++i) {
    CHECK(f.radius[i] == c.radius[i]);
    for (int k : {0, 2}) CHECK(f.pos[3 * i + k] == c.pos[3 * i + k]);  // the generator's box frame
  }
  RestartState st;
  a.export_state(st);
  const auto& perm = st.ints.at("perm");
  REQUIRE((int)perm.size() == p.N);
  // internal order: z slabs ascending
  const auto& pos = st.reals.at("pos");
  int descents = 0;
  for (int i = 1; i < p.N; ++i) descents += pos[3 * i + 2] < pos[3 * (i - 1) + 2] - 3.0;
  CHECK(descents == 0);
  int moved = 0;
  for (int i = 0; i < p.N; ++i) moved += perm[i] != i;
  CHECK(moved > p.N / 2);  // the generator's order is not spatial
  // contacts in the snapshot: input indices, p0 < p1
  for (int k = 0; k < 200; ++k) a.step();
  a.snapshot(f);
  REQUIRE(!f.c_p0.empty());
  for (size_t k = 0; k < f.c_p0.size(); ++k) CHECK(f.c_p0[k] < f.c_p1[k]);
}

BACKEND_TEST_CASE("a restart state in input order (checkpoints before the spatial order) continues bit-identically",
                  "[hydro][sim]") {
  const auto p = euler_params();
  auto c = small_config(p);
  Simulation a(p, c);
  const RestartState st = state_after(a, 30);
  // rewrite it as a legacy state: no perm, every array in input order, pair keys (p0 < p1) in
  // input indices with the tangential displacement of the re-oriented pairs negated
  const auto perm = st.ints.at("perm");
  const int n = p.N, nd = p.dim == 2 ? 3 : 6;
  RestartState old = st;
  old.ints.erase("perm");
  for (const char* k : {"pos", "vel", "omega"}) {
    const auto& v = st.reals.at(k);
    auto& o = old.reals[k];
    for (int i = 0; i < n; ++i)
      for (int a = 0; a < 3; ++a) o[3 * perm[i] + a] = v[3 * i + a];
  }
  for (int i = 0; i < n; ++i) old.reals["radius"][perm[i]] = st.reals.at("radius")[i];
  {
    const auto& x = st.reals.at("cg_warm_start");
    const auto& u = st.reals.at("u_nonaffine");
    const size_t nr = (size_t)n * nd;
    for (size_t r = 0; r < nr; ++r) {
      const size_t q = (size_t)perm[r / nd] * nd + r % nd;
      old.reals["cg_warm_start"][q] = x[r];
      old.reals["cg_warm_start"][nr + q] = x[nr + r];
      old.reals["u_nonaffine"][q] = u[r];
    }
    // the CG guess history (K columns of nr each), like the warm start
    for (const char* k : {"cg_guess_x", "cg_guess_p"}) {
      const auto& v = st.reals.at(k);
      auto& o = old.reals[k];
      const size_t cols = v.size() / nr;
      REQUIRE(cols * nr == v.size());
      for (size_t c = 0; c < cols; ++c)
        for (size_t r = 0; r < nr; ++r) o[c * nr + (size_t)perm[r / nd] * nd + r % nd] = v[c * nr + r];
    }
  }
  const auto& keys = st.ints.at("contact_pairs");
  const size_t m = keys.size() / 2;
  REQUIRE(m > 0);
  int flipped = 0;
  for (size_t k = 0; k < m; ++k) {
    long long a0 = perm[keys[2 * k]], a1 = perm[keys[2 * k + 1]];
    double sg = 1;
    if (a0 > a1) {
      std::swap(a0, a1);
      sg = -1;
      ++flipped;
    }
    old.ints["contact_pairs"][2 * k] = a0;
    old.ints["contact_pairs"][2 * k + 1] = a1;
    for (int a = 0; a < 3; ++a) {
      old.reals["contact_ut"][3 * k + a] = sg * st.reals.at("contact_ut")[3 * k + a];
      old.reals["contact_ur"][3 * k + a] = sg * st.reals.at("contact_ur")[3 * k + a];
    }
  }
  CHECK(flipped > 0);  // the sign flip is exercised
  Simulation b(p, c);
  b.import_state(old);
  run_steps(30, {&a, &b});
  check_same_state(a, b);
}

BACKEND_TEST_CASE("restart as the run loop does it (configuration of the checkpoint, whose spatial order differs) is bit-identical",
                  "[hydro][sim]") {
  auto p = euler_params();
  p.N = 100;
  auto c = small_config(p);
  double amax = 0;
  for (double r : c.radius) amax = std::max(amax, r);
  Simulation a(p, c);
  RestartState st;
  HostFrame f;
  bool differs = false;
  for (int k = 0; k < 4000 && !differs; ++k) {
    a.step();
    if (k % 10 != 9) continue;
    a.snapshot(f);
    const auto sp = spatial_order(frame_to_config(f), 2 * amax);
    a.export_state(st);
    const auto& perm = st.ints.at("perm");
    // the orders differ at a place where the radii differ (what a wrong re-ordering would show)
    for (int i = 0; i < p.N && !differs; ++i) differs = c.radius[sp[i]] != c.radius[perm[i]];
  }
  REQUIRE(differs);  // a fresh Simulation of this configuration would order the particles otherwise
  InitialConfig c2 = frame_to_config(f);
  c2.strain = a.strain();
  Simulation b(p, c2);
  b.import_state(st);
  // the same with the configuration translated by lx/2 (a symmetry; import_state sets the
  // positions anyway): the fresh spatial order differs from the stored one almost everywhere
  InitialConfig c3 = c2;
  for (int i = 0; i < p.N; ++i) c3.pos[3 * i] = std::fmod(c3.pos[3 * i] + 0.5 * c3.lx, c3.lx);
  Simulation b3(p, c3);
  b3.import_state(st);
  run_steps(30, {&a, &b, &b3});
  check_same_state(a, b);
  check_same_state(a, b3);
}

BACKEND_TEST_CASE("divergence is reported with the strain and the last good state is kept", "[hydro][sim]") {
  auto p = small_params();
  auto c = small_config(p);
  {  // CG failure (iteration cap) at the first evaluation
    auto q = p;
    q.cg_max_iter = 1;
    q.cg_tol = 1e-14;
    std::string msg;
    try {
      Simulation b(q, c);
    } catch (const DivergenceError& e) {
      msg = e.what();
    }
    INFO(msg);
    CHECK(msg.find("CG did not converge") != std::string::npos);
    CHECK(msg.find("at strain 0") != std::string::npos);
  }
  // overlap beyond max_overlap_abort during a step: the state before the step is kept
  auto q = p;
  q.max_overlap_abort = 2e-4;
  Simulation a(q, c);
  REQUIRE(a.observables().max_overlap <= 2e-4);
  std::string msg;
  HostFrame before, after;
  double s_before = 0;
  long n_before = 0;
  for (int k = 0; k < 3000 && msg.empty(); ++k) {
    a.snapshot(before);
    s_before = a.strain();
    n_before = a.steps();
    try {
      a.step();
    } catch (const DivergenceError& e) {
      msg = e.what();
    }
  }
  INFO(msg);
  REQUIRE(!msg.empty());
  CHECK(msg.find("overlap") != std::string::npos);
  CHECK(msg.find("at strain") != std::string::npos);
  a.snapshot(after);
  CHECK(a.strain() == s_before);
  CHECK(a.steps() == n_before);
  CHECK(after.pos == before.pos);
  CHECK(after.vel == before.vel);
  CHECK(after.c_p0 == before.c_p0);
}

BACKEND_TEST_CASE("set_next_stop_strain lands exactly on the output strain", "[hydro][sim]") {
  for (int integ = 0; integ < 2; ++integ) {
    auto p = small_params();
    p.integrator = integ ? Integrator::PredictorCorrector : Integrator::Euler;
    auto c = small_config(p);
    Simulation a(p, c);
    const double target = 0.0123;
    a.set_next_stop_strain(target);
    int k = 0;
    while (a.strain() < target && k < 100000) {
      a.step();
      ++k;
    }
    INFO("integrator " << integ << " steps " << k);
    CHECK(a.strain() == target);
    CHECK(a.observables().strain == target);
    CHECK(a.observables().dt > 0);
    CHECK(a.time() > 0);
  }
}

BACKEND_TEST_CASE("a monolayer in 3D gives the 2D in-plane velocities (rate control)", "[hydro][sim]") {
  auto p = small_params();
  p.control = Control::Rate;
  p.control_value = 1.0;
  p.N = 24;
  auto c2 = small_config(p);
  InitialConfig c3 = c2;
  c3.dim = 3;
  c3.ly = 12.0;  // one layer, no y images within range
  for (int i = 0; i < c3.n(); ++i) c3.pos[3 * i + 1] = 6.0;
  auto p3 = p;
  p3.dim = 3;
  p.cg_tol = p3.cg_tol = 1e-13;
  Simulation s2(p, c2), s3(p3, c3);
  HostFrame f2, f3;
  s2.snapshot(f2);
  s3.snapshot(f3);
  double m = 0, vmax = 0;
  for (int i = 0; i < c2.n(); ++i) {
    for (int a : {0, 2}) {
      m = std::max(m, std::fabs(f2.vel[3 * i + a] - f3.vel[3 * i + a]));
      vmax = std::max(vmax, std::fabs(f2.vel[3 * i + a] - f2.pos[3 * i + 2] * (a == 0)));
    }
    m = std::max(m, std::fabs(f2.omega[3 * i + 1] - f3.omega[3 * i + 1]));
    CHECK(f3.vel[3 * i + 1] == 0.0);
    CHECK(f3.omega[3 * i] == 0.0);
  }
  INFO("max difference " << m << " max non-affine speed " << vmax);
  CHECK(vmax > 1e-3);
  CHECK(m < 1e-9);
  CHECK(s2.observables().n_contacts == s3.observables().n_contacts);
}

BACKEND_TEST_CASE("no lubrication and no dashpot: a direct block-diagonal solve", "[hydro][sim]") {
  auto p = small_params();
  p.lubrication = LubModel::None;
  p.contact_relaxation_time = 0;
  p.contact_relaxation_time_tan = 0;
  auto c = small_config(p);
  Simulation a(p, c);
  for (int k = 0; k < 10; ++k) a.step();
  CHECK(a.observables().cg_iterations == 0);
  CHECK(std::isfinite(a.observables().viscosity));
  CHECK(a.observables().shear_rate > 0);
  CHECK(a.active_terms().find("lubrication=off") != std::string::npos);
  // with lubrication the dashpot with t_t > 0 is rejected (LF_DEM's rule)
  auto q = small_params();
  q.contact_relaxation_time_tan = 1e-3;
  CHECK_THROWS_AS(Simulation(q, c), InputError);
}

// dt_rule local_error (src/sim/integrator.cpp control_local_error): the kept steps' error
// estimate stays within the rejection bound and near the tolerance, a tighter tolerance takes
// more steps over the same strain, rejected steps are taken again, and the controller's next
// dt is restart state (without it a restarted run would start again from the disp_max rule).
BACKEND_TEST_CASE("dt_rule local_error: the error estimate follows the tolerance and restarts bit-identically",
                  "[hydro][sim]") {
  auto p = euler_params();
  p.dt_rule = DtRule::LocalError;
  p.disp_max = 1e-2;  // the cap: the controller, not the displacement rule, sets dt
  auto c = small_config(p);
  auto steps_to = [&](double tol, double strain, double* mean, double* mx, long* rejected) {
    auto q = p;
    q.local_error_tol = tol;
    Simulation s(q, c);
    s.set_next_stop_strain(strain);
    while (s.strain() < strain) s.step();
    const PhaseTimes& ph = s.phase_times();
    *mean = ph.local_error_sum / ph.steps;
    *mx = ph.local_error_max;
    *rejected = ph.rejected_steps;
    return s.steps();
  };
  double m4, x4, m6, x6;
  long r4, r6;
  const long n4 = steps_to(1e-4, 0.05, &m4, &x4, &r4);
  const long n6 = steps_to(1e-6, 0.05, &m6, &x6, &r6);
  INFO("tol 1e-4: " << n4 << " steps, mean " << m4 << " max " << x4 << " rejected " << r4);
  INFO("tol 1e-6: " << n6 << " steps, mean " << m6 << " max " << x6 << " rejected " << r6);
  CHECK(n6 > 3 * n4);  // Euler: error ~ dt^2, so ~10x fewer steps per 100x tolerance
  CHECK(x4 <= 4e-4);   // kRejectFactor x tol: larger errors are taken again
  CHECK(x6 <= 4e-6);
  CHECK(m4 > 1e-5);  // the controller uses the tolerance, not far below it
  CHECK(m4 < 2e-4);
  CHECK(m6 > 1e-7);
  CHECK(m6 < 2e-6);
  // bitwise restart with the controller's state
  auto q = p;
  q.local_error_tol = 1e-5;
  check_restart_continues(q, c, 40);
}

// [solver] cg_rate_error (src/sim/sim_impl.hpp solve_tol): under stress control each step's
// solve runs to cg_rate_error / (1 + A) clamped to [cg_tol, cg_tol_max]; at a state where
// contacts carry little of the stress that is looser than cg_tol, so fewer CG iterations than
// the fixed tolerance over the same steps; the rule off (0, or cg_tol_max <= cg_tol) is
// bitwise the fixed tolerance; rate control always solves at cg_tol; the amplification the
// next solve uses is restart state.
BACKEND_TEST_CASE("cg_rate_error: looser solves within [cg_tol, cg_tol_max], off is the fixed tolerance, restarts bit-identically",
                  "[hydro][sim]") {
  auto p = euler_params();
  p.phi = 0.70;            // few contacts: A ~ 1, the rule loosens
  p.control_value = 5.0;
  p.cg_tol = 1e-8;
  p.cg_tol_max = 1e-2;  // wide: the rule's own value decides each tolerance (no clamp)
  auto c = small_config(p);
  auto run = [&](const SimParams& q, int steps, std::vector<double>* eta) {
    Simulation s(q, c);
    for (int k = 0; k < steps; ++k) {
      s.step();
      if (eta) eta->push_back(s.observables().viscosity);
      REQUIRE(s.observables().cg_residual <= q.cg_tol_max);
    }
    return s.phase_times();
  };
  auto off = p;
  off.cg_rate_error = 0;
  auto on = p;
  on.cg_rate_error = 1e-4;
  auto capped = on;
  capped.cg_tol_max = off.cg_tol;  // the ceiling at the floor: the rule is off
  std::vector<double> e_off, e_on, e_capped;
  const PhaseTimes a = run(off, 60, &e_off), b = run(on, 60, &e_on), d = run(capped, 60, &e_capped);
  INFO("fixed: " << a.cg_iterations << " CG it; rule: " << b.cg_iterations << " CG it, tolerance " << b.cg_tol_min
                 << " to " << b.cg_tol_max << ", geometric mean " << std::pow(10.0, b.cg_log_tol_sum / b.cg_step_solves));
  CHECK(a.cg_tol_min == p.cg_tol);
  CHECK(a.cg_tol_max == p.cg_tol);
  CHECK(b.cg_tol_min >= p.cg_tol);
  CHECK(b.cg_tol_max <= p.cg_tol_max);
  CHECK(std::pow(10.0, b.cg_log_tol_sum / b.cg_step_solves) > 100 * p.cg_tol);  // loosened
  CHECK(b.cg_tol_max < on.cg_rate_error);  // 1 + A > 1
  CHECK(b.cg_tol_min < b.cg_tol_max);      // A changes from step to step
  CHECK(b.cg_iterations < a.cg_iterations);
  CHECK(e_capped == e_off);  // bitwise
  CHECK(e_on != e_off);
  // the same physics: eta_r within 1e-2 relative over 60 steps from the same state
  for (size_t k = 0; k < e_on.size(); ++k) REQUIRE(std::fabs(e_on[k] - e_off[k]) <= 1e-2 * std::fabs(e_off[k]));
  // rate control: every solve at cg_tol
  auto r = on;
  r.control = Control::Rate;
  r.control_value = 1.0;
  const PhaseTimes rr = run(r, 20, nullptr);
  CHECK(rr.cg_tol_min == r.cg_tol);
  CHECK(rr.cg_tol_max == r.cg_tol);
  check_restart_continues(on, c, 30);
  // the restarted run's solves use the continuing run's tolerances (A is restart state)
  {
    Simulation x(on, c);
    const RestartState st = state_after(x, 30);
    Simulation y(on, c);
    y.import_state(st);
    for (int k = 0; k < 10; ++k) {
      x.step();
      y.step();
      REQUIRE(x.observables().cg_tol == y.observables().cg_tol);
      REQUIRE(x.observables().cg_tol > on.cg_tol);
    }
  }
}

// Between output strains an evaluation sums only the xz stresses (what the shear rate needs):
// the trajectory and every xz-derived observable are bitwise those of full sums, the other
// stress observables are NaN until output_observables() completes them (then bitwise equal).
BACKEND_TEST_CASE("xz-only stress sums between output strains: same trajectory, completed for output",
                  "[hydro][sim]") {
  auto p = euler_params();
  p.stress_parts = StressParts::TotalVelocity;  // the completion alone (per-force groups: below)
  auto c = small_config(p);
  Simulation full(p, c), light(p, c);
  light.set_next_stop_strain(10.0);  // far ahead: every step here is between outputs
  for (int k = 0; k < 40; ++k) {
    full.step();
    light.step();
    const Observables &a = full.observables(), &b = light.observables();
    REQUIRE(a.viscosity == b.viscosity);
    REQUIRE(a.shear_rate == b.shear_rate);
    REQUIRE(a.viscosity_contact == b.viscosity_contact);
    REQUIRE(a.stress[0][2] == b.stress[0][2]);
    REQUIRE(std::isfinite(a.N1));
    REQUIRE(std::isnan(b.N1));
    REQUIRE(std::isnan(b.pressure));
    REQUIRE(std::isfinite(a.energy));
    REQUIRE(std::isnan(b.energy));  // an output observable too: left to the completion
  }
  const Observables a = full.output_observables(), b = light.output_observables();
  check_same_state(full, light);  // (energy included: completed by output_observables)
  CHECK(a.energy == b.energy);
  CHECK(a.N1 == b.N1);
  CHECK(a.N2 == b.N2);
  CHECK(a.pressure == b.pressure);
  CHECK(a.pressure_contact == b.pressure_contact);
  for (int g = 0; g < Observables::kStressGroups; ++g)
    for (int k = 0; k < 6; ++k) CHECK(a.stress[g][k] == b.stress[g][k]);
  // per-force groups on top of a completed row
  auto q = p;
  q.stress_parts = StressParts::PerForce;
  Simulation fq(q, c), lq(q, c);
  lq.set_next_stop_strain(10.0);
  for (int k = 0; k < 20; ++k) {
    fq.step();
    lq.step();
  }
  const Observables x = fq.output_observables(), y = lq.output_observables();
  CHECK(x.N1 == y.N1);
  for (int g = 0; g < Observables::kStressGroups; ++g)
    for (int k = 0; k < 6; ++k) CHECK(x.stress[g][k] == y.stress[g][k]);
}

// [solver] cg_guess_history for the per-force stress groups: the written rows' solves start from
// their last rows' solutions. Output only: a restart from a checkpoint (which carries that
// history) writes bitwise the rows of the uninterrupted run; one without it (an older
// checkpoint) writes the same totals and the same groups to the CG tolerance.
BACKEND_TEST_CASE("per-force stress groups from the last rows' solutions: bitwise across a restart, the groups "
                  "of a zero start to the tolerance",
                  "[hydro][sim]") {
  auto p = euler_params();
  p.stress_parts = StressParts::PerForce;
  REQUIRE(p.cg_guess_history == 3);
  auto c = small_config(p);
  auto rows = [](Simulation& s, int n, std::vector<Observables>& out) {
    for (int k = 0; k < n; ++k) {
      s.step();
      if (k % 3 == 2) out.push_back(s.output_observables());
    }
  };
  Simulation a(p, c);
  std::vector<Observables> ra, rb, rc;
  rows(a, 30, ra);
  REQUIRE(a.phase_times().stress_parts_rows == 10);
  RestartState st;
  a.export_state(st);
  REQUIRE(st.ints.at("parts_guess_count0").at(0) == 3);
  RestartState old = st;  // a checkpoint from before the history existed
  for (auto it = old.reals.begin(); it != old.reals.end();)
    it = it->first.rfind("parts_guess", 0) == 0 ? old.reals.erase(it) : std::next(it);
  for (auto it = old.ints.begin(); it != old.ints.end();)
    it = it->first.rfind("parts_guess", 0) == 0 ? old.ints.erase(it) : std::next(it);
  Simulation b(p, c), d(p, c);
  b.import_state(st);
  d.import_state(old);
  ra.clear();
  rows(a, 15, ra);
  rows(b, 15, rb);
  rows(d, 15, rc);
  REQUIRE(ra.size() == 5);
  check_same_state(a, b);
  check_same_state(a, d);  // the groups feed nothing back
  bool some_contact = false;
  for (size_t r = 0; r < ra.size(); ++r)
    for (int g = 0; g < Observables::kStressGroups; ++g)
      for (int k = 0; k < 6; ++k) {
        REQUIRE(ra[r].stress[g][k] == rb[r].stress[g][k]);
        if (g == 0) REQUIRE(ra[r].stress[g][k] == rc[r].stress[g][k]);  // the total: bitwise
        // a group: to the CG tolerance of its solves (cg_tol 1e-4) against the row's total scale
        const double scale = std::fabs(ra[r].stress[0][2]) + std::fabs(ra[r].stress[0][0]) + 1e-300;
        CHECK(std::fabs(ra[r].stress[g][k] - rc[r].stress[g][k]) < 1e-2 * scale);
        if (g == 1 + GroupContact && k == 2 && ra[r].stress[g][k] != 0) some_contact = true;
      }
  CHECK(some_contact);
  // the restarted runs' per-force solves: with the history no more CG iterations than from zero
  CHECK(b.phase_times().stress_parts_cg_iterations <= d.phase_times().stress_parts_cg_iterations);
}

// [output] stress_parts_tol (session 21): 0, the default, solves a row's per-force groups to the
// tolerance of the row's own evaluation (looser than cg_tol where cg_rate_error loosens the step's
// solve), a positive value to itself on every row; the trajectory and the totals do not depend on
// it, the groups agree with tightly solved ones to the row's tolerance, and the looser rows
// take fewer CG iterations than rows at cg_tol
BACKEND_TEST_CASE("stress_parts_tol: the groups to the row's own tolerance or a fixed one; the trajectory unchanged",
                  "[hydro][sim]") {
  auto p = euler_params();
  p.cg_tol = 1e-6;
  p.cg_rate_error = 1e-3;
  p.cg_tol_max = 1e-3;
  p.stress_parts = StressParts::PerForce;
  REQUIRE(p.stress_parts_tol == 0);  // the default
  auto c = small_config(p);
  auto run = [&](double tol, std::vector<Observables>& out) {
    auto q = p;
    q.stress_parts_tol = tol;
    auto s = std::make_unique<Simulation>(q, c);
    for (int k = 0; k < 40; ++k) {
      s->step();
      if (k % 4 == 3) out.push_back(s->output_observables());
    }
    return s;
  };
  std::vector<Observables> r0, rfix, rtight;
  auto a = run(0, r0), b = run(p.cg_tol, rfix), d = run(1e-11, rtight);
  check_same_state(*a, *b);
  check_same_state(*a, *d);
  int loose = 0;
  for (size_t r = 0; r < r0.size(); ++r) {
    INFO("row " << r << ", its evaluation's tolerance " << r0[r].cg_tol);
    if (r0[r].cg_tol > 10 * p.cg_tol) ++loose;
    const double scale = std::fabs(r0[r].stress[0][2]) + std::fabs(r0[r].stress[0][0]) + 1e-300;
    for (int g = 0; g < Observables::kStressGroups; ++g)
      for (int k = 0; k < 6; ++k) {
        if (g == 0) REQUIRE(r0[r].stress[g][k] == rtight[r].stress[g][k]);  // the total: bitwise
        CHECK(std::fabs(r0[r].stress[g][k] - rtight[r].stress[g][k]) < 30 * r0[r].cg_tol * scale);
        CHECK(std::fabs(rfix[r].stress[g][k] - rtight[r].stress[g][k]) < 30 * p.cg_tol * scale);
      }
  }
  CHECK(loose >= 5);  // the rule did loosen most rows
  const long i0 = a->phase_times().stress_parts_cg_iterations, ifix = b->phase_times().stress_parts_cg_iterations,
             itight = d->phase_times().stress_parts_cg_iterations;
  INFO("CG iterations of the groups: row's tolerance " << i0 << ", cg_tol " << ifix << ", 1e-11 " << itight);
  CHECK(i0 < ifix);
  CHECK(ifix < itight);
}

// [integration] dt_slide_lag (LF_DEM's adaptTimeStep): the step is bounded by the sliding speed
// of the previous evaluation. Frictionless contacts do not slide: the same trajectory as without
// it; frictional ones: another trajectory; and the lagged speed is restart state.
BACKEND_TEST_CASE("dt_slide_lag: only sliding contacts change dt; restarts bit-identically", "[hydro][sim]") {
  auto p = euler_params();
  auto c = small_config(p);
  auto lagged = [](SimParams q) {
    q.dt_slide_lag = true;
    return q;
  };
  {  // frictionless
    auto q = p;
    q.mu = 0;
    q.mu_dynamic = 0;
    Simulation a(q, c), b(lagged(q), c);
    run_steps(60, {&a, &b});
    check_same_state(a, b);
    CHECK(a.strain() == b.strain());
  }
  {  // frictional: the contacts slide, the lagged bound gives other steps
    Simulation a(p, c), b(lagged(p), c);
    const int contacts = run_steps(60, {&a, &b});
    REQUIRE(contacts > 0);
    CHECK(a.strain() != b.strain());
  }
  check_restart_continues(lagged(p), c, 40);
}

// [solver] columns_apart: the two stress-control columns solved as two one-column CGs
// (src/sim/evaluate.cpp solve_columns_apart), bitwise the trajectory of solving them together;
// with IC(0) (in one domain, and in several where the Exec has threads) and with block Jacobi.
// With the step on one thread and two host threads beside it they run side by side; on a
// multi-threaded Exec (openmp2, openmp4) or a device one after the other; under rate control
// there is one column.
BACKEND_TEST_CASE("columns_apart: the two stress-control columns as two one-column solves (side by side on two "
                  "host threads, else in sequence), bitwise the columns together",
                  "[hydro][sim]") {
  const int omp_was = host_task_threads();
#ifdef _OPENMP
  if (omp_was < 2) omp_set_num_threads(2);  // the openmp1/serial configurations: two for the tasks
#endif
  const bool can = host_task_threads() >= 2 && Exec().concurrency() == 1 &&
                   Kokkos::SpaceAccessibility<Kokkos::HostSpace, typename Exec::memory_space>::accessible;
  for (int variant = 0; variant < 3; ++variant) {
    const Preconditioner pc = variant == 2 ? Preconditioner::BlockJacobi : Preconditioner::IC0;
    auto p = euler_params();
    p.preconditioner = pc;
    if (variant == 1) p.ic0_chunk = 8;  // IC(0) domains (with a separator) on openmp2/openmp4
    p.cg_tol = 1e-6;  // a few iterations per column, different for the two
    auto c = small_config(p);
    auto apart = p, together = p;
    apart.host_task_threads = 2;
    together.columns_apart = false;
    together.host_task_threads = 2;
    Simulation a(apart, c), b(together, c);
    for (int k = 0; k < 40; ++k) {
      a.step();
      b.step();
      REQUIRE(a.observables().viscosity == b.observables().viscosity);
    }
    check_same_state(a, b);
    const PhaseTimes pa = a.phase_times(), pb = b.phase_times();
    CHECK(pa.cg_iterations == pb.cg_iterations);
    CHECK(pa.cg_iterations_rp == pb.cg_iterations_rp);
    CHECK(pa.cg_iterations_rp > 0);
    CHECK(pa.cg_iterations_rp < pa.cg_iterations);
    CHECK(pb.cg_apart_solves == 0);
    CHECK(pb.cg_seq_solves == 0);
    CHECK(pa.evaluations >= 41);
    if (variant == 1 && Exec().concurrency() > 1) CHECK(pa.ic0_domains_sum > pa.ic0_factors);
    // every solve (the starting evaluation too), side by side where it can, else in sequence
    CHECK(pa.cg_apart_solves == (can ? pa.evaluations : 0));
    CHECK(pa.cg_seq_solves == (can ? 0 : pa.evaluations));
    // rate control: one column, nothing to split
    auto r = apart;
    r.control = Control::Rate;
    r.control_value = 1.0;
    Simulation rs(r, c);
    for (int k = 0; k < 5; ++k) rs.step();
    CHECK(rs.phase_times().cg_apart_solves == 0);
    CHECK(rs.phase_times().cg_seq_solves == 0);
  }
#ifdef _OPENMP
  omp_set_num_threads(omp_was);
#endif
}
