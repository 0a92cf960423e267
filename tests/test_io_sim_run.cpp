// The run loop with the real Simulation: the first frame is the state at strain 0 with its
// observables; a run continued from a checkpoint is bitwise identical to an uninterrupted one
// (in process, and through the `lfdem` binary after SIGINT); a run killed with SIGKILL leaves a
// readable trajectory; the binary refuses to overwrite output and reports bad scenes.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <vector>

#include <catch2/catch_approx.hpp>

#include <Kokkos_Core.hpp>
#include <type_traits>

#include "src/checkpoint.hpp"
#include "src/convert.hpp"
#include "src/scene.hpp"
#include "src/core/errors.hpp"
#include "src/io/h5md.hpp"
#include "src/run.hpp"
#include "tests/test_paths.hpp"
#include "tests/test_run_util.hpp"

using namespace lfdem_test;

using Catch::Matchers::ContainsSubstring;

namespace {

std::string tmp_dir() { return scratch_dir("io_sim"); }

// A scene of a few seconds: 40 discs, short strain, dense outputs.
std::string tiny_scene() {
  std::string p = tmp_dir() + "/tiny.toml";
  std::ofstream(p) << "[system]\ndimension = 2\nN = 40\nphi = 0.7\nseed = 3\n"
                      "[control]\nmode = \"stress\"\nvalue = 10.0\n"
                      "[contacts]\nmu = 1.0\n"
                      "[run]\nstrain = 0.004\nsample_from = 0.0\n"
                      "[output]\ndata_every = 0.001\nframe_every = 0.002\ncheckpoint_every = 0.002\n";
  return p;
}

}  // namespace

TEST_CASE("run: restart from a checkpoint is bitwise identical (in process)", "[io][sim]") {
  const std::string scene = tiny_scene();
  const std::string a = tmp_dir() + "/a.h5", b = tmp_dir() + "/b.h5";
  std::remove(a.c_str());
  std::remove(b.c_str());
  REQUIRE(lfdem::run(quiet_run(scene, a, 0.002)) == 0);
  const std::string ck = lfdem::default_checkpoint_for_output(a);
  REQUIRE(exists(ck));
  {
    auto c = lfdem::read_checkpoint(ck);
    CHECK(c.strain == 0.002);
    CHECK(c.trajectory == a);
    CHECK_FALSE(c.state.reals.empty());
  }
  REQUIRE(lfdem::run(quiet_restart(ck, 0.004)) == 0);  // appends to a.h5

  REQUIRE(lfdem::run(quiet_run(scene, b)) == 0);
  require_same_trajectory(a, b);

  // the first frame is the initial state at strain 0 with its observables
  lfdem::TrajectoryReader r(b);
  lfdem::HostFrame f0;
  r.read_frame(0, f0);
  CHECK(f0.strain == 0.0);
  CHECK(f0.step == 0);
  CHECK(r.observable("strain").step.front() == 0);
  CHECK(r.observable("viscosity").value.front() == f0.obs.viscosity);
  CHECK(f0.obs.viscosity > 0);
  CHECK(r.frame_strains().back() == 0.004);

  // a fresh run never replaces an existing trajectory without force
  CHECK_THROWS_WITH(lfdem::run(quiet_run(scene, b, -1, false)), ContainsSubstring("exists"));
}

TEST_CASE("run: --strain 0 evaluates the starting configuration only", "[io][sim]") {
  const std::string scene = tiny_scene();
  const std::string z = tmp_dir() + "/zero.h5", s = tmp_dir() + "/short.h5";
  REQUIRE(lfdem::run(quiet_run(scene, z, 0)) == 0);
  const std::string ck = lfdem::default_checkpoint_for_output(z);
  REQUIRE(exists(ck));
  {
    auto c = lfdem::read_checkpoint(ck);
    CHECK(c.strain == 0.0);
    CHECK(c.step == 0);
  }
  {
    lfdem::TrajectoryReader r(z);
    REQUIRE(r.n_frames() == 1);
    CHECK(r.frame_strains().front() == 0.0);
    CHECK(r.observable("strain").value.size() == 1);
    // the same row as the first one of a run that goes on
    REQUIRE(lfdem::run(quiet_run(scene, s, 1e-3)) == 0);
    lfdem::TrajectoryReader r2(s);
    for (const char* n : {"viscosity", "shear_rate", "N1", "min_gap"}) {
      INFO(n);
      CHECK(r.observable(n).value.front() == r2.observable(n).value.front());
    }
    CHECK(r.observable("viscosity").value.front() > 0);
  }
  // --restart from the strain-0 checkpoint runs on (the scene keeps its [run].strain)
  REQUIRE(lfdem::run(quiet_restart(ck, 1e-3)) == 0);
  lfdem::TrajectoryReader r3(z);
  CHECK(r3.observable("strain").value.back() == Catch::Approx(1e-3));
  CHECK(r3.observable("strain").value.size() == 2);
  // with --restart, --strain 0 is refused with the reason
  CHECK_THROWS_WITH(lfdem::run(quiet_restart(ck, 0)), ContainsSubstring("--strain 0 evaluates a new run's starting configuration"));
}

TEST_CASE("run: an LF_DEM parameter file converted to a scene reproduces LF_DEM at t = 0",
          "[io][sim]") {
  // docs/physics.md §12: LF_DEM master on D3N200VF0.45Bidi1.4_0.5Cubic_1.dat with repulsive_stress.txt
  const std::string ref = lfdem_test::shared_dir() + "/reference/lfdem/";
  const std::string conf = ref + "D3N200VF0.45Bidi1.4_0.5Cubic_1.dat";
  std::string sd1 = read_file(ref + "repulsive_stress.txt");
  auto at = sd1.find("sd_coeff = 1e-8;");
  REQUIRE(at != std::string::npos);
  sd1.replace(at, 16, "sd_coeff = 1;");
  const std::string params_sd1 = tmp_dir() + "/params_sd1.txt";
  std::ofstream(params_sd1) << sd1;
  struct Case { std::string params, control; double gdot, eta; };
  const Case cases[] = {{ref + "repulsive_stress.txt", "-s 5r", 1.08058, 4.62714},
                        {params_sd1, "-s 5r", 0.961112, 5.20231},
                        {params_sd1, "-r 0.2r", 0.2, 5.20079}};
  int k = 0;
  for (const auto& c : cases) {
    INFO(c.params << " " << c.control);
    auto conv = lfdem::convert_lfdem_parameters(c.params, c.control, conf);
    CHECK(conv.unsupported.empty());
    const std::string scene = tmp_dir() + "/lfdem" + std::to_string(k) + ".toml";
    const std::string out = tmp_dir() + "/lfdem" + std::to_string(k++) + ".h5";
    std::ofstream(scene) << lfdem::scene_to_toml(conv.params);
    lfdem::RunOptions o = quiet_run(scene, out, 1e-4);
    o.backend = "serial";
    REQUIRE(lfdem::run(o) == 0);
    lfdem::TrajectoryReader r(out);
    CHECK(r.observable("shear_rate").value.front() == Catch::Approx(c.gdot).epsilon(2e-5));
    CHECK(r.observable("viscosity").value.front() == Catch::Approx(c.eta).epsilon(2e-5));
    CHECK(r.observable("min_gap").value.front() == Catch::Approx(0.0576).epsilon(2e-3));
  }
}

#ifdef LFDEM_BINARY
#if defined(KOKKOS_ENABLE_OPENMP)
// [run].serial_below: a small system asked to run on 2 OpenMP threads runs on one (Serial), and
// the log says so; serial_below = 0 keeps both threads; the trajectory is the one-thread one. A
// run given one thread runs on Serial at any N (serial_below = 0: OpenMP even then).
TEST_CASE("run: small systems on a multi-threaded host run on one thread ([run].serial_below)", "[io][sim]") {
  if (!std::is_same<Kokkos::DefaultExecutionSpace, Kokkos::OpenMP>::value) return;
  // (the backend configurations of ctest may set KOKKOS_NUM_THREADS, which wins over the
  // OMP_NUM_THREADS run_binary sets: the checks read the thread count the log reports)
  const std::string scene = tiny_scene();
  std::string err;
  REQUIRE(run_binary({"run", scene, "-o", tmp_dir() + "/sb2.h5", "--force"}, err, "2") == 0);
  CHECK_THAT(err, ContainsSubstring("(Serial, 1 host thread; N < [run].serial_below = 300: instead of OpenMP on "));
  err.clear();
  REQUIRE(run_binary({"run", scene, "-o", tmp_dir() + "/sb0.h5", "--force", "--set", "run.serial_below=0"}, err, "2") == 0);
  CHECK_THAT(err, ContainsSubstring("(OpenMP, "));
  CHECK_THAT(err, !ContainsSubstring("serial_below"));
  err.clear();
  REQUIRE(run_binary({"run", scene, "-o", tmp_dir() + "/sb1.h5", "--force", "--set", "run.serial_below=0"}, err, "1") == 0);
  // Serial and OpenMP on one thread: the same trajectory
  if (err.find("(OpenMP, 1 host thread)") != std::string::npos)
    require_same_trajectory(tmp_dir() + "/sb2.h5", tmp_dir() + "/sb1.h5");
  // one thread given: Serial at any N above serial_below too (the same arithmetic, less dispatch)
  err.clear();
  REQUIRE(run_binary({"run", scene, "-o", tmp_dir() + "/sb3.h5", "--force", "--set", "run.serial_below=10"}, err, "1") == 0);
  if (err.find("1 host thread") != std::string::npos)  // (KOKKOS_NUM_THREADS of a ctest configuration wins)
    CHECK_THAT(err, ContainsSubstring("(Serial, 1 host thread; one thread given: instead of OpenMP on 1 thread)"));
}
#endif

TEST_CASE("run: the lfdem binary (help, errors, SIGINT + restart, SIGKILL)", "[io][sim]") {
  std::string err;
  CHECK(run_binary({"--help"}, err) == 0);
  CHECK(run_binary({"run", "--help"}, err) == 0);
  CHECK(run_binary({"convert", "--help"}, err) == 0);
  err.clear();
  CHECK(run_binary({"frobnicate"}, err) == 2);
  CHECK_THAT(err, ContainsSubstring("unknown command"));

  const std::string bad = tmp_dir() + "/bad.toml";
  std::ofstream(bad) << "[system]\nN = 100\nphi = 1.5\n";
  err.clear();
  CHECK(run_binary({"run", bad, "-o", tmp_dir() + "/bad.h5"}, err) == 2);
  CHECK_THAT(err, ContainsSubstring(bad + ":3:"));
  CHECK_THAT(err, ContainsSubstring("[system].phi = 1.5 is out of range"));
  CHECK_FALSE(exists(tmp_dir() + "/bad.h5"));

  const std::string scene = tiny_scene();
  const std::string full = tmp_dir() + "/full.h5", intr = tmp_dir() + "/intr.h5";
  std::remove(full.c_str());
  std::remove(intr.c_str());
  std::remove(lfdem::default_checkpoint_for_output(full).c_str());
  std::remove(lfdem::default_checkpoint_for_output(intr).c_str());
  err.clear();
  REQUIRE(run_binary({"run", scene, "-o", full, "--progress-lines"}, err) == 0);
  CHECK_THAT(err, ContainsSubstring("active terms:"));
  CHECK_THAT(err, ContainsSubstring("done: strain"));
  CHECK_THAT(err, ContainsSubstring("mean eta_r over strain >= 0 ([run].sample_from)"));
  // the default window (strain >= 2) is not reached by this short run: said, with the fix
  err.clear();
  REQUIRE(run_binary({"run", scene, "--set", "run.sample_from=2", "-o", tmp_dir() + "/nowin.h5", "--force"}, err) == 0);
  CHECK_THAT(err, ContainsSubstring("no sampled window: the run ended at strain 0.004, before [run].sample_from = 2"));
  // refuses to overwrite
  err.clear();
  CHECK(run_binary({"run", scene, "-o", full}, err) == 2);
  CHECK_THAT(err, ContainsSubstring("exists"));

  // SIGINT after the first progress line: exit 130 with a checkpoint, then restart
  {
    Child c = spawn({"run", scene, "-o", intr, "--progress-lines"});
    std::string text;
    REQUIRE(read_until(c.err_fd, "%)  ETA", text));
    ::kill(c.pid, SIGINT);
    int rc = finish(c, text);
    INFO(text);
    if (rc == 130) {
      CHECK_THAT(text, ContainsSubstring("interrupted by SIGINT"));
      err.clear();
      REQUIRE(run_binary({"run", "--restart", lfdem::default_checkpoint_for_output(intr)}, err) == 0);
      CHECK_THAT(err, ContainsSubstring("this is the trajectory named in the checkpoint (-o NEW.h5 continues into a new file)"));
    } else {
      CHECK(rc == 0);  // the run ended before the signal arrived
    }
    require_same_trajectory(full, intr);
  }
  // SIGKILL mid-run leaves a readable file with every flushed frame
  {
    const std::string killed = tmp_dir() + "/killed.h5";
    Child c = spawn({"run", scene, "-o", killed, "--progress-lines", "--force"});
    std::string text;
    REQUIRE(read_until(c.err_fd, "%)  ETA", text));
    ::kill(c.pid, SIGKILL);
    finish(c, text);
    lfdem::TrajectoryReader r(killed);
    REQUIRE(r.n_frames() >= 1);
    lfdem::HostFrame f;
    r.read_frame(0, f);
    CHECK(f.strain == 0.0);
    CHECK(r.n_observable_rows() >= 1);
  }
}
#endif
