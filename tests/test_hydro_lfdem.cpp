// Acceptance: the t = 0 state of LF_DEM's 3D check configuration (docs/physics.md §12) with
// lfdem_compat: lubrication + Stokes drag + repulsion + stress/rate control, on the backend
// under test.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "src/initial_config.hpp"
#include "src/params.hpp"
#include "src/simulation.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_paths.hpp"
#include "src/terms.hpp"

namespace {
lfdem::SimParams lfdem_check_params(double sd) {
  lfdem::SimParams p = lfdem_test::backend_params();
  p.dim = 3;
  p.lfdem_compat = true;
  p.apply_lfdem_compat();
  p.control = lfdem::Control::Stress;
  p.control_value = 5.0;
  p.lubrication = lfdem::LubModel::Tangential;
  p.lub_delta = 1e-3;
  p.lub_max_gap = 0.5;
  p.sd_coeff = sd;
  p.friction = lfdem::FrictionModel::Coulomb;
  p.mu = 1.0;
  p.mu_dynamic = 1.0;
  p.kn = 5000;
  p.kt = 2500;
  p.contact_relaxation_time = 2e-3;
  p.contact_relaxation_time_tan = 0;
  set_term_value(p, "repulsion", "amplitude", 1.0);
  set_term_value(p, "repulsion", "length", 0.02);
  p.integrator = lfdem::Integrator::PredictorCorrector;
  p.disp_max = 1e-3;
  p.cg_tol = 1e-10;
  p.cg_rate_error = 0;  // a trajectory compared with LF_DEM's digits: every solve at cg_tol
  p.cg_max_iter = 5000;
  return p;
}
std::string check_conf() {
  return lfdem_test::shared_dir() + "/reference/lfdem/D3N200VF0.45Bidi1.4_0.5Cubic_1.dat";
}
}  // namespace

BACKEND_TEST_CASE("LF_DEM check configuration at t = 0, stress control, sd = 1", "[hydro][lfdem]") {
  auto c = lfdem::read_lfdem_config(check_conf());
  REQUIRE(c.n() == 200);
  auto p = lfdem_check_params(1.0);
  lfdem::Simulation sim(p, c);
  const auto& o = sim.observables();
  std::printf("[lfdem sd=1 stress] rate %.7g eta %.7g (contact %.4g hydro %.7g rep %.4g) N1 %.5g N2 %.5g "
              "min_gap %.5g contacts %d cg_iter %d res %.2e\n",
              o.shear_rate, o.viscosity, o.viscosity_contact, o.viscosity_hydro, o.viscosity_repulsive,
              o.N1, o.N2, o.min_gap, o.n_contacts, o.cg_iterations, o.cg_residual);
  CHECK(o.n_contacts == 0);
  CHECK(o.max_overlap == 0.0);  // pairs but no contact: not the Max reducer identity
  CHECK(o.min_gap == Catch::Approx(0.0575972).epsilon(1e-5));
  CHECK(o.shear_rate == Catch::Approx(0.961112).epsilon(1e-5));
  CHECK(o.viscosity == Catch::Approx(5.20231).epsilon(1e-5));
  // identity eta_r = (sigma/sigma0)/(gammadot/gammadot0)
  CHECK(o.viscosity * o.shear_rate == Catch::Approx(5.0).epsilon(1e-10));
}

BACKEND_TEST_CASE("LF_DEM check configuration at t = 0, rate control 0.2, sd = 1", "[hydro][lfdem]") {
  auto c = lfdem::read_lfdem_config(check_conf());
  auto p = lfdem_check_params(1.0);
  p.control = lfdem::Control::Rate;
  p.control_value = 0.2;
  lfdem::Simulation sim(p, c);
  const auto& o = sim.observables();
  std::printf("[lfdem sd=1 rate 0.2] eta %.7g (hydro %.7g rep %.4g) cg_iter %d\n", o.viscosity,
              o.viscosity_hydro, o.viscosity_repulsive, o.cg_iterations);
  CHECK(o.shear_rate == 0.2);
  CHECK(o.viscosity == Catch::Approx(5.20079).epsilon(1e-5));
}

BACKEND_TEST_CASE("LF_DEM check configuration at t = 0, stress control, sd = 1e-8", "[hydro][lfdem]") {
  auto c = lfdem::read_lfdem_config(check_conf());
  auto p = lfdem_check_params(1e-8);
  p.cg_max_iter = 200000;
  p.cg_tol = 1e-10;
  lfdem::Simulation sim(p, c);
  const auto& o = sim.observables();
  std::printf("[lfdem sd=1e-8 stress] rate %.7g eta %.7g cg_iter %d res %.2e\n", o.shear_rate, o.viscosity,
              o.cg_iterations, o.cg_residual);
  CHECK(o.shear_rate == Catch::Approx(1.08058).epsilon(1e-5));
  CHECK(o.viscosity == Catch::Approx(4.62714).epsilon(1e-5));
}

BACKEND_TEST_CASE("LF_DEM reference run (sd = 1e-8, PC) over the first 0.01 strain", "[hydro][lfdem]") {
  // data_ file of the shipped LF_DEM run: strain, shear rate, viscosity every 0.001 strain
  std::ifstream in(lfdem_test::shared_dir() +
                   "/reference/lfdem/data_D3N200VF0.45Bidi1.4_0.5Cubic_1_repulsive_stress_stress5r.dat");
  REQUIRE(in.good());
  std::vector<double> ref_strain, ref_rate, ref_eta;
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ss(line);
    double t, g, r, e;
    if (ss >> t >> g >> r >> e) {
      ref_strain.push_back(g);
      ref_rate.push_back(r);
      ref_eta.push_back(e);
    }
  }
  REQUIRE(ref_strain.size() >= 10);
  auto c = lfdem::read_lfdem_config(check_conf());
  auto p = lfdem_check_params(1e-8);
  p.cg_max_iter = 200000;
  lfdem::Simulation sim(p, c);
  double worst_rate = 0, worst_eta = 0;
  for (size_t k = 0; k < ref_strain.size(); ++k) {
    if (ref_strain[k] > 0) {
      sim.set_next_stop_strain(ref_strain[k]);
      while (sim.strain() < ref_strain[k]) sim.step();
    }
    const auto& o = sim.observables();
    const double dr = std::fabs(o.shear_rate / ref_rate[k] - 1), de = std::fabs(o.viscosity / ref_eta[k] - 1);
    worst_rate = std::max(worst_rate, dr);
    worst_eta = std::max(worst_eta, de);
    std::printf("[lfdem run] strain %.4f rate %.6f (ref %.6f) eta %.6f (ref %.6f) steps %ld cg %d\n", o.strain,
                o.shear_rate, ref_rate[k], o.viscosity, ref_eta[k], sim.steps(), o.cg_iterations);
  }
  std::printf("[lfdem run] worst relative difference: rate %.2e eta %.2e\n", worst_rate, worst_eta);
  CHECK(worst_rate < 2e-5);
  CHECK(worst_eta < 2e-5);
}
