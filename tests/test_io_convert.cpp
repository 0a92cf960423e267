// lfdem convert: LF_DEM configuration .dat -> our HDF5 -> .dat; our HDF5 -> par_/int_ -> back;
// LF_DEM parameter file + control -> scene (the reference check run of docs/physics.md §12).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>
#include <cstdlib>
#include <string>
#include <vector>

#include "src/convert.hpp"
#include "src/core/errors.hpp"
#include "src/io/h5md.hpp"
#include "src/scene.hpp"
#include "analysis/cli.hpp"
#include "tests/test_io_util.hpp"
#include "tests/test_paths.hpp"
#include "src/terms.hpp"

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

TEST_CASE("convert: LF_DEM parameter file + -s 5r -> scene (docs/physics.md §12 check run)", "[io][convert]") {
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
  CHECK(term_value(p, "repulsion", "length") == 0.02);
  CHECK(p.integrator == lfdem::Integrator::PredictorCorrector);
  CHECK(p.disp_max == 1e-3);
  CHECK(p.dt_slide_lag);  // LF_DEM's time-step rule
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

// ---- files written by LF_DEM itself (tests/data/lfdem/README.md)
namespace {
const std::string kData = lfdem_test::source_dir() + "/tests/data/lfdem/";
const std::string kPar2 = kData + "par_D2N40VF0.78Bidi1.4_0.5Square_1_fric_stress100r_shear.dat";
const std::string kInt2 = kData + "int_D2N40VF0.78Bidi1.4_0.5Square_1_fric_stress100r_shear.dat";
const std::string kPar3 = kData + "par_D3N40VF0.45Bidi1.4_0.5Cubic_1_fric_rate0.2r_shear.dat";
const std::string kInt3 = kData + "int_D3N40VF0.45Bidi1.4_0.5Cubic_1_fric_rate0.2r_shear.dat";
int analyze(std::vector<std::string> args) {
  args.insert(args.begin(), "analyze");
  std::vector<char*> av;
  for (auto& a : args) av.push_back(&a[0]);
  return lfdem::analysis::analyze_main((int)av.size(), av.data());
}
}  // namespace

TEST_CASE("convert: LF_DEM's own par_/int_ files (keyworded frame headers), 2D stress control", "[io][convert]") {
  std::vector<std::string> notes;
  auto frames = lfdem::read_lfdem_par(kPar2, kInt2, &notes);
  CHECK(notes.empty());  // "# data in repulsion units."
  REQUIRE(frames.size() == 5);
  const double lx = 14.671, lz = 14.671;
  const auto& f0 = frames[0];
  CHECK(f0.dim == 2);
  CHECK(f0.N == 40);
  CHECK(f0.lx == lx);
  CHECK(f0.ly == 0);
  CHECK(f0.strain == 0);
  CHECK(f0.shear_rate == 0.989548);                       // "# shear rate : 0.989548"
  CHECK(f0.obs.viscosity == Approx(100 / 0.989548));     // "# target stress : 100"
  CHECK(frames[4].strain == Approx(0.02));
  CHECK(frames[1].shear_disp == Approx(frames[1].strain * lz).epsilon(1e-4));
  // particle 0 of the first frame: "0 1 0.774383 0 1.46782 3.93293 0 -1.34941 0 -0.560378 0 ..."
  // (centred frame, z > 0: not shifted)
  CHECK(f0.radius[0] == 1.0);
  CHECK(f0.pos[0] == Approx(0.774383 + lx / 2));
  CHECK(f0.pos[1] == 0.0);
  CHECK(f0.pos[2] == Approx(1.46782));
  CHECK(f0.vel[0] == Approx(3.93293));
  CHECK(f0.vel[2] == Approx(-1.34941));
  CHECK(f0.omega[1] == Approx(-0.560378));
  // particle 2 lies below the mid plane in LF_DEM's frame: "2 1 3.6329 0 -6.85626 -6.92023 ..."
  CHECK(f0.pos[6] == Approx(3.6329 + lx / 2));
  CHECK(f0.pos[8] == Approx(-6.85626 + lz));
  CHECK(f0.vel[6] == Approx(-6.92023 + 0.989548 * lz));
  // every position inside the box, time increasing from 0
  for (const auto& f : frames) {
    for (int i = 0; i < f.N; ++i) {
      CHECK(f.pos[3 * i] >= 0);
      CHECK(f.pos[3 * i] < lx);
      CHECK(f.pos[3 * i + 2] >= 0);
      CHECK(f.pos[3 * i + 2] < lz);
    }
  }
  CHECK(frames[0].time == Approx(0.0));
  for (size_t k = 1; k < frames.size(); ++k) CHECK(frames[k].time > frames[k - 1].time);
  // contacts (int_ lines with state >= 1; counted in the file with awk: 0, 5, 9, 13, 20)
  const std::vector<size_t> expect{0, 5, 9, 13, 20};
  for (size_t k = 0; k < frames.size(); ++k) {
    INFO(k);
    CHECK(frames[k].c_p0.size() == expect[k]);
    CHECK(frames[k].obs.n_contacts == (int)expect[k]);
    for (size_t c = 0; c < frames[k].c_p0.size(); ++c) {
      CHECK(frames[k].c_p0[c] < frames[k].c_p1[c]);
      CHECK(frames[k].c_state[c] >= 1);
      CHECK(frames[k].c_fn[c] >= 0);
    }
  }
  // convert with the command, then our analyses read it
  const std::string h5 = tmp_path("lfdem2d.h5");
  REQUIRE(convert({kPar2, h5, "--int", kInt2, "--force"}) == 0);
  lfdem::TrajectoryReader r(h5);
  CHECK(r.n_frames() == 5);
  CHECK(r.dim() == 2);
  lfdem::HostFrame h;
  r.read_frame(4, h);
  CHECK(h.c_p0.size() == 20);
  CHECK(h.strain == Approx(0.02));
  CHECK(analyze({h5, "--from-strain", "0", "--no-correlations"}) == 0);
  const std::string out = tmp_path("lfdem2d_analysis.h5");
  CHECK(analyze({h5, "--from-strain", "0", "-o", out}) == 0);
  std::remove(out.c_str());
  std::remove(h5.c_str());
}

TEST_CASE("convert: LF_DEM's own par_/int_ files, 3D rate control, contact free", "[io][convert]") {
  auto frames = lfdem::read_lfdem_par(kPar3, kInt3);
  REQUIRE(frames.size() == 5);
  for (const auto& f : frames) {
    CHECK(f.dim == 3);
    CHECK(f.N == 40);
    CHECK(f.shear_rate == 0.2);        // "# shear rate : 0.2", no target stress line
    CHECK(f.obs.viscosity == 0.0);
    CHECK(f.c_p0.empty());             // every interaction has state 0
    CHECK(f.time == Approx(f.strain / 0.2));
  }
  // "0 1 -1.94593 -2.19254 -1.0244 -0.0403359 -0.0514497 -0.124623 ..." (z < 0: shifted)
  const auto& f0 = frames[0];
  CHECK(f0.pos[0] == Approx(std::fmod(-1.94593 + f0.shear_disp + f0.lx / 2 + f0.lx, f0.lx)));
  CHECK(f0.pos[1] == Approx(-2.19254 + f0.ly / 2));
  CHECK(f0.pos[2] == Approx(-1.0244 + f0.lz));
  CHECK(f0.vel[0] == Approx(-0.0403359 + 0.2 * f0.lz));
  const std::string h5 = tmp_path("lfdem3d.h5");
  REQUIRE(convert({kPar3, h5, "--int", kInt3, "--force"}) == 0);
  CHECK(analyze({h5, "--from-strain", "0", "--no-correlations"}) == 0);
  std::remove(h5.c_str());
}

TEST_CASE("convert: older LF_DEM par_/int_ files (one numeric frame line)", "[io][convert]") {
  // LF_DEM v2.0-525 (shared/reference/lfdem): "# 0 0 1.26729 5 0", 17-column int_ with state 0 lines
  const std::string par = kRef + "par_D3N200VF0.45Bidi1.4_0.5Cubic_1_repulsive_stress_stress5r.dat";
  const std::string it = kRef + "int_D3N200VF0.45Bidi1.4_0.5Cubic_1_repulsive_stress_stress5r.dat";
  auto frames = lfdem::read_lfdem_par(par, it);
  REQUIRE(frames.size() >= 1);
  CHECK(frames[0].N == 200);
  CHECK(frames[0].shear_rate == 1.26729);
  CHECK(frames[0].obs.viscosity == Approx(5 / 1.26729));
  // and the 2017 variant under rate control: three numbers, no stress
  const std::string p2 = write_file("par_old.dat",
                                    "# LF_DEM version v2\n# np 2\n# VF 0.1\n# Lx 10\n# Ly 0\n# Lz 10\n"
                                    "# data in repulsion units.\n#1: particle index\n#2: radius\n"
                                    "#3-5: position (x, y, z)\n#6-8: velocity (x, y, z)\n"
                                    "#9-11: angular velocity (x, y, z)\n\n# 0.5 5 0.2\n"
                                    "0 1 1 0 2 0.4 0 0 0 -0.1 0\n1 1 -2 0 -3 -1.6 0 0 0 -0.1 0\n");
  // and LF_DEM before 2016: one column description per component, five numbers per frame line
  const std::string p3 = write_file("par_2015.dat",
                                    "# LF_DEM version v1\n# np 2\n# VF 0.1\n# Lx 10\n# Ly 0\n# Lz 10\n"
                                    "#1: number of the particle\n#2: radius\n#3: position x\n#4: position y\n"
                                    "#5: position z\n#6: velocity x\n#7: velocity y\n#8: velocity z\n"
                                    "#9: angular velocity x\n#10: angular velocity y\n#11: angular velocity z\n"
                                    "#12: stress_rr\n#13: stress_thetatheta\n#14: stress_rtheta\n"
                                    "#15: angle (for 2D simulation only)\n"
                                    "# 0.5 5 0.2 3 2.5\n0 1 1 0 2 0.4 0 0 0 -0.1 0 0 0 0 0\n"
                                    "1 1 -2 0 -3 -1.6 0 0 0 -0.3 0 0 0 0 0\n");
  const std::string i3 = write_file("int_2015.dat",
                                    "# np 2\n#1: particle 1 label\n#2: particle 2 label\n#3: contact state (0 = no contact)\n"
                                    "#4: normal vector, oriented from particle 1 to particle 2 x\n"
                                    "#5: normal vector, oriented from particle 1 to particle 2 y\n"
                                    "#6: normal vector, oriented from particle 1 to particle 2 z\n"
                                    "#7: dimensionless gap = s-2, s = 2r/(a1+a2)\n#8: normal part of the lubrication force\n"
                                    "#9: tangential part of the lubrication force x\n#10: tangential part of the lubrication force y\n"
                                    "#11: tangential part of the lubrication force z\n"
                                    "#12: norm of the normal part of the contact force\n"
                                    "#13: tangential part of the contact force, x\n#14: tangential part of the contact force, y\n"
                                    "#15: tangential part of the contact force, z\n#16: norm of the normal repulsive force\n"
                                    "#17: Viscosity contribution of contact xF\n"
                                    "# 0.5 5 0.2 3 2.5\n0 1 2 0 0 1 -0.01 0 0 0 0 7.5 0.25 0 0.5 0 0\n");
  auto old15 = lfdem::read_lfdem_par(p3, i3);
  REQUIRE(old15.size() == 1);
  CHECK(old15[0].time == 2.5);
  CHECK(old15[0].obs.viscosity == Approx(3 / 0.2));
  CHECK(old15[0].omega[4] == -0.3);
  REQUIRE(old15[0].c_p0.size() == 1);
  CHECK(old15[0].c_fn[0] == 7.5);
  CHECK(old15[0].c_ft[2] == 0.5);
  std::remove(p3.c_str());
  std::remove(i3.c_str());
  auto g = lfdem::read_lfdem_par(p2, "");
  REQUIRE(g.size() == 1);
  CHECK(g[0].strain == 0.5);
  CHECK(g[0].shear_rate == 0.2);
  CHECK(g[0].pos[3] == Approx(-2 + 5 + 5));  // shifted particle: x + D + lx/2
  CHECK(g[0].pos[5] == Approx(7));
  CHECK(g[0].vel[3] == Approx(-1.6 + 2));
  std::remove(p2.c_str());
}

TEST_CASE("convert: par_/int_ errors name the file, line and column", "[io][convert]") {
  const std::string hdr = "# np 2\n# Lx 10\n# Ly 0\n# Lz 10\n#1: particle index\n#2: radius\n"
                          "#3-5: position (x, y, z)\n#6-8: velocity (x, y, z)\n";
  const std::string p1 = write_file("par_bad1.dat", hdr + "# cumulated strain : 0\n0 1 0 0 0 0 0 0\n");
  CHECK_THROWS_WITH(lfdem::read_lfdem_par(p1, ""), ContainsSubstring("no 'angular velocity (x, y, z)' column"));
  const std::string p2 = write_file("par_bad2.dat", "# np 2\n# Lx 10\n# Ly 0\n# Lz 10\n0 1 0 0 0 0 0 0 0 0 0\n");
  CHECK_THROWS_WITH(lfdem::read_lfdem_par(p2, ""), ContainsSubstring("par_bad2.dat:5: data line before the first frame header"));
  const std::string p3 = write_file("par_bad3.dat", "# np 2\n# Lx 10\n# Ly 0\n# Lz 10\n# shear disp : 0\n");
  CHECK_THROWS_WITH(lfdem::read_lfdem_par(p3, ""), ContainsSubstring(":5: '# shear disp : ...' before"));
  const std::string p4 = write_file("par_bad4.dat", "# np 2\n# Lx 10\n# Ly 0\n# Lz 10\n# cumulated strain : 0\n"
                                                    "0 1 1 0 1 0 0 0 0 0 0\n");
  CHECK_THROWS_WITH(lfdem::read_lfdem_par(p4, ""), ContainsSubstring("has 1 particle lines, the header says np 2"));
  for (auto& p : {p1, p2, p3, p4}) std::remove(p.c_str());
}

TEST_CASE("convert: LF_DEM's argument order, configuration path relative to the scene", "[io][convert]") {
  // a folder with its configuration and scenes: lfdem convert -s 5r CONF PARAMS SCENE
  // (LF_DEM -s 5r CONF PARAMS)
  const std::string dir = tmp_path("study"), moved = tmp_path("study_moved");
  REQUIRE(std::system(("rm -rf " + dir + " " + moved + " && mkdir -p " + dir + "/confs " + dir +
                       "/scenes && cp " + kConf + " " + dir + "/confs/").c_str()) == 0);
  const std::string conf = dir + "/confs/D3N200VF0.45Bidi1.4_0.5Cubic_1.dat";
  const std::string scene = dir + "/scenes/run.toml";
  REQUIRE(convert({"-s", "5r", conf, kParams, scene}) == 0);
  const std::string text = lfdem_test::read_file(scene);
  // stored relative to the scene's folder, resolved against it when loaded
  CHECK_THAT(text, ContainsSubstring("init_file = \"../confs/D3N200VF0.45Bidi1.4_0.5Cubic_1.dat\""));
  auto q = lfdem::load_scene_file(scene);
  auto ref = lfdem::convert_lfdem_parameters(kParams, "-s 5r", conf).params;
  CHECK(lfdem::scene_to_toml(q) == lfdem::scene_to_toml(ref));
  // the folder moves: the scene still finds its configuration
  REQUIRE(std::system(("mv " + dir + " " + moved).c_str()) == 0);
  auto m = lfdem::load_scene_file(moved + "/scenes/run.toml");
  CHECK(m.N == 200);
  CHECK_THAT(m.init_file, ContainsSubstring(moved + "/confs/D3N200VF0.45Bidi1.4_0.5Cubic_1.dat"));
  // the same order without SCENE: LF_DEM's run name in the current folder
  const std::string cwd = tmp_path("cwd");
  REQUIRE(std::system(("mkdir -p " + cwd).c_str()) == 0);
  char old[4096];
  REQUIRE(::getcwd(old, sizeof old) != nullptr);
  REQUIRE(::chdir(cwd.c_str()) == 0);
  const int rc = convert({"-s", "5r", kConf, kParams});
  const bool made = std::ifstream("D3N200VF0.45Bidi1.4_0.5Cubic_1_repulsive_stress_stress5r_shear.toml").good();
  REQUIRE(::chdir(old) == 0);
  CHECK(rc == 0);
  CHECK(made);
  // a configuration given as the parameter file: the message says what to write
  CHECK_THROWS_WITH(convert({kConf, tmp_path("x.toml"), "-s", "5r"}),
                    ContainsSubstring("is an LF_DEM configuration, not a parameter file; write `lfdem convert PARAMS.txt"));
  CHECK_THROWS_WITH(convert({kParams}), ContainsSubstring("LF_DEM's order `lfdem convert -s 100r CONF.dat PARAMS.txt"));
  // no doubled prefix (main adds "lfdem convert: error: ")
  try {
    convert({kParams, tmp_path("y.toml")});
    FAIL("no error");
  } catch (const lfdem::InputError& e) {
    CHECK(std::string(e.what()).rfind("lfdem convert", 0) == std::string::npos);
    CHECK_THAT(e.what(), ContainsSubstring("-s VALUEr"));
  }
  REQUIRE(std::system(("rm -rf " + moved + " " + cwd).c_str()) == 0);
}
