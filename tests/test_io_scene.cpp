// Scenes: every kind of bad input is an InputError naming the key and file:line; presets and
// the embedded default; the resolved scene reads back to identical parameters.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <fstream>
#include <initializer_list>
#include <sstream>
#include <string>

#include "src/core/errors.hpp"
#include "src/scene.hpp"
#include "tests/test_io_util.hpp"
#include "tests/test_paths.hpp"
#include "src/terms.hpp"

using Catch::Matchers::ContainsSubstring;
using lfdem::InputError;
using lfdem::parse_scene;

namespace {
std::string error_of(const std::string& text) {
  return lfdem_test::error_of([&] { parse_scene(text, "bad.toml"); });
}
// The error of `text` contains every one of `parts`.
void check_error(const std::string& text, std::initializer_list<const char*> parts) {
  const std::string e = error_of(text);
  INFO("scene:\n" << text);
  for (const char* part : parts) CHECK_THAT(e, ContainsSubstring(part));
}
const std::string kScenes = lfdem_test::source_dir() + "/scenes/";
}  // namespace

TEST_CASE("scene: malformed TOML reports the line", "[io][scene]") {
  check_error("[system]\nN = 100\nphi = = 0.5\n", {"bad.toml:3:", "TOML syntax error"});
  check_error("[system\nN = 3\n", {"bad.toml:1:"});
}

TEST_CASE("scene: unknown keys and sections, with suggestions", "[io][scene]") {
  check_error("[system]\nN = 100\nphii = 0.5\n",
              {"bad.toml:3:", "unknown key 'phii' in [system]", "did you mean 'phi'"});

  check_error("[sytem]\nN = 100\n", {"bad.toml:1:", "unknown section [sytem]", "did you mean [system]"});

  // a key in the wrong section
  check_error("[contacts]\nkn = 1e4\nphi = 0.5\n", {"bad.toml:3:", "did you mean [system].phi"});

  // a key outside of any section
  check_error("phi = 0.5\n", {"bad.toml:1:", "outside of a section", "[system].phi"});
}

TEST_CASE("scene: wrong value types", "[io][scene]") {
  check_error("[system]\nN = \"2000\"\n", {"bad.toml:2:", "[system].N must be an integer, got a string"});
  check_error("[system]\nN = 20.5\n", {"[system].N must be an integer, got a float"});
  check_error("[contacts]\nkn = true\n", {"[contacts].kn must be a number, got a boolean"});
  check_error("\n[conventions]\nlfdem_compat = \"yes\"\n",
              {"bad.toml:3:", "[conventions].lfdem_compat must be true or false"});
  check_error("[control]\nmode = 1\n", {"[control].mode must be a string, got an integer"});
}

TEST_CASE("scene: out-of-range values", "[io][scene]") {
  check_error("[system]\nphi = 1.0\n",
              {"bad.toml:2:", "[system].phi = 1.0 is out of range: must be in (0, 1)"});
  check_error("[system]\nphi = 0\n", {"[system].phi = 0.0 is out of range"});
  check_error("[system]\nN = 1\n", {"[system].N = 1 is out of range: must be in [2,"});
  check_error("[system]\ndimension = 4\n", {"[system].dimension = 4 is out of range: must be 2 or 3"});
  check_error("[contacts]\nkn = -5\n", {"[contacts].kn = -5.0 is out of range: must be > 0"});
  check_error("[hydrodynamics]\ndelta = 0\n", {"[hydrodynamics].delta = 0.0 is out of range"});
  check_error("[system]\nseed = -3\n", {"[system].seed = -3 is out of range: must be >= 0"});
  check_error("[output]\nframe_every = 0.0\n", {"[output].frame_every = 0.0 is out of range: must be > 0"});
}

TEST_CASE("scene: bad choices and inconsistent keys", "[io][scene]") {
  check_error("[hydrodynamics]\nlubrication = \"squeeze\"\n",
              {"bad.toml:2:", "[hydrodynamics].lubrication = \"squeeze\" is not one of \"none\", \"normal\", \"tangential\""});
  check_error("[run]\nbackend = \"cuda\"\n",
              {"[run].backend = \"cuda\" is not one of \"default\", \"serial\""});
  check_error("[conventions]\nlfdem_compat = true\neinstein_term = true\n",
              {"bad.toml:3:", "einstein_term = true contradicts [conventions].lfdem_compat = true"});
  // a window that starts after the end is no error: the run reports "no sampled window"
  CHECK(error_of("[run]\nstrain = 1.0\nsample_from = 2.0\n") == "<no error>");
  CHECK(lfdem::parse_scene("", "s.toml").sample_from == 2.0);  // the paper's window by default
  check_error("[integration]\ndt_min = 1e-3\ndt_max = 1e-4\n",
              {"[integration].dt_min = 0.001 exceeds dt_max = 1e-04"});
  check_error("[integration]\nmethod = \"predictor_corrector\"\ndt_rule = \"local_error\"\n",
              {"bad.toml:3:", "[integration].dt_rule = \"local_error\" needs [integration].method = \"euler\""});
  check_error("[integration]\ndt_rule = \"local\"\n",
              {"bad.toml:2:", "is not one of \"disp_max\", \"local_error\""});
  check_error("[system]\ninit_file = \"/nonexistent/conf.dat\"\n",
              {"bad.toml:2:", "[system].init_file", "cannot open"});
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
  // the default: LF_DEM's conventions (the paper's data follow them)
  auto d = parse_scene("[system]\nphi = 0.7\n", "c.toml");
  CHECK(d.lfdem_compat);
  CHECK(d.repulsion_prefactor_lfdem);
  CHECK(d.ym_in_su);
  CHECK(d.approx_dashpot_torque);
  CHECK_FALSE(d.einstein_term);
  // lfdem_compat = false: the seed's formula for every switch not set
  auto s = parse_scene("[conventions]\nlfdem_compat = false\n", "c.toml");
  CHECK_FALSE(s.repulsion_prefactor_lfdem);
  CHECK_FALSE(s.ym_in_su);
  CHECK_FALSE(s.approx_dashpot_torque);
  CHECK(s.einstein_term);
  // switches one by one on top of the seed's formulas, in either order
  for (const char* text : {"[conventions]\nlfdem_compat = false\nym_in_su = true\n",
                           "[conventions]\nym_in_su = true\nlfdem_compat = false\n"}) {
    auto q = parse_scene(text, "c.toml");
    CHECK(q.ym_in_su);
    CHECK_FALSE(q.repulsion_prefactor_lfdem);
    CHECK(q.einstein_term);
  }
  auto o = parse_scene("[conventions]\nlfdem_compat = false\n", "c.toml", "", true,
                       {"conventions.einstein_term=false"});
  CHECK_FALSE(o.einstein_term);
  CHECK_FALSE(o.repulsion_prefactor_lfdem);
  // a switch against the default lfdem_compat = true is refused, naming both keys
  try {
    parse_scene("[conventions]\nym_in_su = false\n", "c.toml");
    FAIL("no error");
  } catch (const InputError& x) {
    CHECK_THAT(std::string(x.what()), ContainsSubstring("contradicts [conventions].lfdem_compat = true") &&
                                          ContainsSubstring("c.toml:2:") &&
                                          ContainsSubstring("set [conventions].lfdem_compat = false"));
  }
  // the resolved scene reads back to the same switches
  CHECK(lfdem::scene_to_toml(parse_scene(lfdem::scene_to_toml(s), "r.toml")) == lfdem::scene_to_toml(s));
  CHECK(lfdem::scene_to_toml(parse_scene(lfdem::scene_to_toml(o), "r.toml")) == lfdem::scene_to_toml(o));
}

TEST_CASE("scene: a scene that fixes cg_tol gets no cg_rate_error rule unless it asks", "[io][scene]") {
  const double def = lfdem::SimParams{}.cg_rate_error;
  REQUIRE(def > 0);
  CHECK(parse_scene("[system]\nphi = 0.7\n", "c.toml").cg_rate_error == def);
  CHECK(parse_scene("[solver]\ncg_tol = 1e-8\n", "c.toml").cg_rate_error == 0);
  CHECK(parse_scene("[system]\nphi = 0.7\n", "c.toml", "", true, {"solver.cg_tol=1e-8"}).cg_rate_error == 0);
  CHECK(parse_scene("[solver]\ncg_tol = 1e-8\ncg_rate_error = 1e-2\n", "c.toml").cg_rate_error == 1e-2);
  CHECK(parse_scene("[solver]\ncg_tol = 1e-5\ncg_tol_max = 1e-2\n", "c.toml").cg_rate_error == def);
  // 3D: off unless asked for (the bias sweeps are 2D)
  CHECK(parse_scene("[system]\ndimension = 3\nphi = 0.5\n", "c.toml").cg_rate_error == 0);
  CHECK(parse_scene("[system]\ndimension = 3\nphi = 0.5\n[solver]\ncg_rate_error = 5e-3\n", "c.toml").cg_rate_error == 5e-3);
  // a resolved scene (every key written) reads back with its rule
  auto p = parse_scene("[solver]\ncg_tol = 1e-5\ncg_rate_error = 2e-3\n", "c.toml");
  CHECK(parse_scene(lfdem::scene_to_toml(p), "r.toml").cg_rate_error == 2e-3);
  CHECK_THROWS_AS(parse_scene("[solver]\ncg_rate_error = 1.5\n", "c.toml"), InputError);
  CHECK_THROWS_AS(parse_scene("[solver]\ncg_rate_error = -1e-3\n", "c.toml"), InputError);
}

TEST_CASE("scene: ic0_local_pivots, columns_apart, cg_guess_history, cg_team and adapt_threads default on; a resolved scene from before "
          "the key resumes as it ran",
          "[io][scene]") {
  auto p = parse_scene("[system]\nphi = 0.7\n", "c.toml");
  CHECK(p.ic0_local_pivots);
  CHECK(p.columns_apart);
  CHECK(p.cg_guess_history == 3);
  CHECK(p.cg_team);
  CHECK(p.ic0_chunk == 0);  // auto: min(1000, N/2)
  CHECK(parse_scene("[solver]\nic0_chunk = 1000\n", "c.toml").ic0_chunk == 1000);
  CHECK_THROWS_AS(parse_scene("[solver]\nic0_chunk = -1\n", "c.toml"), lfdem::InputError);
  CHECK_FALSE(parse_scene("[solver]\ncg_team = false\n", "c.toml").cg_team);
  CHECK(parse_scene("[solver]\ncg_guess_history = 0\n", "c.toml").cg_guess_history == 0);
  CHECK_THROWS_AS(parse_scene("[solver]\ncg_guess_history = 5\n", "c.toml"), lfdem::InputError);
  CHECK_FALSE(parse_scene("[solver]\nic0_local_pivots = false\n", "c.toml").ic0_local_pivots);
  CHECK_FALSE(parse_scene("[solver]\ncolumns_apart = false\n", "c.toml").columns_apart);
  // a resolved scene (what checkpoints and sweep folders hold) keeps its value ...
  const std::string resolved = lfdem::scene_to_toml(p);
  CHECK(resolved.find("ic0_local_pivots = true") != std::string::npos);
  CHECK(parse_scene(resolved, "r.toml").ic0_local_pivots);
  // ... and one written before the key existed (no such line) resumes as it ran: shifts
  std::string old;
  {
    std::istringstream in(resolved);
    std::string line;
    while (std::getline(in, line))
      if (line.rfind("ic0_local_pivots", 0) != 0 && line.rfind("columns_apart", 0) != 0 &&
          line.rfind("cg_guess_history", 0) != 0 && line.rfind("cg_team", 0) != 0 &&
          line.rfind("adapt_threads", 0) != 0)
        old += line + "\n";
  }
  CHECK_FALSE(parse_scene(old, "old.toml").ic0_local_pivots);
  CHECK(parse_scene(old, "old.toml").cg_guess_history == 0);  // the last solution as the guess
  CHECK(parse_scene(resolved, "r.toml").cg_guess_history == 3);
  CHECK(parse_scene(old, "old.toml").columns_apart);  // the same arithmetic either way
  CHECK_FALSE(parse_scene(old, "old.toml").cg_team);  // CG's loops as Kokkos regions, as it ran
  CHECK(parse_scene(resolved, "r.toml").cg_team);
  // [run] adapt_threads: "auto" by default; a resolved scene from before keeps its threads
  CHECK(p.adapt_threads == lfdem::AdaptThreads::Auto);
  CHECK(parse_scene("[run]\nadapt_threads = \"off\"\n", "c.toml").adapt_threads == lfdem::AdaptThreads::Off);
  CHECK(parse_scene("[run]\nadapt_threads = \"always\"\n", "c.toml").adapt_threads == lfdem::AdaptThreads::Always);
  CHECK_THROWS_AS(parse_scene("[run]\nadapt_threads = \"sometimes\"\n", "c.toml"), lfdem::InputError);
  CHECK(resolved.find("adapt_threads = \"auto\"") != std::string::npos);
  CHECK(parse_scene(resolved, "r.toml").adapt_threads == lfdem::AdaptThreads::Auto);
  CHECK(parse_scene(old, "old.toml").adapt_threads == lfdem::AdaptThreads::Off);
  CHECK(parse_scene(old.substr(old.find('\n') + 1), "user.toml").adapt_threads == lfdem::AdaptThreads::Auto);
  // a user's scene without the key (no resolved-scene header) gets the default
  CHECK(parse_scene(old.substr(old.find('\n') + 1), "user.toml").ic0_local_pivots);
  CHECK(parse_scene(old.substr(old.find('\n') + 1), "user.toml").cg_guess_history == 3);
  CHECK(parse_scene(old.substr(old.find('\n') + 1), "user.toml").cg_team);
}

TEST_CASE("scene: embedded default = scenes/monolayer-2d.toml = SimParams defaults", "[io][scene]") {
  CHECK(lfdem_test::read_file(kScenes + "monolayer-2d.toml") == lfdem::default_scene_toml());
  auto p = parse_scene(lfdem::default_scene_toml(), "<default>");
  CHECK(lfdem::scene_to_toml(p) == lfdem::scene_to_toml(lfdem::SimParams{}));
  CHECK(p.dim == 2);
  CHECK(p.N == 2000);
  CHECK(p.size_ratio == 1.4);
  CHECK(p.large_share == 0.5);
  CHECK(p.phi == 0.76);
  CHECK(p.mu == 100.0);
  CHECK(term_value(p, "repulsion", "length") == 0.05);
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
