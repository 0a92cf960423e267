// Scenes: every kind of bad input is an InputError naming the key and file:line; presets and
// the embedded default; the resolved scene reads back to identical parameters.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include "src/core/errors.hpp"
#include "src/scene.hpp"
#include "tests/test_paths.hpp"

using Catch::Matchers::ContainsSubstring;
using lfdem::InputError;
using lfdem::parse_scene;

namespace {
std::string error_of(const std::string& text) {
  try {
    parse_scene(text, "bad.toml");
  } catch (const InputError& e) {
    return e.what();
  }
  return "<no error>";
}
std::string slurp(const std::string& p) {
  std::ifstream f(p, std::ios::binary);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}
const std::string kScenes = lfdem_test::source_dir() + "/scenes/";
}  // namespace

TEST_CASE("scene: malformed TOML reports the line", "[io][scene]") {
  auto e = error_of("[system]\nN = 100\nphi = = 0.5\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:3:"));
  CHECK_THAT(e, ContainsSubstring("TOML syntax error"));
  auto e2 = error_of("[system\nN = 3\n");
  CHECK_THAT(e2, ContainsSubstring("bad.toml:1:"));
}

TEST_CASE("scene: unknown keys and sections, with suggestions", "[io][scene]") {
  auto e = error_of("[system]\nN = 100\nphii = 0.5\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:3:"));
  CHECK_THAT(e, ContainsSubstring("unknown key 'phii' in [system]"));
  CHECK_THAT(e, ContainsSubstring("did you mean 'phi'"));

  e = error_of("[sytem]\nN = 100\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:1:"));
  CHECK_THAT(e, ContainsSubstring("unknown section [sytem]"));
  CHECK_THAT(e, ContainsSubstring("did you mean [system]"));

  // a key in the wrong section
  e = error_of("[contacts]\nkn = 1e4\nphi = 0.5\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:3:"));
  CHECK_THAT(e, ContainsSubstring("did you mean [system].phi"));

  // a key outside of any section
  e = error_of("phi = 0.5\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:1:"));
  CHECK_THAT(e, ContainsSubstring("outside of a section"));
  CHECK_THAT(e, ContainsSubstring("[system].phi"));
}

TEST_CASE("scene: wrong value types", "[io][scene]") {
  auto e = error_of("[system]\nN = \"2000\"\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:2:"));
  CHECK_THAT(e, ContainsSubstring("[system].N must be an integer, got a string"));
  e = error_of("[system]\nN = 20.5\n");
  CHECK_THAT(e, ContainsSubstring("[system].N must be an integer, got a float"));
  e = error_of("[contacts]\nkn = true\n");
  CHECK_THAT(e, ContainsSubstring("[contacts].kn must be a number, got a boolean"));
  e = error_of("\n[conventions]\nlfdem_compat = \"yes\"\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:3:"));
  CHECK_THAT(e, ContainsSubstring("[conventions].lfdem_compat must be true or false"));
  e = error_of("[control]\nmode = 1\n");
  CHECK_THAT(e, ContainsSubstring("[control].mode must be a string, got an integer"));
}

TEST_CASE("scene: out-of-range values", "[io][scene]") {
  auto e = error_of("[system]\nphi = 1.0\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:2:"));
  CHECK_THAT(e, ContainsSubstring("[system].phi = 1.0 is out of range: must be in (0, 1)"));
  e = error_of("[system]\nphi = 0\n");
  CHECK_THAT(e, ContainsSubstring("[system].phi = 0.0 is out of range"));
  e = error_of("[system]\nN = 1\n");
  CHECK_THAT(e, ContainsSubstring("[system].N = 1 is out of range: must be in [2,"));
  e = error_of("[system]\ndimension = 4\n");
  CHECK_THAT(e, ContainsSubstring("[system].dimension = 4 is out of range: must be 2 or 3"));
  e = error_of("[contacts]\nkn = -5\n");
  CHECK_THAT(e, ContainsSubstring("[contacts].kn = -5.0 is out of range: must be > 0"));
  e = error_of("[hydrodynamics]\ndelta = 0\n");
  CHECK_THAT(e, ContainsSubstring("[hydrodynamics].delta = 0.0 is out of range"));
  e = error_of("[system]\nseed = -3\n");
  CHECK_THAT(e, ContainsSubstring("[system].seed = -3 is out of range: must be >= 0"));
  e = error_of("[output]\nframe_every = 0.0\n");
  CHECK_THAT(e, ContainsSubstring("[output].frame_every = 0.0 is out of range: must be > 0"));
}

TEST_CASE("scene: bad choices and inconsistent keys", "[io][scene]") {
  auto e = error_of("[hydrodynamics]\nlubrication = \"squeeze\"\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:2:"));
  CHECK_THAT(e, ContainsSubstring("[hydrodynamics].lubrication = \"squeeze\" is not one of \"none\", \"normal\", \"tangential\""));
  e = error_of("[run]\nbackend = \"cuda\"\n");
  CHECK_THAT(e, ContainsSubstring("[run].backend = \"cuda\" is not one of \"default\", \"serial\""));
  e = error_of("[conventions]\nlfdem_compat = true\neinstein_term = true\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:3:"));
  CHECK_THAT(e, ContainsSubstring("einstein_term = true contradicts [conventions].lfdem_compat = true"));
  // a window that starts after the end is no error: the run reports "no sampled window"
  CHECK(error_of("[run]\nstrain = 1.0\nsample_from = 2.0\n") == "<no error>");
  CHECK(lfdem::parse_scene("", "s.toml").sample_from == 2.0);  // the paper's window by default
  e = error_of("[integration]\ndt_min = 1e-3\ndt_max = 1e-4\n");
  CHECK_THAT(e, ContainsSubstring("[integration].dt_min = 0.001 exceeds dt_max = 1e-04"));
  e = error_of("[system]\ninit_file = \"/nonexistent/conf.dat\"\n");
  CHECK_THAT(e, ContainsSubstring("bad.toml:2:"));
  CHECK_THAT(e, ContainsSubstring("[system].init_file"));
  CHECK_THAT(e, ContainsSubstring("cannot open"));
  try {
    lfdem::load_scene_file("/nonexistent/scene.toml");
    FAIL("no error");
  } catch (const InputError& x) {
    CHECK_THAT(std::string(x.what()), ContainsSubstring("/nonexistent/scene.toml: cannot open"));
  }
}

TEST_CASE("scene: lfdem_compat sets every convention switch", "[io][scene]") {
  auto p = parse_scene("[conventions]\nlfdem_compat = true\n", "c.toml");
  CHECK(p.lfdem_compat);
  CHECK(p.repulsion_prefactor_lfdem);
  CHECK(p.ym_in_su);
  CHECK(p.approx_dashpot_torque);
  CHECK_FALSE(p.einstein_term);
  // switches one by one
  auto q = parse_scene("[conventions]\nym_in_su = true\n", "c.toml");
  CHECK(q.ym_in_su);
  CHECK_FALSE(q.repulsion_prefactor_lfdem);
  CHECK(q.einstein_term);
}

TEST_CASE("scene: embedded default = scenes/monolayer-2d.toml = SimParams defaults", "[io][scene]") {
  CHECK(slurp(kScenes + "monolayer-2d.toml") == lfdem::default_scene_toml());
  auto p = parse_scene(lfdem::default_scene_toml(), "<default>");
  CHECK(lfdem::scene_to_toml(p) == lfdem::scene_to_toml(lfdem::SimParams{}));
  CHECK(p.dim == 2);
  CHECK(p.N == 2000);
  CHECK(p.size_ratio == 1.4);
  CHECK(p.large_share == 0.5);
  CHECK(p.phi == 0.76);
  CHECK(p.mu == 100.0);
  CHECK(p.repulsive_length == 0.05);
  CHECK(p.control == lfdem::Control::Stress);
  CHECK(p.control_value == 100.0);
  CHECK(p.kn == 1e4);
  CHECK(p.integrator == lfdem::Integrator::Euler);
  CHECK(p.disp_max == 1e-3);
  CHECK(p.lub_delta == 1e-3);
}

TEST_CASE("scene: presets parse and the resolved scene reads back identically", "[io][scene]") {
  for (const char* name : {"monolayer-2d.toml", "bulk-3d.toml", "quick.toml"}) {
    INFO(name);
    auto p = lfdem::load_scene_file(kScenes + name);
    std::string t1 = lfdem::scene_to_toml(p);
    auto q = parse_scene(t1, "resolved");
    CHECK(lfdem::scene_to_toml(q) == t1);
  }
  auto b = lfdem::load_scene_file(kScenes + "bulk-3d.toml");
  CHECK(b.dim == 3);
  CHECK(b.integrator == lfdem::Integrator::PredictorCorrector);
  auto q = lfdem::load_scene_file(kScenes + "quick.toml");
  CHECK(q.N == 100);
  CHECK(q.strain_end == 0.05);
  // doubles survive exactly, including ones without a short decimal form
  lfdem::SimParams p;
  p.phi = 0.1 + 0.2;
  p.kn = 1.0 / 3.0 * 1e4;
  p.control_value = 7;
  p.mu_dynamic = 0.3;
  p.mu = 1.0 / 7.0 + 0.5;
  p.seed = 1234567890123ULL;
  p.control = lfdem::Control::Rate;
  p.friction = lfdem::FrictionModel::Infinite;
  p.lubrication = lfdem::LubModel::Normal;
  auto r = parse_scene(lfdem::scene_to_toml(p), "resolved");
  CHECK(r.phi == p.phi);
  CHECK(r.kn == p.kn);
  CHECK(r.mu == p.mu);
  CHECK(r.seed == p.seed);
  CHECK(r.control == lfdem::Control::Rate);
  CHECK(r.friction == lfdem::FrictionModel::Infinite);
  CHECK(r.lubrication == lfdem::LubModel::Normal);
  CHECK(lfdem::format_real(100.0) == "100.0");
  CHECK(lfdem::format_real(0.05) == "0.05");
}
