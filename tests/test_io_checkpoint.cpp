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
#include <map>
#include <sstream>

#include "src/checkpoint.hpp"
#include "src/core/errors.hpp"
#include "src/io/h5md.hpp"
#include "src/run.hpp"
#include "src/simulation.hpp"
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
  // a configuration of 3 discs, stored once, in internal order (perm: internal -> input index)
  c.state.ints["dim"] = {2};
  c.state.ints["N"] = {3};
  c.state.ints["perm"] = {2, 0, 1};
  c.state.reals["pos"] = {5, 0, 6, 1.0 / 3.0, -0.0, 2, 3, 0, std::nextafter(4.0, 5.0)};
  c.state.reals["radius"] = {1, 1, 1.4};
  c.state.ints["species"] = {0, 0, 1};
  c.state.reals["box"] = {10, 0, 9, 1.25};
  c.state.reals["clock"] = {0.123456789, 1, 1e-3, 0.5, 0, 0, -1};
  c.state.reals["odd"] = {0.1, 1e-300};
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
  // the configuration in input order, derived from the state (stored once)
  CHECK(d.format_version == 3);
  CHECK(same_bits(d.config.pos, {1.0 / 3.0, -0.0, 2, 3, 0, std::nextafter(4.0, 5.0), 5, 0, 6}));
  CHECK(d.config.radius == std::vector<double>{1, 1.4, 1});
  CHECK(d.config.species == std::vector<int>{0, 1, 0});
  CHECK(d.config.shear_disp == 1.25);
  CHECK(d.config.lx == 10);
  CHECK(d.config.strain == 0.123456789);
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

// A checkpoint of format 2 (positions also in /config; no species in the state), written by an
// earlier lfdem (tests/data/checkpoint-v2/README.md), restarts and continues bit for bit as
// that lfdem continued it.
TEST_CASE("checkpoint: a format-2 checkpoint restarts bit-identically", "[io][checkpoint]") {
  const std::string dir = std::string(LFDEM_SOURCE_DIR) + "/tests/data/checkpoint-v2";
  const std::string ck = tmp_path("v2.ckpt.h5"), out = tmp_path("v2cont.h5");
  {
    std::ifstream in(dir + "/tiny-v2.ckpt.h5", std::ios::binary);
    REQUIRE(in.good());
    std::ofstream(ck, std::ios::binary) << in.rdbuf();
  }
  std::remove(out.c_str());
  const lfdem::Checkpoint old = lfdem::read_checkpoint(ck);
  CHECK(old.format_version == 2);
  CHECK(old.has_checksum);
  REQUIRE(old.state.ints.count("species"));  // derived from /config through perm
  CHECK_NOTHROW(lfdem::validate_checkpoint(old, ck));
  // the configuration derived from the state equals the stored copy
  CHECK(lfdem::restart_configuration(old.state).pos == old.config.pos);
  CHECK(lfdem::restart_configuration(old.state).species == old.config.species);
  lfdem::RunOptions o;
  o.restart_path = ck;
  o.output_path = out;
  o.quiet = true;
  o.strain_override = 0.02;
  REQUIRE(lfdem::run(o) == 0);
  // the reference: step, strain, viscosity, shear_rate, Z, pos ... (%.17g)
  std::ifstream rf(dir + "/reference.txt");
  std::map<std::string, std::vector<double>> ref;
  for (std::string line; std::getline(rf, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    for (double v; ls >> v;) ref[key].push_back(v);
  }
  REQUIRE(ref["pos"].size() == 120);
  lfdem::TrajectoryReader r(out);
  lfdem::HostFrame f;
  r.read_frame(r.n_frames() - 1, f);
  CHECK(f.step == (long)ref["step"].at(0));
  CHECK(f.strain == ref["strain"].at(0));
  CHECK(f.pos == ref["pos"]);
  for (const char* k : {"viscosity", "shear_rate", "Z"}) {
    INFO(k);
    CHECK(r.observable(k).value.back() == ref[k].at(0));
  }
  // and the checkpoint it wrote is format 3, without the configuration copy
  const lfdem::Checkpoint now = lfdem::read_checkpoint(ck);
  CHECK(now.format_version == 3);
  CHECK(now.strain == 0.02);
  std::remove(ck.c_str());
  std::remove(out.c_str());
}
