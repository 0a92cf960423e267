// Checkpoints: every named array and the scene come back bit for bit; writing is atomic
// (no temporary left behind, a failed write leaves the previous checkpoint); foreign files
// are clear errors.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstring>
#include <dirent.h>
#include <fstream>
#include <limits>

#include "src/checkpoint.hpp"
#include "src/errors.hpp"
#include "src/h5md.hpp"
#include "tests/test_io_util.hpp"

using Catch::Matchers::ContainsSubstring;

namespace {
std::string tmp_path(const std::string& name) {
  return "/tmp/lfdem_test_io_" + std::to_string((long)::getpid()) + "_" + name;
}
bool same_bits(const std::vector<double>& a, const std::vector<double>& b) {
  return a.size() == b.size() && (a.empty() || std::memcmp(a.data(), b.data(), a.size() * sizeof(double)) == 0);
}
lfdem::Checkpoint sample() {
  lfdem::Checkpoint c;
  c.state.reals["pos"] = {0.1, 1.0 / 3.0, -0.0, 1e-300, std::nextafter(1.0, 2.0)};
  c.state.reals["contact/ut"] = {std::numeric_limits<double>::quiet_NaN(), 2.5};
  c.state.reals["empty"] = {};
  c.state.ints["keys"] = {0, -1, 123456789012345LL};
  c.state.ints["100%"] = {7};
  c.scene_toml = "[system]\nN = 3\n";
  c.program_version = "lfdem-kokkos test";
  c.trajectory = "/tmp/run.h5";
  c.strain = 0.123456789;
  c.step = 4242;
  c.run_ints["data_k"] = 13;
  c.run_reals["eta_sum"] = 0.1 + 0.2;
  c.config.dim = 2;
  c.config.lx = 10;
  c.config.lz = 9;
  c.config.shear_disp = 1.25;
  c.config.strain = 0.123456789;
  c.config.pos = {1, 0, 2, 3, 0, 4, 5, 0, 6};
  c.config.radius = {1, 1.4, 1};
  c.config.species = {0, 1, 0};
  return c;
}
}  // namespace

TEST_CASE("checkpoint: round trip bit for bit", "[io][checkpoint]") {
  const std::string p = tmp_path("ck.h5");
  auto c = sample();
  lfdem::write_checkpoint(p, c);
  auto d = lfdem::read_checkpoint(p);
  CHECK(d.state.reals.size() == c.state.reals.size());
  for (auto& [k, v] : c.state.reals) {
    INFO(k);
    REQUIRE(d.state.reals.count(k));
    CHECK(same_bits(d.state.reals.at(k), v));
  }
  CHECK(d.state.ints == c.state.ints);
  CHECK(d.scene_toml == c.scene_toml);
  CHECK(d.program_version == c.program_version);
  CHECK(d.trajectory == c.trajectory);
  CHECK(d.strain == c.strain);
  CHECK(d.step == c.step);
  CHECK(d.run_ints == c.run_ints);
  CHECK(d.run_reals == c.run_reals);
  CHECK(d.config.pos == c.config.pos);
  CHECK(d.config.radius == c.config.radius);
  CHECK(d.config.species == c.config.species);
  CHECK(d.config.shear_disp == c.config.shear_disp);
  CHECK(d.config.dim == 2);
  std::remove(p.c_str());
}

TEST_CASE("checkpoint: atomic replacement, no temporary left", "[io][checkpoint]") {
  const std::string dir = tmp_path("ckdir");
  REQUIRE(std::system(("mkdir -p " + dir).c_str()) == 0);
  const std::string p = dir + "/run.ckpt.h5";
  auto c = sample();
  lfdem::write_checkpoint(p, c);
  c.step = 9999;
  lfdem::write_checkpoint(p, c);
  CHECK(lfdem::read_checkpoint(p).step == 9999);
  int files = 0;
  DIR* d = opendir(dir.c_str());
  while (auto* e = readdir(d)) if (e->d_name[0] != '.') ++files;
  closedir(d);
  CHECK(files == 1);
  // a write that fails (directory gone) throws and leaves nothing
  CHECK_THROWS_AS(lfdem::write_checkpoint(dir + "/missing/x.h5", c), lfdem::InputError);
  std::remove(p.c_str());
  ::rmdir(dir.c_str());
}

TEST_CASE("checkpoint: foreign and corrupt files", "[io][checkpoint]") {
  auto msg = [](const std::string& p) { return lfdem_test::error_of([&] { lfdem::read_checkpoint(p); }); };
  const std::string junk = tmp_path("ckjunk.h5");
  { std::ofstream o(junk); o << "garbage"; }
  CHECK_THAT(msg(junk), ContainsSubstring(junk + ": not an HDF5 file"));
  CHECK_THAT(msg(tmp_path("none.h5")), ContainsSubstring("no such checkpoint file"));
  // a trajectory is not a checkpoint
  const std::string traj = tmp_path("cktraj.h5");
  {
    lfdem::HostFrame f;
    f.dim = 2; f.N = 2; f.radius = {1, 1}; f.species = {0, 0};
    lfdem::TrajectoryWriter w;
    w.create(traj, f, "s", "v", true);
  }
  CHECK_THAT(msg(traj), ContainsSubstring(traj + ": not an lfdem checkpoint: missing group /checkpoint"));
  std::remove(junk.c_str());
  std::remove(traj.c_str());
}
