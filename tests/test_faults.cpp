// Fault paths ("nothing lost, nothing silent"): files named twice, bad scenes, a
// checkpoint of another run, dilute boxes, corrupt checkpoints and configurations, endless
// runs, concurrent writers, a full disk. Every case is a few seconds at most.
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <fcntl.h>
#include <hdf5.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "analysis/h5_io.hpp"
#include "kernels/types.hpp"
#include "src/checkpoint.hpp"
#include "src/contention.hpp"
#include "src/core/errors.hpp"
#include "src/io/file_guard.hpp"
#include "src/io/h5md.hpp"
#include "tests/test_io_util.hpp"
#include "tests/test_paths.hpp"
#include "tests/test_run_util.hpp"
#include "src/initial_config.hpp"
#include "src/memory_estimate.hpp"
#include "src/omp_env.hpp"
#include "src/run.hpp"
#include "src/scene.hpp"
#include "src/simulation.hpp"

using Catch::Matchers::ContainsSubstring;
using lfdem::InputError;

namespace {

using lfdem_test::exists;
using lfdem_test::file_size;
using lfdem_test::read_file;
using lfdem_test::write_file;
std::string tmp_dir() { return lfdem_test::scratch_dir("faults"); }
std::string tp(const std::string& n) { return tmp_dir() + "/" + n; }
void rm(const std::string& p) { std::remove(p.c_str()); }

// 40 discs, a few hundred steps: about a second.
std::string tiny_scene(const std::string& name, double phi = 0.7, double strain = 0.004) {
  std::string p = tp(name);
  std::ofstream(p) << "[system]\ndimension = 2\nN = 40\nphi = " << phi << "\nseed = 3\n"
                   << "[control]\nmode = \"stress\"\nvalue = 10.0\n"
                   << "[contacts]\nmu = 1.0\n"
                   << "[run]\nstrain = " << strain << "\n"
                   << "[output]\ndata_every = 0.001\nframe_every = 0.002\ncheckpoint_every = 0.002\n";
  return p;
}

// a quiet run that does not replace its output
lfdem::RunOptions quiet_opts(const std::string& scene, const std::string& out) {
  return lfdem_test::quiet_run(scene, out, -1, false);
}

std::string error_of_run(const lfdem::RunOptions& o) {
  return lfdem_test::error_of([&] { lfdem::run(o); });
}

template <class F>
std::string error_of(F f) {
  return lfdem_test::error_of<std::exception>(f);
}

#ifdef LFDEM_BINARY
// the binary on one thread (tests/test_run_util.hpp)
using lfdem_test::Child;
using lfdem_test::finish;
using lfdem_test::read_until;
Child spawn(const std::vector<std::string>& args) { return lfdem_test::spawn(args, "1"); }
int run_binary(const std::vector<std::string>& args, std::string& err) { return lfdem_test::run_binary(args, err, "1"); }
#endif

}  // namespace

// ---------------------------------------------------------------------------------------------
TEST_CASE("faults: -o and --checkpoint naming one file are refused (real paths)", "[faults]") {
  const std::string scene = tiny_scene("same.toml");
  const std::string out = tp("same.h5");
  rm(out);
  ::mkdir(tp("sub").c_str(), 0755);
  // neither exists yet; spelled differently
  auto o = quiet_opts(scene, out);
  o.checkpoint_path = tp("sub/../same.h5");
  std::string e = error_of_run(o);
  CHECK_THAT(e, ContainsSubstring("name the same file"));
  CHECK_FALSE(exists(out));
  // through a symbolic link to the directory
  const std::string link = tp("link");
  rm(link);
  REQUIRE(::symlink(tmp_dir().c_str(), link.c_str()) == 0);
  o.checkpoint_path = link + "/same.h5";
  CHECK_THAT(error_of_run(o), ContainsSubstring("name the same file"));
  // the scene itself as output (with --force) is refused as well
  auto o2 = quiet_opts(scene, tp("sub/../same.toml"));
  o2.force = true;
  CHECK_THAT(error_of_run(o2), ContainsSubstring("is the run's input"));
  CHECK(file_size(scene) > 0);
  CHECK(lfdem::same_file(tp("same.toml"), link + "/same.toml"));
  CHECK_FALSE(lfdem::same_file(tp("same.toml"), tp("other.toml")));
  rm(link);
}

TEST_CASE("faults: a directory or an empty file as the scene is refused", "[faults]") {
  CHECK_THAT(error_of([] { lfdem::load_scene_file(tmp_dir()); }), ContainsSubstring("is a directory"));
  const std::string empty = tp("empty.toml"), blank = tp("blank.toml");
  std::ofstream(empty).close();
  std::ofstream(blank) << "\n  \n\t\n";
  CHECK_THAT(error_of([&] { lfdem::load_scene_file(empty); }), ContainsSubstring("empty scene file"));
  CHECK_THAT(error_of([&] { lfdem::load_scene_file(blank); }), ContainsSubstring("empty scene file"));
  // the run refuses them before writing anything
  auto o = quiet_opts(empty, tp("empty.h5"));
  rm(tp("empty.h5"));
  CHECK_THAT(error_of_run(o), ContainsSubstring("empty scene file"));
  CHECK_FALSE(exists(tp("empty.h5")));
  // an init_file that is a directory
  const std::string sc = tp("initdir.toml");
  std::ofstream(sc) << "[system]\ninit_file = \"" << tmp_dir() << "\"\n";
  std::string e = error_of([&] { lfdem::load_scene_file(sc); });
  CHECK_THAT(e, ContainsSubstring(sc + ":2:"));
  CHECK_THAT(e, ContainsSubstring("is a directory"));
}

TEST_CASE("faults: problems found at start, with file:line", "[faults]") {
  // --checkpoint into a missing directory: refused before anything is written
  const std::string scene = tiny_scene("start.toml");
  const std::string out = tp("start.h5");
  rm(out);
  auto o = quiet_opts(scene, out);
  o.checkpoint_path = tp("no/such/dir/x.ckpt.h5");
  std::string e = error_of_run(o);
  CHECK_THAT(e, ContainsSubstring("--checkpoint"));
  CHECK_THAT(e, ContainsSubstring("does not exist"));
  CHECK_FALSE(exists(out));
  auto o2 = quiet_opts(scene, tp("no/such/dir/out.h5"));
  CHECK_THAT(error_of_run(o2), ContainsSubstring("does not exist"));
  // phi above the generator's limit, and t_t > 0 with lubrication: the scene says where
  e = error_of([] { lfdem::parse_scene("[system]\ndimension = 2\nphi = 0.9\n", "p.toml"); });
  CHECK_THAT(e, ContainsSubstring("p.toml:3:"));
  CHECK_THAT(e, ContainsSubstring("[system].phi = 0.9 is above what the generator can pack"));
  e = error_of([] { lfdem::parse_scene("[system]\ndimension = 3\nphi = 0.7\n", "p.toml"); });
  CHECK_THAT(e, ContainsSubstring("max 0.64"));
  e = error_of([] { lfdem::parse_scene("[contacts]\n\nrelaxation_time_tan = 1e-3\n", "t.toml"); });
  CHECK_THAT(e, ContainsSubstring("t.toml:3:"));
  CHECK_THAT(e, ContainsSubstring("[contacts].relaxation_time_tan"));
  CHECK_NOTHROW(lfdem::parse_scene(
      "[hydrodynamics]\nlubrication = \"none\"\n[contacts]\nrelaxation_time_tan = 1e-3\n", "ok.toml"));
}

TEST_CASE("faults: a truncated trajectory says that it is truncated", "[faults]") {
  const std::string scene = tiny_scene("trunc.toml");
  const std::string out = tp("trunc.h5"), cut = tp("trunc_cut.h5");
  rm(out);
  rm(lfdem::default_checkpoint_for_output(out));
  REQUIRE(lfdem::run(quiet_opts(scene, out)) == 0);
  lfdem_test::copy_prefix(out, cut, 2);
  std::string e = error_of([&] { lfdem::TrajectoryReader r(cut); });
  CHECK_THAT(e, ContainsSubstring("truncated: the file holds"));
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("faults: a checkpoint does not continue into another run's trajectory", "[faults]") {
  const std::string sa = tiny_scene("ida.toml", 0.70), sb = tiny_scene("idb.toml", 0.60);
  const std::string A = tp("ida.h5"), B = tp("idb.h5"), A2 = tp("ida2.h5");
  for (auto f : {A, B, A2}) { rm(f); rm(lfdem::default_checkpoint_for_output(f)); }
  REQUIRE(lfdem::run(quiet_opts(sa, A)) == 0);
  REQUIRE(lfdem::run(quiet_opts(sb, B)) == 0);
  REQUIRE(lfdem::run(quiet_opts(sa, A2)) == 0);  // same scene, another run
  const std::string ckA = lfdem::default_checkpoint_for_output(A);
  const lfdem::Checkpoint ck = lfdem::read_checkpoint(ckA);
  CHECK(ck.run_id.size() == 16);
  CHECK(ck.scene_hash.size() == 16);
  CHECK(ck.has_checksum);
  {
    lfdem::TrajectoryReader ra(A), rb(B), ra2(A2);
    CHECK(ra.run_id() == ck.run_id);
    CHECK(ra.scene_hash() == ck.scene_hash);
    CHECK(rb.run_id() != ck.run_id);
    CHECK(ra2.run_id() != ck.run_id);
    CHECK(ra2.scene_hash() == ck.scene_hash);
  }
  const int framesB = lfdem::TrajectoryReader(B).n_frames();
  lfdem::RunOptions r = lfdem_test::quiet_restart(ckA, 0.006);
  r.output_path = B;
  std::string e = error_of_run(r);
  CHECK_THAT(e, ContainsSubstring(B + " is not the trajectory of the run in the checkpoint " + ckA));
  CHECK_THAT(e, ContainsSubstring("belongs to run"));
  CHECK(lfdem::TrajectoryReader(B).n_frames() == framesB);  // untouched
  r.output_path = A2;
  CHECK_THAT(error_of_run(r), ContainsSubstring("belongs to run"));
  // the run's own trajectory with a frame missing (another run cut it): refused too
  {
    long long keep;
    int dim, n;
    {
      lfdem::TrajectoryReader ra(A);
      REQUIRE(ra.n_frames() >= 3);
      keep = ra.frame_steps()[1];
      dim = ra.dim();
      n = ra.n();
    }
    lfdem::TrajectoryWriter w;
    w.append(A, dim, n, keep);  // keeps 2 frames
  }
  r.output_path = A;
  e = error_of_run(r);
  CHECK_THAT(e, ContainsSubstring("holds 2 frames"));
  CHECK_THAT(e, ContainsSubstring("the checkpoint expects"));
  // a new file is fine: the continued run starts it
  r.output_path = tp("ida_cont.h5");
  rm(r.output_path);
  CHECK(lfdem::run(r) == 0);
  CHECK(lfdem::TrajectoryReader(r.output_path).run_id() == ck.run_id);
}

// ---------------------------------------------------------------------------------------------
namespace {
// Rewrite a trajectory's run identity attributes as another lfdem version would have written them.
void set_traj_identity(const std::string& path, const std::string& hash, const std::string& scene) {
  hid_t f = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  REQUIRE(f >= 0);
  hid_t g = H5Gopen2(f, "parameters", H5P_DEFAULT);
  REQUIRE(g >= 0);
  for (const char* a : {"scene_hash", "scene_toml"})
    if (H5Aexists(g, a) > 0) H5Adelete(g, a);
  lfdem::h5::write_string_attr(g, "scene_hash", hash);
  lfdem::h5::write_string_attr(g, "scene_toml", scene);
  H5Gclose(g);
  H5Fclose(f);
}
// The scene text without the lines of one key (as a binary that did not know the key wrote it).
std::string without_key(const std::string& text, const std::string& key) {
  std::istringstream in(text);
  std::string line, out;
  while (std::getline(in, line))
    if (line.rfind(key + " =", 0) != 0) out += line + "\n";
  return out;
}
}  // namespace

TEST_CASE("faults: a run written by an older lfdem continues across several restarts", "[faults]") {
  // An older binary wrote the trajectory and the checkpoint with its own scene words (no
  // serial_below key) and its own scene hash. Each restart by this binary must keep that
  // hash, so that the next restart still recognises the trajectory (session 12: a restarted
  // run hashed the scene again and its next restart was refused).
  const std::string sc = tiny_scene("old.toml");
  const std::string A = tp("old.h5"), ckA = lfdem::default_checkpoint_for_output(A);
  rm(A);
  rm(ckA);
  REQUIRE(lfdem::run(quiet_opts(sc, A)) == 0);
  lfdem::Checkpoint ck = lfdem::read_checkpoint(ckA);
  const std::string old_scene = without_key(ck.scene_toml, "serial_below");
  REQUIRE(old_scene.size() < ck.scene_toml.size());
  const std::string old_hash = "0123456789abcdef";
  REQUIRE(ck.scene_hash != old_hash);
  ck.scene_toml = old_scene;
  ck.scene_hash = old_hash;
  lfdem::write_checkpoint(ckA, ck);
  set_traj_identity(A, old_hash, old_scene);
  const int frames0 = lfdem::TrajectoryReader(A).n_frames();
  // two restarts in a row, each appending
  REQUIRE(lfdem::run(lfdem_test::quiet_restart(ckA, 0.006)) == 0);
  CHECK(lfdem::read_checkpoint(ckA).scene_hash == old_hash);
  REQUIRE(lfdem::run(lfdem_test::quiet_restart(ckA, 0.008)) == 0);
  CHECK(lfdem::read_checkpoint(ckA).scene_hash == old_hash);
  {
    lfdem::TrajectoryReader r(A);
    CHECK(r.n_frames() > frames0);
    CHECK(r.frame_strains().back() == Catch::Approx(0.008).margin(1e-3));
    CHECK(r.scene_hash() == old_hash);
  }
  // a trajectory whose hash an older restart rewrote, the scene being the same: appended, noted
  ck = lfdem::read_checkpoint(ckA);
  set_traj_identity(A, "fedcba9876543210", ck.scene_toml);
  REQUIRE(lfdem::run(lfdem_test::quiet_restart(ckA, 0.010)) == 0);
  // the same run id with a scene that really differs: refused, the trajectory untouched
  ck = lfdem::read_checkpoint(ckA);
  std::string other = ck.scene_toml;
  const size_t at = other.find("phi = 0.7");
  REQUIRE(at != std::string::npos);
  other.replace(at, 9, "phi = 0.65");
  set_traj_identity(A, "fedcba9876543210", other);
  const int frames1 = lfdem::TrajectoryReader(A).n_frames();
  const std::string e = error_of_run(lfdem_test::quiet_restart(ckA, 0.012));
  CHECK_THAT(e, ContainsSubstring("their scenes differ"));
  CHECK(lfdem::TrajectoryReader(A).n_frames() == frames1);
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("faults: a very dilute 3D scene neither overflows nor allocates the world", "[faults]") {
  auto t0 = std::chrono::steady_clock::now();
  lfdem::InitialConfig c = lfdem::generate_bidisperse(3, 100, 1.4, 0.5, 1e-9, 1);
  CHECK(c.n() == 100);
  CHECK(c.lx > 1e3);
  lfdem::SimParams p;
  p.dim = 3;
  p.N = 100;
  p.phi = 1e-9;
  p.backend = "serial";
  lfdem::Simulation sim(p, c);
  sim.step();
  CHECK(sim.strain() > 0);
  double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  CHECK(s < 20);
}

TEST_CASE("faults: Box wrap and min_image stay bounded for far and non-finite values", "[faults]") {
  lfdem::Box b;
  b.lx = 10;
  b.ly = 10;
  b.lz = 10;
  b.shear_disp = 3;
  b.twod = false;
  double x = 1e300, y = 5, z = 5;
  b.wrap(x, y, z);  // must return (x - lx == x for 1e300)
  double x2 = 1e7 + 0.5, y2 = -1e7 - 0.25, z2 = 1e5 + 0.5;
  b.wrap(x2, y2, z2);
  CHECK((x2 >= 0 && x2 < 10));
  CHECK((y2 >= 0 && y2 < 10));
  CHECK((z2 >= 0 && z2 < 10));
  double xn = std::numeric_limits<double>::quiet_NaN(), yn = 1, zn = std::numeric_limits<double>::infinity();
  b.wrap(xn, yn, zn);
  double dx = 1e300, dy = -1e300, dz = 1;
  int nx, ny, nz;
  b.min_image(dx, dy, dz, nx, ny, nz);
  double ex = 123456.7, ey = 0, ez = 0;
  b.min_image(ex, ey, ez, nx, ny, nz);
  CHECK(std::fabs(ex) <= 5.0 + 1e-6);
  // a normal case is unchanged: one box length
  double fx = 7, fy = 0, fz = 0;
  b.min_image(fx, fy, fz, nx, ny, nz);
  CHECK(fx == -3.0);
  CHECK(nx == -1);
}

// ---------------------------------------------------------------------------------------------
namespace {
// Byte offset in the file of dataset `ds` (contiguous layout), -1 if unknown.
long long dataset_offset(const std::string& file, const std::string& ds) {
  hid_t f = H5Fopen(file.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (f < 0) return -1;
  hid_t d = H5Dopen2(f, ds.c_str(), H5P_DEFAULT);
  haddr_t a = d >= 0 ? H5Dget_offset(d) : HADDR_UNDEF;
  if (d >= 0) H5Dclose(d);
  H5Fclose(f);
  return a == HADDR_UNDEF ? -1 : (long long)a;
}
void poke(const std::string& file, long long off, const void* bytes, size_t n) {
  std::fstream io(file, std::ios::in | std::ios::out | std::ios::binary);
  io.seekp(off);
  io.write(static_cast<const char*>(bytes), (std::streamsize)n);
}
}  // namespace

TEST_CASE("faults: checkpoints are checksummed and validated", "[faults]") {
  const std::string scene = tiny_scene("ck.toml");
  const std::string out = tp("ck.h5"), ckp = lfdem::default_checkpoint_for_output(out);
  rm(out);
  rm(ckp);
  REQUIRE(lfdem::run(quiet_opts(scene, out)) == 0);
  const lfdem::Checkpoint good = lfdem::read_checkpoint(ckp);
  REQUIRE(good.has_checksum);
  CHECK_NOTHROW(lfdem::validate_checkpoint(good, ckp));
  const std::string orig = read_file(ckp);

  // one flipped bit in a payload dataset
  const long long off = dataset_offset(ckp, "/state/reals/pos");
  REQUIRE(off > 0);
  {
    std::string s = orig;
    s[(size_t)off + 13] ^= 0x10;
    write_file(tp("flip.h5"), s);
    std::string e = error_of([&] { lfdem::read_checkpoint(tp("flip.h5")); });
    CHECK_THAT(e, ContainsSubstring("checksum does not match"));
  }
  // 8 bytes overwritten at offsets across the whole file: an error or the same contents,
  // never a crash, a hang or a silently different state
  {
    const double nan = std::numeric_limits<double>::quiet_NaN();
    int errors = 0, same = 0;
    for (size_t o = 0; o + 8 < orig.size(); o += std::max<size_t>(8, orig.size() / 97)) {
      std::string s = orig;
      std::memcpy(&s[o], &nan, 8);
      write_file(tp("poke.h5"), s);
      try {
        lfdem::Checkpoint c = lfdem::read_checkpoint(tp("poke.h5"));
        INFO("offset " << o);
        CHECK(lfdem::checkpoint_digest(c) == lfdem::checkpoint_digest(good));
        ++same;
      } catch (const InputError&) {
        ++errors;
      }
    }
    CHECK(errors > 10);
    CHECK(same + errors > 90);
  }
  // written from a bad state (valid checksum): the values are checked
  auto bad_with = [&](auto edit) {
    lfdem::Checkpoint c = good;
    edit(c);
    lfdem::write_checkpoint(tp("bad.ckpt.h5"), c);
    return error_of([&] {
      lfdem::Checkpoint r = lfdem::read_checkpoint(tp("bad.ckpt.h5"));
      lfdem::validate_checkpoint(r, tp("bad.ckpt.h5"));
    });
  };
  CHECK_THAT(bad_with([](lfdem::Checkpoint& c) { c.state.reals["pos"][4] = std::nan(""); }),
             ContainsSubstring("/state/reals/pos[4]"));
  CHECK_THAT(bad_with([](lfdem::Checkpoint& c) { c.state.reals["pos"][2] = 1e6; }),
             ContainsSubstring("outside the box"));
  CHECK_THAT(bad_with([](lfdem::Checkpoint& c) { c.state.reals["box"][2] = -3; }),
             ContainsSubstring("/state") && ContainsSubstring("lz = -3"));
  CHECK_THAT(bad_with([](lfdem::Checkpoint& c) { c.state.reals["radius"][1] = 0; }), ContainsSubstring("radius"));
  CHECK_THAT(bad_with([](lfdem::Checkpoint& c) {
               c.state.ints["contact_pairs"] = {0, 999};
               c.state.ints["contact_state"] = {1};
             }),
             ContainsSubstring("contact_pairs"));
  CHECK_THAT(bad_with([](lfdem::Checkpoint& c) { c.state.ints["perm"][0] = c.state.ints["perm"][1]; }),
             ContainsSubstring("perm"));
  // without a checksum (an older checkpoint): read, marked, and the run warns
  {
    write_file(tp("old.ckpt.h5"), orig);
    hid_t f = H5Fopen(tp("old.ckpt.h5").c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
    REQUIRE(f >= 0);
    hid_t g = H5Gopen2(f, "/checkpoint", H5P_DEFAULT);
    REQUIRE(H5Adelete(g, "checksum") >= 0);
    H5Gclose(g);
    H5Fclose(f);
    poke(tp("old.ckpt.h5"), 0, "        ", 8);  // and no whole-file checksum block (older format)
    lfdem::Checkpoint c = lfdem::read_checkpoint(tp("old.ckpt.h5"));
    CHECK_FALSE(c.has_checksum);
  }
}

TEST_CASE("faults: init_file configurations are validated", "[faults]") {
  const std::string far = tp("far.dat");
  std::ofstream(far) << "# np1 np2 vf lx ly lz vf1 vf2 disp\n# 2 0 0.1 10 0 10 0.1 0 0\n"
                        "1 0 1 1\n3 0 1e300 1\n";
  auto t0 = std::chrono::steady_clock::now();
  CHECK_THAT(error_of([&] { lfdem::read_lfdem_config(far); }), ContainsSubstring("far outside the box"));
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 2);
  lfdem::InitialConfig c;
  c.dim = 2;
  c.lx = c.lz = 10;
  c.pos = {1, 0, 1, 3, 0, 3};
  c.radius = {1, 1};
  c.species = {0, 0};
  CHECK_NOTHROW(lfdem::validate_config(c, "c"));
  auto bad = [&](auto edit) {
    lfdem::InitialConfig k = c;
    edit(k);
    return error_of([&] { lfdem::validate_config(k, "cfg"); });
  };
  CHECK_THAT(bad([](lfdem::InitialConfig& k) { k.pos[2] = std::nan(""); }), ContainsSubstring("not finite"));
  CHECK_THAT(bad([](lfdem::InitialConfig& k) { k.lz = -1; }), ContainsSubstring("box length lz"));
  CHECK_THAT(bad([](lfdem::InitialConfig& k) { k.radius[0] = -1; }), ContainsSubstring("radius"));
  CHECK_THAT(bad([](lfdem::InitialConfig& k) { k.species[1] = 7; }), ContainsSubstring("species"));
  CHECK_THAT(bad([](lfdem::InitialConfig& k) { k.pos.pop_back(); }), ContainsSubstring("position values"));
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("faults: dt = 0 and a strain that cannot move stop with a diagnosis", "[faults]") {
  lfdem::InitialConfig c = lfdem::generate_bidisperse(2, 40, 1.4, 0.5, 0.7, 3);
  lfdem::SimParams p;
  p.N = 40;
  p.phi = 0.7;
  p.mu = 1;
  p.backend = "serial";
  p.control_value = 1e200;
  std::string e;
  {
    lfdem::Simulation sim(p, c);
    const double s0 = sim.strain();
    for (int k = 0; k < 20 && e.empty(); ++k) {
      try {
        sim.step();
      } catch (const lfdem::DivergenceError& x) {
        e = x.what();
      }
    }
    CHECK(sim.strain() == s0);  // the last good state kept
  }
  INFO(e);
  CHECK_THAT(e, ContainsSubstring("dt = 0"));
  CHECK_THAT(e, ContainsSubstring("largest non-affine velocity is inf"));
  CHECK_THAT(e, ContainsSubstring("sigma/sigma0 = 1e+200 too large?"));
  // through run(): exit status 3 and a checkpoint of the last good state
  const std::string sc = tp("huge.toml"), out = tp("huge.h5");
  std::ofstream(sc) << "[system]\nN = 40\nphi = 0.7\nseed = 3\n[control]\nvalue = 1e200\n"
                       "[contacts]\nmu = 1.0\n[run]\nstrain = 0.01\n";
  rm(out);
  rm(lfdem::default_checkpoint_for_output(out));
  CHECK(lfdem::run(quiet_opts(sc, out)) == lfdem::kRunDiverged);
  CHECK(exists(lfdem::default_checkpoint_for_output(out)));
  // a strain that moves by ~1e-100 per step would never reach the end: stopped as well
  const std::string sc2 = tp("crawl.toml"), out2 = tp("crawl.h5");
  std::ofstream(sc2) << "[system]\nN = 40\nphi = 0.7\nseed = 3\n[control]\nmode = \"rate\"\n"
                        "value = 1e-100\n[contacts]\nmu = 1.0\n[run]\nstrain = 0.01\nbackend = \"serial\"\n";
  rm(out2);
  rm(lfdem::default_checkpoint_for_output(out2));
  auto t0 = std::chrono::steady_clock::now();
  CHECK(lfdem::run(quiet_opts(sc2, out2)) == lfdem::kRunDiverged);
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 30);
  CHECK(exists(lfdem::default_checkpoint_for_output(out2)));
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("faults: file locks exclude a second writer and name the holder", "[faults]") {
  const std::string f = tp("locked.h5");
  lfdem::FileLock a;
  a.acquire(f, "-o");
  CHECK(exists(f + ".lock"));
  lfdem::FileLock b;
  std::string e = error_of([&] { b.acquire(f, "-o"); });
  CHECK_THAT(e, ContainsSubstring("is being written by process " + std::to_string((long)::getpid())));
  a.release();
  CHECK_FALSE(exists(f + ".lock"));
  CHECK_NOTHROW(b.acquire(f, "-o"));
  // a run refuses a locked output before touching it, even with --force
  const std::string scene = tiny_scene("lock.toml");
  std::ofstream(f) << "precious";
  auto o = quiet_opts(scene, f);
  o.force = true;
  CHECK_THAT(error_of_run(o), ContainsSubstring("is being written by process"));
  CHECK(read_file(f) == "precious");
  b.release();
}

TEST_CASE("faults: a scene that cannot fit in memory is refused with the figures", "[faults]") {
  lfdem::SimParams small;
  small.N = 2000;
  const double e2 = lfdem::estimated_run_bytes(small);
  CHECK(e2 > 20e6);
  CHECK(e2 < 200e6);
  lfdem::SimParams big = small;
  big.N = 20000;
  // measured peak resident sizes: 27 MB (2D N = 2000), 87 MB (2D N = 20000)
  CHECK(lfdem::estimated_run_bytes(big) > 60e6);
  CHECK(lfdem::estimated_run_bytes(big) < 200e6);
  const long long avail = lfdem::available_memory_bytes();
  REQUIRE(avail > 0);
  const std::string sc = tp("huge_n.toml");
  std::ofstream(sc) << "[system]\ndimension = 3\nN = 100000000\nphi = 0.5\n";
  auto t0 = std::chrono::steady_clock::now();
  std::string e = error_of_run(quiet_opts(sc, tp("huge_n.h5")));
  CHECK_THAT(e, ContainsSubstring(sc + ": the scene needs about"));
  CHECK_THAT(e, ContainsSubstring("GiB of memory"));
  CHECK_THAT(e, ContainsSubstring("are available"));
  CHECK(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() < 5);
  CHECK_FALSE(exists(tp("huge_n.h5")));
}

#ifdef LFDEM_BINARY
namespace {
// `env -i PATH=/usr/bin:/bin VARS lfdem ARGS` (a shell without OMP_* variables); stdout and
// stderr together.
std::string run_clean_env(const std::string& vars, const std::string& args, int& rc) {
  std::string cmd = "env -i PATH=/usr/bin:/bin " + vars + " " + lfdem_test::lfdem_binary() + " " + args + " 2>&1";
  FILE* p = ::popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  size_t n;
  while (p && (n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
  int st = p ? ::pclose(p) : -1;
  rc = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return out;
}
}  // namespace

TEST_CASE("faults: OpenMP defaults reach libgomp (re-exec) and silence Kokkos' binding warning", "[faults]") {
  const std::string sc = tiny_scene("omp.toml", 0.7, 0.001);
  const std::string args = "run " + sc + " -o " + tp("omp.h5") + " --force -q";
  int rc = -1;
  std::string out = run_clean_env("", args, rc);
  CHECK(rc == 0);
  CHECK_THAT(out, !ContainsSubstring("OMP_PROC_BIND environment variable not set"));
  // libgomp's view after the re-exec: passive waiting, i.e. a spin count of 0 (forced here:
  // by default only on an oversubscribed machine)
  out = run_clean_env("OMP_DISPLAY_ENV=verbose LFDEM_OMP_ENV=passive", args, rc);
  CHECK(rc == 0);
  CHECK_THAT(out, ContainsSubstring("GOMP_SPINCOUNT = '0'"));
  CHECK(lfdem::omp_oversubscribed(1.0, 2, 2));   // one competing process on 2 cores
  CHECK(lfdem::omp_oversubscribed(0.2, 4, 2));   // more threads than cores
  CHECK_FALSE(lfdem::omp_oversubscribed(0.1, 2, 2));  // an idle machine
  CHECK_FALSE(lfdem::omp_oversubscribed(3.0, 4, 16));
  // no thread count chosen: the free cores, at least one
  CHECK(lfdem::omp_free_core_threads(0.0, 2) == 2);
  CHECK(lfdem::omp_free_core_threads(0.4, 2) == 2);
  CHECK(lfdem::omp_free_core_threads(1.0, 2) == 1);
  CHECK(lfdem::omp_free_core_threads(5.0, 2) == 1);
  CHECK(lfdem::omp_free_core_threads(3.0, 16) == 13);
  CHECK(lfdem::omp_free_core_threads(-1.0, 4) == 4);
  // the user's own choice is kept, and LFDEM_OMP_ENV=0 turns the defaults off
  out = run_clean_env("OMP_DISPLAY_ENV=verbose OMP_WAIT_POLICY=active", args, rc);
  CHECK_THAT(out, !ContainsSubstring("GOMP_SPINCOUNT = '0'"));
  CHECK_THAT(out, ContainsSubstring("OMP_WAIT_POLICY = 'ACTIVE'"));
  out = run_clean_env("OMP_DISPLAY_ENV=verbose LFDEM_OMP_ENV=0", args, rc);
  CHECK_THAT(out, !ContainsSubstring("GOMP_SPINCOUNT = '0'"));
  // beside a competing CPU-bound process, without a thread count: fewer threads than cores
  // (libgomp's view after the re-exec); a count the user chose is kept
  const long cpus = ::sysconf(_SC_NPROCESSORS_ONLN);
  if (cpus >= 2) {
    const pid_t hog = ::fork();
    if (hog == 0) {
      for (volatile unsigned long k = 0;; ++k) {
      }
    }
    REQUIRE(hog > 0);
    ::usleep(200000);
    out = run_clean_env("OMP_DISPLAY_ENV=verbose", args, rc);
    // (not quiet, N >= serial_below: the log says how the run steps)
    const std::string busy_run = run_clean_env("", "run " + sc + " -o " + tp("omp_busy.h5") +
                                                      " --force --set run.serial_below=0", rc);
    const std::string chosen = run_clean_env("OMP_DISPLAY_ENV=verbose OMP_NUM_THREADS=" + std::to_string(cpus), args, rc);
    ::kill(hog, SIGKILL);
    ::waitpid(hog, nullptr, 0);
    auto nthreads = [](const std::string& text) {
      const auto k = text.rfind("OMP_NUM_THREADS = '");  // the re-executed start's (printed last)
      return k == std::string::npos ? -1 : std::atoi(text.c_str() + k + 19);
    };
    INFO(out);
    if (cpus == 2) {
      // `lfdem run` left with one free core keeps its threads and steps on one (Serial), so
      // that [run] adapt_threads can go on to both once the core is free (src/omp_env.hpp)
      CHECK(nthreads(out) == cpus);
      CHECK_THAT(busy_run, ContainsSubstring("(Serial, 1 host thread; one thread given the load at start: "
                                             "instead of OpenMP on 2 threads, on which it goes on once the cores "
                                             "are free ([run] adapt_threads))"));
      CHECK_THAT(busy_run, ContainsSubstring("threads: 1 of 2 cores: "));  // the hog, and under ctest -j2 others
    } else {
      CHECK(nthreads(out) >= 1);
      CHECK(nthreads(out) < cpus);
    }
    CHECK(nthreads(chosen) == cpus);
  }
}

TEST_CASE("faults: a run steps on one thread while other processes hold the cores ([run] adapt_threads)", "[faults]") {
  if (lfdem::usable_cpus() < 2) SKIP("one CPU: two threads are always oversubscribed here");
  const std::string sc = tiny_scene("adapt.toml", 0.7, 0.05);
  const std::string args = "run " + sc + " -o " + tp("adapt.h5") + " --force --progress-lines --set run.serial_below=0";
  int rc = -1;
  // the load the decision sees, one sample per step (LFDEM_TEST_OTHER_CORES, src/run.cpp: the
  // counters of fair sharing on 2 cores): idle, then one other CPU-bound process for 12 samples,
  // then idle again. With a chosen thread count only "always" adapts
  const std::string load = "LFDEM_TEST_OTHER_CORES=0*6,1*12,0 OMP_NUM_THREADS=2";
  std::string out = run_clean_env(load, args + " --set run.adapt_threads=always", rc);
  INFO(out);
  CHECK(rc == 0);
  CHECK_THAT(out, ContainsSubstring("threads: onto one while other processes hold the cores ([run] adapt_threads)"));
  // a window of 5 intervals: 3 busy ones (step 9), the threads then getting 1.6 cores in all;
  // back after 0.5 s on one thread once 4 of 5 intervals had the other core idle (step 22)
  CHECK_THAT(out, ContainsSubstring("(step 9): other processes hold the cores (the 2 threads got 0.8 of a core each)"));
  CHECK_THAT(out, ContainsSubstring("stepping on one thread (Serial) ([run] adapt_threads)"));
  CHECK_THAT(out, ContainsSubstring("(step 22): the cores are free again: stepping on 2 threads (OpenMP)"));
  CHECK_THAT(out, ContainsSubstring("threads ([run] adapt_threads): 13 of "));
  CHECK_THAT(out, ContainsSubstring("steps on one thread (other processes held the cores), 2 switches"));
  // the trajectory is whole: every data row, strain increasing
  {
    const auto st = lfdem::TrajectoryReader(tp("adapt.h5")).observable("strain").value;
    REQUIRE(st.size() == 51);
    for (size_t k = 1; k < st.size(); ++k) CHECK(st[k] > st[k - 1]);
  }
  // "auto" with a chosen count, and "off": the threads of the start throughout
  out = run_clean_env(load, args, rc);
  CHECK(rc == 0);
  CHECK_THAT(out, !ContainsSubstring("stepping on one thread"));
  // ... which says once what it sees and how to follow it
  CHECK_THAT(out, ContainsSubstring("(step 9): other processes hold the cores (the 2 threads got 0.8 of a core each); "
                                    "with the thread count given, the run keeps its threads ([run] adapt_threads = "
                                    "\"always\" would step on one thread meanwhile, as without a count)"));
  out = run_clean_env("LFDEM_TEST_OTHER_CORES=1", args + " --set run.adapt_threads=off", rc);
  CHECK(rc == 0);
  CHECK_THAT(out, !ContainsSubstring("stepping on one thread"));
  CHECK_THAT(out, !ContainsSubstring("adapt_threads)"));
}

TEST_CASE("faults: a second --force run does not destroy a live run's output", "[faults]") {
  const std::string scene = tiny_scene("live.toml", 0.7, 0.05);
  const std::string out = tp("live.h5");
  rm(out);
  rm(lfdem::default_checkpoint_for_output(out));
  Child c = spawn({"run", scene, "-o", out, "--progress-lines"});
  std::string text;
  REQUIRE(read_until(c.err_fd, "%)  ETA", text));
  const long long size = file_size(out);
  CHECK(size > 0);
  std::string err;
  CHECK(run_binary({"run", scene, "-o", out, "--force"}, err) == 2);
  CHECK_THAT(err, ContainsSubstring("is being written by process " + std::to_string((long)c.pid)));
  CHECK(file_size(out) >= size);
  ::kill(c.pid, SIGINT);
  int rc = finish(c, text);
  CHECK((rc == 130 || rc == 0));
  lfdem::TrajectoryReader r(out);
  CHECK(r.n_frames() >= 1);
  CHECK_FALSE(exists(out + ".lock"));
}

TEST_CASE("faults: a full disk stops the run cleanly; every complete frame stays readable", "[faults]") {
  const std::string mnt = tp("tmpfs");
  ::mkdir(mnt.c_str(), 0755);
  // 100 discs, 61 frames: about 1.1 MB of output
  const std::string scene = tp("disk.toml");
  std::ofstream(scene) << "[system]\ndimension = 2\nN = 100\nphi = 0.7\nseed = 5\n"
                          "[control]\nvalue = 10.0\n[contacts]\nmu = 1.0\n[run]\nstrain = 0.03\n"
                          "[output]\ndata_every = 0.0005\nframe_every = 0.0005\ncheckpoint_every = 0.005\n";
  // tmpfs sizes between the file with its first frame and the whole output, from a reference
  // run on the normal disk (the layout grows with every observable added)
  long long s0 = 0, s1 = 0;
  {
    std::string err;
    const std::string r0 = tp("disk_ref0.h5"), r1 = tp("disk_ref1.h5");
    for (const auto& f : {r0, r1}) { rm(f); rm(lfdem::default_checkpoint_for_output(f)); }
    REQUIRE(run_binary({"run", scene, "-o", r0, "--strain", "0"}, err) == 0);
    REQUIRE(run_binary({"run", scene, "-o", r1}, err) == 0);
    s0 = file_size(r0) + file_size(lfdem::default_checkpoint_for_output(r0));
    s1 = file_size(r1) + file_size(lfdem::default_checkpoint_for_output(r1));
    REQUIRE(s1 > s0);
  }
  auto size_at = [&](double f) { return std::to_string((long long)((double)s0 + f * (double)(s1 - s0)) / 1024 + 1) + "k"; };
  struct Case { std::string size; bool space_check; };
  // with the free-space check (the run stops before a frame that does not fit) and without it
  // (HDF5 itself runs into the full disk: in a frame, in a checkpoint, in the file's creation)
  const Case cases[] = {{size_at(0.2), true},  {size_at(0.5), true},  {size_at(0.8), true},
                        {size_at(0.15), false}, {size_at(0.4), false}, {size_at(0.6), false},
                        {size_at(0.85), false}};
  int stopped = 0, restarted = 0;
  for (const Case& k : cases) {
    ::umount(mnt.c_str());
    const std::string opts = "size=" + k.size;
    if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, opts.c_str()) != 0)
      SKIP("cannot mount a tmpfs here (" << std::strerror(errno)
                                         << "): the full-disk case needs root and mount permission");
    INFO("tmpfs size " << k.size << (k.space_check ? "" : ", LFDEM_NO_SPACE_CHECK=1"));
    const std::string out = mnt + "/disk.h5", ckp = lfdem::default_checkpoint_for_output(out);
    if (k.space_check) ::unsetenv("LFDEM_NO_SPACE_CHECK");
    else ::setenv("LFDEM_NO_SPACE_CHECK", "1", 1);
    std::string err;
    int rc = run_binary({"run", scene, "-o", out, "--progress-lines"}, err);
    ::unsetenv("LFDEM_NO_SPACE_CHECK");
    INFO(err);
    CHECK(rc != 1000 + SIGSEGV);
    CHECK(rc != 1000 + SIGABRT);
    CHECK((rc == 2 || rc == 4));
    CHECK_THAT(err, ContainsSubstring("no space left on device"));
    CHECK_THAT(err, ContainsSubstring(mnt));
    if (rc == 2) {  // not even the first frame fits: refused at start, nothing left behind
      CHECK_FALSE(exists(out));
      continue;
    }
    ++stopped;
    // every frame the file lists is readable, and none is all zeros
    int T = 0;
    {
      lfdem::TrajectoryReader r(out);
      T = r.n_frames();
      CHECK(T >= 1);
      for (int t = 0; t < T; ++t) {
        lfdem::HostFrame f;
        r.read_frame(t, f);
        double s = 0;
        for (double q : f.pos) s += std::fabs(q);
        CHECK(s > 0);
      }
    }
    // more space, then the restart completes the run: all 61 frames
    if (exists(ckp)) {
      const std::string big = "size=" + std::to_string(4 * s1 / 1024 + 1024) + "k";
      REQUIRE(::mount("tmpfs", mnt.c_str(), "tmpfs", MS_REMOUNT, big.c_str()) == 0);
      err.clear();
      CHECK(run_binary({"run", "--restart", ckp}, err) == 0);
      CHECK(lfdem::TrajectoryReader(out).n_frames() == 61);
      ++restarted;
    } else {
      CHECK_THAT(err, ContainsSubstring("no checkpoint exists"));
    }
  }
  ::umount(mnt.c_str());
  CHECK(stopped >= 3);
  CHECK(restarted >= 2);
}
#endif
