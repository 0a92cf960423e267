// The observables LF_DEM writes in its data_ files, against files written by LF_DEM itself
// (tests/data/lfdem/README.md), and `lfdem convert TRAJ.h5 data_X.dat`.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <hdf5.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "src/convert.hpp"
#include "src/io/h5md.hpp"
#include "src/run.hpp"
#include "src/scene.hpp"
#include "tests/test_io_util.hpp"
#include "tests/test_paths.hpp"
#include "tests/test_run_util.hpp"

using Catch::Approx;

namespace {
const std::string kData = lfdem_test::source_dir() + "/tests/data/lfdem/";
const std::string kParams = lfdem_test::shared_dir() + "/reference/lfdem/repulsive_stress.txt";

std::string tmp_path(const std::string& name) {
  return "/tmp/lfdem_test_lfdem_data_" + std::to_string((long)::getpid()) + "_" + name;
}

// An LF_DEM data_ file: column names ("#N: name" / "#N-M: name", first column of each) and rows
// ("n" read as NaN).
struct DataFile {
  std::vector<std::string> names;
  std::map<std::string, int> col;
  std::vector<std::vector<double>> rows;
  double at(int row, const std::string& name) const {
    auto it = col.find(name);
    if (it == col.end()) throw std::runtime_error("no column " + name);
    return rows.at(row).at(it->second);
  }
};
DataFile read_data(const std::string& path) {
  DataFile d;
  std::ifstream in(path);
  if (!in) throw std::runtime_error("cannot open " + path);
  std::string l;
  while (std::getline(in, l)) {
    if (l.empty()) continue;
    if (l[0] == '#') {
      const auto c = l.find(':');
      if (c != std::string::npos && c > 1 && std::isdigit((unsigned char)l[1])) {
        const std::string name = l.substr(c + 2);
        d.names.push_back(name);
        d.col[name] = std::atoi(l.c_str() + 1) - 1;
      }
      continue;
    }
    std::istringstream s(l);
    std::string t;
    std::vector<double> row;
    while (s >> t) row.push_back(t == "n" ? NAN : std::strtod(t.c_str(), nullptr));
    d.rows.push_back(row);
  }
  return d;
}

// Our run of `conf` under LF_DEM's check parameters and `control`, evaluated at strain 0.
// lubrication "normal": LF_DEM's check parameters with lubrication_model = normal (as the
// parameter file the reference was made with, tests/data/lfdem/README.md)
std::string normal_lubrication_params() {
  std::string t = lfdem_test::read_file(kParams);
  const std::string a = "lubrication_model = tangential;";
  const auto at = t.find(a);
  REQUIRE(at != std::string::npos);
  t.replace(at, a.size(), "lubrication_model = normal;");
  const std::string path = tmp_path("fricn.txt");
  std::ofstream(path) << t;
  return path;
}

std::string run_strain0(const std::string& conf, const std::string& control, const std::string& name,
                        const std::string& params = kParams,
                        lfdem::StressParts parts = lfdem::StressParts::PerForce) {
  auto conv = lfdem::convert_lfdem_parameters(params, control, conf);
  conv.params.stress_parts = parts;
  const std::string scene = tmp_path(name + ".toml"), out = tmp_path(name + ".h5");
  std::ofstream(scene) << lfdem::scene_to_toml(conv.params);
  REQUIRE(lfdem::run(lfdem_test::quiet_run(scene, out, 0)) == 0);
  std::remove(scene.c_str());
  std::remove(lfdem::default_checkpoint_for_output(out).c_str());
  return out;
}

// LF_DEM prints 6 significant digits
void check_printed(double ours, double lfdem, const char* what) {
  INFO(what << ": ours " << ours << ", LF_DEM " << lfdem);
  CHECK(ours == Approx(lfdem).epsilon(1e-5).margin(1e-12));
}

void compare_with_lfdem(const std::string& traj, const std::string& data_path, bool contacts = true) {
  const DataFile L = read_data(data_path);
  lfdem::TrajectoryReader r(traj);
  auto v = [&](const char* n) { return r.observable(n).value.at(0); };
  // the quantities both programs define the same way
  check_printed(v("shear_rate"), L.at(0, "shear rate"), "shear rate");
  check_printed(v("viscosity"), L.at(0, "viscosity"), "viscosity");
  check_printed(v("N1"), L.at(0, "N1 viscosity"), "N1");
  check_printed(v("N2"), L.at(0, "N2 viscosity"), "N2");
  check_printed(v("pressure"), L.at(0, "particle pressure"), "particle pressure");
  check_printed(v("min_gap"), L.at(0, "min gap"), "min gap");
  check_printed(v("contact_number"), L.at(0, "contact number"), "contact number");
  check_printed(v("frictional_contact_number"), L.at(0, "frictional contact number"), "frictional contact number");
  check_printed(v("n_interactions"), L.at(0, "number of interaction"), "number of interaction");
  check_printed(v("max_angular_velocity"), L.at(0, "max angular velocity"), "max angular velocity");
  // with the CG solution's drag-weighted mean translation removed (src/sim/evaluate.cpp
  // remove_drift): with sd_coeff = 1e-8 it was up to 17 % of max velocity
  check_printed(v("max_velocity"), L.at(0, "max velocity"), "max velocity");
  check_printed(v("max_tangential_displacement"), L.at(0, "max tangential displacement"), "max tangential displacement");
  check_printed(v("energy"), L.at(0, "energy"), "energy");
  if (contacts) CHECK(v("contact_number") > 0);  // the _ov configurations start with overlaps
  else CHECK(v("contact_number") == 0);
  CHECK(v("Z") == v("frictional_contact_number"));
  // the groups, booked per force as LF_DEM does (docs/interfaces.md, "Stress groups"), each to
  // LF_DEM's printed digits, and they add up to the total
  check_printed(v("viscosity_contact"), L.at(0, "Viscosity(contact)"), "Viscosity(contact)");
  check_printed(v("viscosity_dashpot"), L.at(0, "Viscosity(dashpot)"), "Viscosity(dashpot)");
  check_printed(v("viscosity_hydro"), L.at(0, "Viscosity(hydro)"), "Viscosity(hydro)");
  check_printed(v("viscosity_repulsive"), L.at(0, "Viscosity(repulsion)"), "Viscosity(repulsion)");
  check_printed(v("pressure_contact"), L.at(0, "particle pressure contact"), "particle pressure contact");
  CHECK(v("viscosity_contact") + v("viscosity_hydro") + v("viscosity_repulsive") + v("viscosity_dashpot") ==
        Approx(v("viscosity")).epsilon(1e-12));
  // the stress tensors: groups add up, and give eta, N1, N2 and the pressures
  const char* comps[6] = {"xx", "xy", "xz", "yz", "yy", "zz"};
  double tot[6];
  for (int k = 0; k < 6; ++k) {
    tot[k] = v(("stress_total_" + std::string(comps[k])).c_str());
    double sum = 0;
    for (const char* g : {"contact", "hydro", "repulsive", "dashpot"})
      sum += v(("stress_" + std::string(g) + "_" + comps[k]).c_str());
    CHECK(sum == Approx(tot[k]).epsilon(1e-12).margin(1e-12));
  }
  const double rate = v("shear_rate");
  CHECK(tot[2] / rate == Approx(v("viscosity")).epsilon(1e-12));
  CHECK((tot[0] - tot[5]) / rate == Approx(v("N1")).epsilon(1e-10));
  CHECK((tot[5] - tot[4]) / rate == Approx(v("N2")).epsilon(1e-10));
  CHECK(-(tot[0] + tot[4] + tot[5]) / 3 == Approx(v("pressure")).epsilon(1e-12));
  CHECK(-(v("stress_contact_xx") + v("stress_contact_yy") + v("stress_contact_zz")) / 3 ==
        Approx(v("pressure_contact")).epsilon(1e-12));
  CHECK(v("stress_contact_xz") / rate == Approx(v("viscosity_contact")).epsilon(1e-12));
  CHECK(v("max_velocity") > 0);
}

// Our strain-0 run of the configuration tests/data/lfdem/`conf` under `control` against LF_DEM's
// data_ file tests/data/lfdem/`data`.
void check_run_against_lfdem(const std::string& conf, const std::string& control, const std::string& name,
                             const std::string& data, bool contacts = true, const std::string& params = kParams) {
  INFO(conf << " " << control << " vs " << data);
  const std::string traj = run_strain0(kData + conf, control, name, params);
  compare_with_lfdem(traj, kData + data, contacts);
  std::remove(traj.c_str());
}
}  // namespace

TEST_CASE("observables: LF_DEM's data_ columns at strain 0, 2D stress control with contacts", "[io][lfdem_data]") {
  check_run_against_lfdem("D2N40VF0.79Bidi1.4_0.5Square_ov.dat", "-s 100r", "d2",
                          "data_D2N40VF0.79Bidi1.4_0.5Square_ov_fric_stress100r_shear.dat");
}

TEST_CASE("observables: LF_DEM's data_ columns at strain 0, 3D rate control with contacts", "[io][lfdem_data]") {
  check_run_against_lfdem("D3N40VF0.46Bidi1.4_0.5Cubic_ov.dat", "-r 0.2r", "d3",
                          "data_D3N40VF0.46Bidi1.4_0.5Cubic_ov_fric_rate0.2r_shear.dat");
}

TEST_CASE("observables: LF_DEM's data_ columns at strain 0, 2D rate control with contacts", "[io][lfdem_data]") {
  check_run_against_lfdem("D2N40VF0.79Bidi1.4_0.5Square_ov.dat", "-r 0.2r", "d2r",
                          "data_D2N40VF0.79Bidi1.4_0.5Square_ov_fric_rate0.2r_shear.dat");
}

TEST_CASE("observables: LF_DEM's data_ columns at strain 0, 3D stress control with contacts", "[io][lfdem_data]") {
  check_run_against_lfdem("D3N40VF0.46Bidi1.4_0.5Cubic_ov.dat", "-s 10r", "d3s",
                          "data_D3N40VF0.46Bidi1.4_0.5Cubic_ov_fric_stress10r_shear.dat");
}

TEST_CASE("observables: LF_DEM's data_ columns at strain 0, normal lubrication, 2D stress and 3D rate control",
          "[io][lfdem_data]") {
  const std::string prm = normal_lubrication_params();
  check_run_against_lfdem("D2N40VF0.79Bidi1.4_0.5Square_ov.dat", "-s 100r", "d2n",
                          "data_D2N40VF0.79Bidi1.4_0.5Square_ov_fricn_stress100r_shear.dat", true, prm);
  check_run_against_lfdem("D3N40VF0.46Bidi1.4_0.5Cubic_ov.dat", "-r 0.2r", "d3n",
                          "data_D3N40VF0.46Bidi1.4_0.5Cubic_ov_fricn_rate0.2r_shear.dat", true, prm);
  std::remove(prm.c_str());
}

TEST_CASE("observables: LF_DEM's data_ columns at strain 0, contact-free 2D stress and 3D rate control",
          "[io][lfdem_data]") {
  check_run_against_lfdem("D2N40VF0.78Bidi1.4_0.5Square_1.dat", "-s 100r", "d2c",
                          "data_D2N40VF0.78Bidi1.4_0.5Square_1_fric_stress100r_shear.dat", false);
  check_run_against_lfdem("D3N40VF0.45Bidi1.4_0.5Cubic_1.dat", "-r 0.2r", "d3c",
                          "data_D3N40VF0.45Bidi1.4_0.5Cubic_1_fric_rate0.2r_shear.dat", false);
}

TEST_CASE("observables: stress_parts = \"total_velocity\" books the whole stresslet as hydro", "[io][lfdem_data]") {
  const std::string conf = kData + "D2N40VF0.79Bidi1.4_0.5Square_ov.dat";
  const std::string a = run_strain0(conf, "-s 100r", "pf");
  const std::string b = run_strain0(conf, "-s 100r", "tv", kParams, lfdem::StressParts::TotalVelocity);
  lfdem::TrajectoryReader ra(a), rb(b);
  auto va = [&](const char* n) { return ra.observable(n).value.at(0); };
  auto vb = [&](const char* n) { return rb.observable(n).value.at(0); };
  CHECK(va("viscosity") == vb("viscosity"));  // the same total, bit for bit
  CHECK(va("shear_rate") == vb("shear_rate"));
  CHECK(vb("viscosity_dashpot") == 0);
  // the stresslets the springs, repulsion and dashpots induce are hydro in total_velocity
  CHECK(vb("viscosity_hydro") != va("viscosity_hydro"));
  CHECK(vb("viscosity_hydro") - va("viscosity_hydro") ==
        Approx(va("viscosity_contact") - vb("viscosity_contact") + va("viscosity_repulsive") - vb("viscosity_repulsive") +
               va("viscosity_dashpot"))
            .epsilon(1e-9));
  for (const auto& f : {a, b}) std::remove(f.c_str());
}

TEST_CASE("convert: TRAJ.h5 -> LF_DEM data_ file (LF_DEM's columns and names)", "[io][lfdem_data]") {
  const std::string ref = kData + "data_D2N40VF0.79Bidi1.4_0.5Square_ov_fric_stress100r_shear.dat";
  const std::string traj = run_strain0(kData + "D2N40VF0.79Bidi1.4_0.5Square_ov.dat", "-s 100r", "conv");
  const std::string out = "/tmp/data_lfdem_test_" + std::to_string((long)::getpid()) + ".dat";  // data_ name: the kind
  {
    std::vector<std::string> args = {"convert", traj, out, "--force"};
    std::vector<char*> av;
    for (auto& a : args) av.push_back(&a[0]);
    REQUIRE(lfdem::convert_main((int)av.size(), av.data()) == 0);
  }
  const DataFile L = read_data(ref), D = read_data(out);
  CHECK(D.names == L.names);  // the same columns in the same order, as LF_DEM's scripts expect
  REQUIRE(D.rows.size() == 1);
  CHECK(D.rows[0].size() == L.rows[0].size());
  double eta = 0;
  {
    lfdem::TrajectoryReader r(traj);
    eta = r.observable("viscosity").value[0];
    CHECK(D.at(0, "viscosity") == Approx(eta).epsilon(1e-5));
    CHECK(D.at(0, "particle pressure") == Approx(r.observable("pressure").value[0]).epsilon(1e-5));
    CHECK(D.at(0, "number of interaction") == r.observable("n_interactions").value[0]);
  }
  CHECK(D.at(0, "kn") == L.at(0, "kn"));
  for (const char* n : {"viscosity", "shear rate", "N1 viscosity", "N2 viscosity", "particle pressure",
                        "contact number", "frictional contact number", "number of interaction",
                        "Viscosity(contact)", "Viscosity(dashpot)", "Viscosity(hydro)", "Viscosity(repulsion)",
                        "particle pressure contact"})
    check_printed(D.at(0, n), L.at(0, n), n);
  // an older trajectory (no pressure observable): read, and written as "n"
  {
    hid_t f = H5Fopen(traj.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    REQUIRE(H5Ldelete(f, "/observables/pressure", H5P_DEFAULT) >= 0);
    H5Fclose(f);
  }
  {
    lfdem::TrajectoryReader old(traj);
    CHECK_FALSE(old.has_observable("pressure"));
    CHECK(old.has_observable("viscosity"));
    lfdem::HostFrame h;
    old.read_frame(0, h);
    CHECK(h.obs.viscosity == eta);
    std::ofstream o(out, std::ios::trunc);
    lfdem::write_lfdem_data(o, old);
  }
  const DataFile O = read_data(out);
  CHECK(std::isnan(O.at(0, "particle pressure")));
  CHECK(O.at(0, "viscosity") == D.at(0, "viscosity"));
  // appending to it (a restart) keeps its set of observables
  {
    lfdem::TrajectoryWriter w;
    w.append(traj, 2, 40, 0);
    lfdem::Observables ob;
    ob.step = 1;
    ob.viscosity = 7.0;
    ob.pressure = 3.0;
    w.write_observables(ob);
    w.close();
    lfdem::TrajectoryReader again(traj);
    CHECK_FALSE(again.has_observable("pressure"));
    REQUIRE(again.observable("viscosity").value.size() == 2);
    CHECK(again.observable("viscosity").value[1] == 7.0);
    CHECK(again.n_observable_rows() == 2);
  }
  std::remove(out.c_str());
  std::remove(traj.c_str());
}
