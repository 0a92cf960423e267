// lfdem convert: LF_DEM configuration .dat -> our HDF5 -> .dat; our HDF5 -> par_/int_ -> back;
// LF_DEM parameter file + control -> scene (the reference check run of spec §10.1).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "src/convert.hpp"
#include "src/errors.hpp"
#include "src/h5md.hpp"
#include "src/scene.hpp"
#include "tests/test_paths.hpp"

using Catch::Approx;
using Catch::Matchers::ContainsSubstring;

namespace {
const std::string kRef = lfdem_test::shared_dir() + "/reference/lfdem/";
const std::string kConf = kRef + "D3N200VF0.45Bidi1.4_0.5Cubic_1.dat";
const std::string kParams = kRef + "repulsive_stress.txt";
std::string tmp_path(const std::string& name) {
  return "/tmp/lfdem_test_io_" + std::to_string((long)::getpid()) + "_" + name;
}
int convert(std::vector<std::string> args) {
  args.insert(args.begin(), "convert");
  std::vector<char*> av;
  for (auto& a : args) av.push_back(&a[0]);
  return lfdem::convert_main((int)av.size(), av.data());
}
std::string write_file(const std::string& name, const std::string& text) {
  std::string p = tmp_path(name);
  std::ofstream(p) << text;
  return p;
}
std::string conversion_error(const std::string& text, const std::string& control) {
  std::string p = write_file("params.txt", text);
  try {
    lfdem::convert_lfdem_parameters(p, control, "");
  } catch (const lfdem::InputError& e) {
    std::remove(p.c_str());
    return e.what();
  }
  std::remove(p.c_str());
  return "<no error>";
}
}  // namespace

TEST_CASE("convert: LF_DEM .dat -> HDF5 -> .dat keeps the configuration", "[io][convert]") {
  const std::string h5 = tmp_path("conf.h5"), back = tmp_path("back.dat");
  REQUIRE(convert({kConf, h5}) == 0);
  lfdem::TrajectoryReader r(h5);
  REQUIRE(r.n_frames() == 1);
  CHECK(r.dim() == 3);
  CHECK(r.n() == 200);
  auto scene = lfdem::parse_scene(r.scene_toml(), "stored");
  CHECK(scene.N == 200);
  CHECK(scene.phi == Approx(0.45).margin(1e-4));
  CHECK(scene.lfdem_compat);
  REQUIRE(convert({h5, back}) == 0);
  auto a = lfdem::read_lfdem_config(kConf), b = lfdem::read_lfdem_config(back);
  CHECK(b.pos == a.pos);
  CHECK(b.radius == a.radius);
  CHECK(b.species == a.species);
  CHECK(b.lx == a.lx);
  CHECK(b.ly == a.ly);
  CHECK(b.lz == a.lz);
  // the output is not replaced without --force
  CHECK_THROWS_WITH(convert({h5, back}), ContainsSubstring("exists"));
  CHECK(convert({h5, back, "--force"}) == 0);
  std::remove(h5.c_str());
  std::remove(back.c_str());
}

TEST_CASE("convert: HDF5 -> par_/int_ -> HDF5 frames (centred LF_DEM frame)", "[io][convert]") {
  // 2D frame with particles in both halves, a Lees-Edwards offset and contacts across it
  lfdem::HostFrame f;
  f.dim = 2; f.N = 4; f.lx = 10; f.ly = 0; f.lz = 10; f.shear_disp = 3.0;
  f.strain = 0.3; f.time = 0.7; f.step = 0; f.shear_rate = 2.0;
  f.pos = {1.0, 0, 1.0, 9.5, 0, 9.0, 5.0, 0, 5.5, 2.0, 0, 3.0};
  f.vel = {2.0, 0, 0.1, 18.3, 0, -0.2, 11.0, 0, 0.0, 6.1, 0, 0.05};
  f.omega = {0, -1.0, 0, 0, -0.9, 0, 0, -1.1, 0, 0, -1.2, 0};
  f.radius = {1.0, 1.4, 1.0, 1.4};
  f.species = {0, 1, 0, 1};
  f.c_p0 = {0, 0}; f.c_p1 = {1, 3}; f.c_state = {2, 3};
  f.c_fn = {0.5, 1.5}; f.c_ft = {0.1, 0, 0.2, -0.3, 0, 0.4}; f.c_image = {0, 0, 0, 0, 0, 0};
  f.obs.viscosity = 5.0; f.obs.shear_rate = 2.0; f.obs.strain = 0.3; f.obs.time = 0.7;
  const std::string h5 = tmp_path("pi.h5"), par = tmp_path("par_x.dat"), it = tmp_path("int_x.dat"),
                    h5b = tmp_path("pi_back.h5");
  {
    lfdem::TrajectoryWriter w;
    w.create(h5, f, "s", "v", true);
    w.write_observables(f.obs);
    w.write_frame(f);
  }
  REQUIRE(convert({h5, par, "--to", "par"}) == 0);
  REQUIRE(convert({h5, it, "--to", "int"}) == 0);
  // particle 1 (z = 9 > lz/2) appears below the mid plane, shifted by -D_x, v_x - gdot lz
  {
    std::ifstream in(par);
    std::string line;
    bool seen = false;
    while (std::getline(in, line))
      if (line.rfind("1 1.4 ", 0) == 0) {
        double i, a, x, y, z, vx;
        std::sscanf(line.c_str(), "%lf %lf %lf %lf %lf %lf", &i, &a, &x, &y, &z, &vx);
        CHECK(x == Approx(9.5 - 5.0 - 3.0));
        CHECK(z == Approx(-1.0));
        CHECK(vx == Approx(18.3 - 20.0));
        seen = true;
      }
    CHECK(seen);
  }
  auto frames = lfdem::read_lfdem_par(par, it);
  REQUIRE(frames.size() == 1);
  const auto& g = frames[0];
  CHECK(g.dim == 2);
  CHECK(g.strain == Approx(0.3));
  CHECK(g.shear_disp == Approx(3.0));
  CHECK(g.shear_rate == Approx(2.0));
  for (size_t k = 0; k < f.pos.size(); ++k) {
    INFO(k);
    CHECK(g.pos[k] == Approx(f.pos[k]).margin(1e-8));
    CHECK(g.vel[k] == Approx(f.vel[k]).margin(1e-8));
    CHECK(g.omega[k] == Approx(f.omega[k]).margin(1e-8));
  }
  CHECK(g.c_p0 == f.c_p0);
  CHECK(g.c_p1 == f.c_p1);
  CHECK(g.c_state == f.c_state);
  CHECK(g.c_fn == std::vector<double>{0.5, 1.5});
  CHECK(g.c_ft[2] == Approx(0.2));
  // and to HDF5 again through the command
  REQUIRE(convert({par, h5b, "--int", it}) == 0);
  lfdem::TrajectoryReader r(h5b);
  lfdem::HostFrame h;
  r.read_frame(0, h);
  CHECK(h.c_p0.size() == 2);
  CHECK(h.pos[5] == Approx(9.0));
  for (auto& p : {h5, par, it, h5b}) std::remove(p.c_str());
}

TEST_CASE("convert: LF_DEM parameter file + -s 5r -> scene (spec §10.1 check run)", "[io][convert]") {
  auto r = lfdem::convert_lfdem_parameters(kParams, "-s 5r", kConf);
  const auto& p = r.params;
  CHECK(p.control == lfdem::Control::Stress);
  CHECK(p.control_value == 5.0);
  CHECK(p.kn == 5000.0);
  CHECK(p.kt == 2500.0);
  CHECK(p.mu == 1.0);
  CHECK(p.mu_dynamic == 1.0);
  CHECK(p.friction == lfdem::FrictionModel::Coulomb);
  CHECK(p.lubrication == lfdem::LubModel::Tangential);
  CHECK(p.lub_max_gap == 0.5);
  CHECK(p.lub_delta == 1e-3);
  CHECK(p.sd_coeff == 1e-8);
  CHECK(p.contact_relaxation_time == 2e-3);
  CHECK(p.contact_relaxation_time_tan == 0.0);
  CHECK(p.repulsive_length == 0.02);
  CHECK(p.integrator == lfdem::Integrator::PredictorCorrector);
  CHECK(p.disp_max == 1e-3);
  CHECK(p.strain_end == 1e-2);
  CHECK(p.data_every == 1e-3);
  CHECK(p.frame_every == 1e-2);
  CHECK(p.lfdem_compat);
  CHECK(p.repulsion_prefactor_lfdem);
  CHECK_FALSE(p.einstein_term);
  CHECK(p.dim == 3);
  CHECK(p.N == 200);
  CHECK(p.phi == Approx(0.45).margin(1e-4));
  CHECK(p.size_ratio == Approx(1.4));
  CHECK(p.large_share == Approx(53 * std::pow(1.4, 3) / (147 + 53 * std::pow(1.4, 3))));
  CHECK_THAT(p.init_file, ContainsSubstring("D3N200VF0.45Bidi1.4_0.5Cubic_1.dat"));
  CHECK(r.unsupported.empty());
  bool renamed = false;
  for (auto& n : r.notes) renamed |= n.find("repulsiveforce_length") != std::string::npos;
  CHECK(renamed);
  CHECK(std::find(r.ignored.begin(), r.ignored.end(), "out_data_particle") != r.ignored.end());
  // the scene written by the command reads back to the same parameters
  const std::string out = tmp_path("scene.toml");
  REQUIRE(convert({kParams, out, "-s", "5r", "--config", kConf}) == 0);
  auto q = lfdem::load_scene_file(out);
  CHECK(lfdem::scene_to_toml(q) == lfdem::scene_to_toml(p));
  std::remove(out.c_str());
}

TEST_CASE("convert: rate control, unit suffixes and references", "[io][convert]") {
  std::string p = write_file("rate.txt",
                             "/* header */\nkn = 100h; // F_H units\nkt = 0.4kn;\n"
                             "time_end = 5r;\ncontact_relaxation_time = 1e-2h;\n"
                             "lubrication_model = normal;\nfriction_model = 3;\nbrownian = 1;\n");
  auto r = lfdem::convert_lfdem_parameters(p, "-r 0.2r", "");
  CHECK(r.params.control == lfdem::Control::Rate);
  CHECK(r.params.control_value == 0.2);
  CHECK(r.params.kn == Approx(20.0));       // 100 F_H = 100 * 0.2 F_R
  CHECK(r.params.kt == Approx(8.0));
  CHECK(r.params.strain_end == Approx(1.0));  // 5 t* at gammadot = 0.2
  CHECK(r.params.contact_relaxation_time == Approx(0.05));
  CHECK(r.params.lubrication == lfdem::LubModel::Normal);
  CHECK(r.params.friction == lfdem::FrictionModel::Infinite);
  REQUIRE(r.unsupported.size() == 1);
  CHECK_THAT(r.unsupported[0], ContainsSubstring("brownian"));
  std::remove(p.c_str());
}

TEST_CASE("convert: bad parameter files and controls", "[io][convert]") {
  CHECK_THAT(conversion_error("kn = 5000s;\n", "-s 5r"), ContainsSubstring("unsupported unit suffix 's'"));
  CHECK_THAT(conversion_error("\n\nkn = 5000r\nkt = 2;\n", "-s 5r"), ContainsSubstring(":3: missing ';' after 'kn = 5000r'"));
  CHECK_THAT(conversion_error("mu_static = 1;\nkn = 100h;\n", "-s 5r"), ContainsSubstring(":2: kn = 100h"));
  CHECK_THAT(conversion_error("time_end = 3r;\n", "-s 5r"), ContainsSubstring("cannot be converted to strain"));
  CHECK_THAT(conversion_error("kt = 0.5kr;\n", "-s 5r"), ContainsSubstring("refers to kr, which is not set"));
  CHECK_THAT(conversion_error("/* open comment\nkn = 1r;\n", "-s 5r"), ContainsSubstring("unterminated"));
  CHECK_THAT(conversion_error("kn = 1r;\n", "-x 5r"), ContainsSubstring("expected -s VALUEr"));
  CHECK_THAT(conversion_error("kn = 1r;\n", "-s 5h"), ContainsSubstring("only repulsion units"));
  CHECK_THAT(conversion_error("lub_max_gap = -1;\n", "-s 5r"), ContainsSubstring("max_gap"));
}
