// `lfdem analyze` path: a small trajectory written in our HDF5 layout (docs/interfaces.md) is
// read back, analysed and written; broken inputs give clear errors and nonzero exits.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <hdf5.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

#include "analysis/cli.hpp"
#include "analysis/h5_io.hpp"
#include "src/io/h5md.hpp"  // the project's trajectory writer (compatibility check)

using namespace lfdem::analysis;
using lfdem::TrajectoryReader;
using Catch::Approx;
namespace fs = std::filesystem;

namespace {
// 2D trajectory of T frames: a triangular patch of 7 disks in contact (non-sliding) that
// straddles the LE boundary plus free disks, random velocities.
struct Traj {
  int T = 4, N = 30;
  double lx = 24, lz = 24, rate = 0.5;
  bool with_contacts = true;
  void write(const std::string& path) const {
    std::mt19937 rng(1);
    std::uniform_real_distribution<double> U(0, 1);
    std::vector<double> pos(T * N * 3, 0), vel(T * N * 3, 0), om(T * N * 3, 0), edges(T * 9, 0), time(T), strain(T), rad(N, 1.0);
    std::vector<long long> step(T), start(T), count(T);
    std::vector<int> pairs, state, image;
    for (int t = 0; t < T; ++t) {
      step[t] = 100 * t;
      time[t] = 1.0 * t;
      strain[t] = 1.0 + 0.5 * t;  // 1.0, 1.5, 2.0, 2.5: two frames at strain >= 2
      double D = std::fmod(strain[t] * lz, lx);
      double* e = &edges[9 * t];
      e[0] = lx;
      e[6] = D;
      e[8] = lz;
      start[t] = (long long)state.size();
      // patch centre (unwrapped) near the top boundary
      double cx = 6, cz = 23.2;
      std::vector<std::array<double, 2>> u{{cx, cz}};
      for (int k = 0; k < 6; ++k) u.push_back({cx + 2 * std::cos(k * M_PI / 3), cz + 2 * std::sin(k * M_PI / 3)});
      for (int i = 0; i < N; ++i) {
        double x, z;
        if (i < 7) { x = u[i][0]; z = u[i][1]; }
        else { x = 12 + 10 * U(rng); z = 3 + 12 * U(rng); }
        while (z >= lz) { z -= lz; x -= D; }
        x = std::fmod(x, lx);
        if (x < 0) x += lx;
        double* p = &pos[3 * (t * N + i)];
        p[0] = x;
        p[2] = z;
        double* v = &vel[3 * (t * N + i)];
        v[0] = rate * z + 0.1 * (U(rng) - 0.5);
        v[2] = 0.1 * (U(rng) - 0.5);
        om[3 * (t * N + i) + 1] = 0.5 * rate + 0.2 * (U(rng) - 0.5);
      }
      if (with_contacts) {
        auto add = [&](int i, int j) {
          double dx = pos[3 * (t * N + j)] - pos[3 * (t * N + i)], dz = pos[3 * (t * N + j) + 2] - pos[3 * (t * N + i) + 2];
          int nx = 0, nz = 0;
          if (dz > 0.5 * lz) { dz -= lz; dx -= D; nz = -1; }
          else if (dz < -0.5 * lz) { dz += lz; dx += D; nz = 1; }
          while (dx > 0.5 * lx) { dx -= lx; --nx; }
          while (dx < -0.5 * lx) { dx += lx; ++nx; }
          pairs.insert(pairs.end(), {i, j});
          state.push_back(2);
          image.insert(image.end(), {nx, 0, nz});
        };
        for (int k = 1; k <= 6; ++k) add(0, k);
        for (int k = 1; k <= 6; ++k) add(k, k % 6 + 1);
      }
      count[t] = (long long)state.size() - start[t];
    }
    // through the project's writer (the one layout, read by the one reader)
    lfdem::TrajectoryWriter w;
    lfdem::HostFrame f;
    f.dim = 2;
    f.N = N;
    f.radius = rad;
    f.species.assign(N, 0);
    w.create(path, f, "", "test", true);
    for (int t = 0; t < T; ++t) {
      f.step = step[t];
      f.time = time[t];
      f.strain = strain[t];
      f.lx = lx;
      f.lz = lz;
      f.shear_disp = edges[9 * t + 6];
      f.pos.assign(pos.begin() + 3 * N * t, pos.begin() + 3 * N * (t + 1));
      f.vel.assign(vel.begin() + 3 * N * t, vel.begin() + 3 * N * (t + 1));
      f.omega.assign(om.begin() + 3 * N * t, om.begin() + 3 * N * (t + 1));
      f.c_p0.clear(); f.c_p1.clear(); f.c_state.clear(); f.c_image.clear(); f.c_fn.clear(); f.c_ft.clear();
      for (long long k = start[t]; k < start[t] + count[t]; ++k) {
        f.c_p0.push_back(pairs[2 * k]);
        f.c_p1.push_back(pairs[2 * k + 1]);
        f.c_state.push_back(state[k]);
        f.c_fn.push_back(1.0);
        for (int a = 0; a < 3; ++a) {
          f.c_image.push_back(image[3 * k + a]);
          f.c_ft.push_back(0.0);
        }
      }
      f.obs = lfdem::Observables();
      f.obs.step = f.step;
      f.obs.time = f.time;
      f.obs.strain = f.strain;
      f.obs.shear_rate = rate;
      w.write_observables(f.obs);
      w.write_frame(f);
    }
    w.close();
    if (!with_contacts) {  // a file without its contact network
      hid_t h = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
      H5Ldelete(h, "/contacts", H5P_DEFAULT);
      H5Fclose(h);
    }
  }
};

int run_cli(int (*fn)(int, char**), std::vector<std::string> args, std::string* out = nullptr, std::string* err = nullptr) {
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  std::ostringstream o, e;
  auto* ob = std::cout.rdbuf(o.rdbuf());
  auto* eb = std::cerr.rdbuf(e.rdbuf());
  int rc = fn((int)argv.size(), argv.data());
  std::cout.rdbuf(ob);
  std::cerr.rdbuf(eb);
  if (out) *out = o.str();
  if (err) *err = e.str();
  return rc;
}
}  // namespace

TEST_CASE("trajectory reader round trip and lfdem analyze output", "[analysis]") {
  const fs::path dir = fs::temp_directory_path() / ("lfdem_ana_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string traj = (dir / "traj.h5").string(), out = (dir / "ana.h5").string();
  Traj tr;
  tr.write(traj);
  TrajectoryReader rd(traj);
  REQUIRE(rd.n_frames() == 4);
  REQUIRE(rd.n() == 30);
  REQUIRE(rd.dim() == 2);
  auto f = rd.frame(3);
  CHECK(f.strain == Approx(2.5));
  CHECK(f.shear_rate == Approx(0.5));
  CHECK(f.c_p0.size() == 12);
  CHECK(f.shear_disp == Approx(std::fmod(2.5 * 24, 24)));
  auto r = analyze_frame(f, AnalysisOptions{});
  CHECK(r.n_clusters == 1);
  CHECK(r.largest_cluster == 7);
  CHECK(r.Z == Approx(24.0 / 30));

  int rc = run_cli(analyze_main, {"analyze", traj, "-o", out, "--from-strain", "2"});
  REQUIRE(rc == 0);
  hid_t h = H5Fopen(out.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  REQUIRE(h >= 0);
  for (const char* p : {"/frames/strain", "/frames/m_rig_interior", "/frames/k3/percolating", "/clusters/Omega_nonaffine",
                        "/correlations/C_vx", "/correlations/omega_r_theta/inside_inside", "/pdf/inside_rigid_member_err"})
    CHECK(H5Oexists_by_name(h, p, H5P_DEFAULT) > 0);
  hid_t d = H5Dopen2(h, "/frames/strain", H5P_DEFAULT);
  hid_t sp = H5Dget_space(d);
  CHECK(H5Sget_simple_extent_npoints(sp) == 2);  // strain >= 2 only
  H5Sclose(sp);
  H5Dclose(d);
  {  // per-frame rigid labels [frames, N]: the same partition as analyze_frame
    hid_t dl = H5Dopen2(h, "/frames/rigid_label", H5P_DEFAULT);
    REQUIRE(dl >= 0);
    hid_t sl = H5Dget_space(dl);
    hsize_t dims[2] = {0, 0};
    REQUIRE(H5Sget_simple_extent_ndims(sl) == 2);
    H5Sget_simple_extent_dims(sl, dims, nullptr);
    CHECK(dims[0] == 2);
    CHECK(dims[1] == 30);
    std::vector<int> lab(dims[0] * dims[1]);
    H5Dread(dl, H5T_NATIVE_INT, H5S_ALL, H5S_ALL, H5P_DEFAULT, lab.data());
    int in_cluster = 0;
    for (int i = 0; i < 30; ++i) {
      CHECK(lab[30 + i] == r.rigid_label[i]);  // last analysed frame is frame 3
      in_cluster += lab[30 + i] >= 0;
    }
    CHECK(in_cluster == 7);
    H5Sclose(sl);
    H5Dclose(dl);
  }
  hid_t g = H5Gopen2(h, "/summary", H5P_DEFAULT);
  double m = -1;
  hid_t a = H5Aopen(g, "m_rig_member", H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_DOUBLE, &m);
  H5Aclose(a);
  CHECK(m == Approx(7.0 / 30));
  // the one default reading: /summary@m_rig is the member reading, and says so
  double md = -1;
  a = H5Aopen(g, "m_rig", H5P_DEFAULT);
  H5Aread(a, H5T_NATIVE_DOUBLE, &md);
  H5Aclose(a);
  CHECK(md == m);
  a = H5Aopen(g, "m_rig_reading", H5P_DEFAULT);
  REQUIRE(a >= 0);
  {
    hid_t ty = H5Aget_type(a);
    std::string rd;
    if (H5Tis_variable_str(ty) > 0) {
      char* c = nullptr;
      H5Aread(a, ty, &c);
      rd = c ? c : "";
      H5free_memory(c);
    } else {
      rd.resize(H5Tget_size(ty));
      H5Aread(a, ty, rd.data());
      rd = rd.c_str();
    }
    H5Tclose(ty);
    CHECK(rd == "member");
  }
  H5Aclose(a);
  H5Gclose(g);
  H5Fclose(h);
  fs::remove_all(dir);
}

TEST_CASE("lfdem analyze: errors name the problem and exit nonzero", "[analysis]") {
  const fs::path dir = fs::temp_directory_path() / ("lfdem_ana_err_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  std::string err;
  CHECK(run_cli(analyze_main, {"analyze", (dir / "missing.h5").string()}, nullptr, &err) != 0);
  CHECK(err.find("missing.h5: no such file") != std::string::npos);
  // a text file is not HDF5
  { std::ofstream o((dir / "bad.h5").string()); o << "hello\n"; }
  CHECK(run_cli(analyze_main, {"analyze", (dir / "bad.h5").string()}, nullptr, &err) != 0);
  CHECK(err.find("not an HDF5 file") != std::string::npos);
  // a trajectory without the contact network
  Traj tr;
  tr.with_contacts = false;
  tr.write((dir / "nocontacts.h5").string());
  CHECK(run_cli(analyze_main, {"analyze", (dir / "nocontacts.h5").string()}, nullptr, &err) != 0);
  CHECK(err.find("/contacts") != std::string::npos);
  CHECK(run_cli(analyze_main, {"analyze"}, nullptr, &err) == 2);
  CHECK(run_cli(analyze_main, {"analyze", "x.h5", "--from-strain", "abc"}, nullptr, &err) == 2);
  fs::remove_all(dir);
}

TEST_CASE("files of the project's TrajectoryWriter: the reader and the analyses", "[analysis]") {
  const fs::path dir = fs::temp_directory_path() / ("lfdem_ana_w_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string traj = (dir / "w.h5").string();
  // 2D frame: non-sliding triangle + one sliding contact to a fourth disk, across the LE boundary
  lfdem::HostFrame f;
  f.dim = 2;
  f.N = 4;
  f.lx = 10;
  f.lz = 10;
  f.shear_disp = 3;
  f.shear_rate = 0.4;
  f.radius = {1, 1, 1, 1};
  f.species = {0, 0, 0, 0};
  f.pos = {5, 0, 9.5, 7, 0, 9.5, 6 - 3, 0, 9.5 + 1.732 - 10, 9, 0, 9.5};
  f.vel.assign(12, 0.0);
  f.omega.assign(12, 0.0);
  for (int i = 0; i < 4; ++i) { f.vel[3 * i] = 0.4 * f.pos[3 * i + 2]; f.omega[3 * i + 1] = 0.2; }
  f.c_p0 = {0, 1, 0, 1};
  f.c_p1 = {1, 2, 2, 3};
  f.c_state = {2, 2, 2, 3};
  f.c_fn = {1, 1, 1, 1};
  f.c_ft.assign(12, 0.0);
  f.c_image = {0, 0, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0};  // p1 = 2 is seen through the top boundary
  {
    lfdem::TrajectoryWriter w;
    w.create(traj, f, "", "test", true);
    for (int t = 0; t < 3; ++t) {
      f.step = 10 * t;
      f.time = t;
      f.strain = 2.0 + t;
      f.obs.step = f.step;
      f.obs.time = f.time;
      f.obs.strain = f.strain;
      f.obs.shear_rate = 0.4;
      w.write_observables(f.obs);
      w.write_frame(f);
    }
    w.close();
  }
  TrajectoryReader rd(traj);
  REQUIRE(rd.n_frames() == 3);
  REQUIRE(rd.dim() == 2);
  auto g = rd.frame(2);
  CHECK(g.strain == Approx(4.0));
  CHECK(g.shear_rate == Approx(0.4));
  CHECK(g.shear_disp == Approx(3.0));
  CHECK(g.c_image == f.c_image);
  auto r = analyze_frame(g, AnalysisOptions{});
  CHECK(r.n_clusters == 1);
  CHECK(r.largest_cluster == 3);
  CHECK(r.n_sliding == 1);
  REQUIRE(r.Omega_nonaffine.size() == 1);
  CHECK(std::fabs(r.Omega_nonaffine[0]) < 1e-12);  // purely affine motion: no non-affine rotation
  fs::remove_all(dir);
}
