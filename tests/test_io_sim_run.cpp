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

#include "src/checkpoint.hpp"
#include "src/convert.hpp"
#include "src/scene.hpp"
#include "src/errors.hpp"
#include "src/h5md.hpp"
#include "src/run.hpp"
#include "tests/test_paths.hpp"

using Catch::Matchers::ContainsSubstring;

namespace {

std::string tmp_dir() {
  static std::string d = [] {
    std::string p = "/tmp/lfdem_test_io_sim_" + std::to_string((long)::getpid());
    ::mkdir(p.c_str(), 0755);
    return p;
  }();
  return d;
}

// A scene of a few seconds: 40 discs, short strain, dense outputs.
std::string tiny_scene() {
  std::string p = tmp_dir() + "/tiny.toml";
  std::ofstream(p) << "[system]\ndimension = 2\nN = 40\nphi = 0.7\nseed = 3\n"
                      "[control]\nmode = \"stress\"\nvalue = 10.0\n"
                      "[contacts]\nmu = 1.0\n"
                      "[run]\nstrain = 0.004\n"
                      "[output]\ndata_every = 0.001\nframe_every = 0.002\ncheckpoint_every = 0.002\n";
  return p;
}

bool exists(const std::string& p) {
  struct stat st;
  return ::stat(p.c_str(), &st) == 0;
}

void require_same_trajectory(const std::string& a, const std::string& b) {
  lfdem::TrajectoryReader ra(a), rb(b);
  REQUIRE(ra.n_frames() == rb.n_frames());
  REQUIRE(ra.n_frames() >= 2);
  for (int t = 0; t < ra.n_frames(); ++t) {
    INFO("frame " << t);
    lfdem::HostFrame fa, fb;
    ra.read_frame(t, fa);
    rb.read_frame(t, fb);
    CHECK(fa.step == fb.step);
    CHECK(fa.strain == fb.strain);
    CHECK(fa.pos == fb.pos);
    CHECK(fa.vel == fb.vel);
    CHECK(fa.omega == fb.omega);
    CHECK(fa.shear_disp == fb.shear_disp);
    CHECK(fa.c_p0 == fb.c_p0);
    CHECK(fa.c_fn == fb.c_fn);
  }
  REQUIRE(ra.n_observable_rows() == rb.n_observable_rows());
  for (const auto& n : lfdem::observable_names()) {
    INFO(n);
    CHECK(ra.observable(n).step == rb.observable(n).step);
    CHECK(ra.observable(n).value == rb.observable(n).value);
  }
}

#ifdef LFDEM_BINARY
struct Child {
  pid_t pid = -1;
  int err_fd = -1;
};
// Start `lfdem ARGS` with stderr on a pipe.
Child spawn(const std::vector<std::string>& args) {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  Child c;
  c.pid = ::fork();
  REQUIRE(c.pid >= 0);
  if (c.pid == 0) {
    ::dup2(fds[1], 2);
    int devnull = ::open("/dev/null", O_WRONLY);
    ::dup2(devnull, 1);
    ::close(fds[0]);
    ::close(fds[1]);
    std::vector<char*> av;
    std::string bin = lfdem_test::lfdem_binary();
    av.push_back(&bin[0]);
    std::vector<std::string> copy = args;
    for (auto& a : copy) av.push_back(&a[0]);
    av.push_back(nullptr);
    ::setenv("OMP_NUM_THREADS", "2", 1);
    ::setenv("OMP_PROC_BIND", "false", 1);
    ::execv(bin.c_str(), av.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  c.err_fd = fds[0];
  return c;
}
// Read stderr until `marker` appears (true) or EOF (false); the text read so far in `out`.
bool read_until(int fd, const std::string& marker, std::string& out) {
  char buf[512];
  while (out.find(marker) == std::string::npos) {
    ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) return false;
    out.append(buf, (size_t)n);
  }
  return true;
}
int finish(Child& c, std::string& out) {
  read_until(c.err_fd, "\x01never\x01", out);
  ::close(c.err_fd);
  int st = 0;
  ::waitpid(c.pid, &st, 0);
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 1000 + WTERMSIG(st);
  return -1;
}
int run_binary(const std::vector<std::string>& args, std::string& err) {
  Child c = spawn(args);
  return finish(c, err);
}
#endif

}  // namespace

TEST_CASE("run: restart from a checkpoint is bitwise identical (in process)", "[io][sim]") {
  const std::string scene = tiny_scene();
  const std::string a = tmp_dir() + "/a.h5", b = tmp_dir() + "/b.h5";
  std::remove(a.c_str());
  std::remove(b.c_str());
  lfdem::RunOptions oa;
  oa.scene_path = scene;
  oa.output_path = a;
  oa.quiet = true;
  oa.force = true;
  oa.strain_override = 0.002;
  REQUIRE(lfdem::run(oa) == 0);
  const std::string ck = lfdem::default_checkpoint_for_output(a);
  REQUIRE(exists(ck));
  {
    auto c = lfdem::read_checkpoint(ck);
    CHECK(c.strain == 0.002);
    CHECK(c.trajectory == a);
    CHECK_FALSE(c.state.reals.empty());
  }
  lfdem::RunOptions oc;
  oc.restart_path = ck;
  oc.quiet = true;
  oc.strain_override = 0.004;
  REQUIRE(lfdem::run(oc) == 0);  // appends to a.h5

  lfdem::RunOptions ob;
  ob.scene_path = scene;
  ob.output_path = b;
  ob.quiet = true;
  ob.force = true;
  REQUIRE(lfdem::run(ob) == 0);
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
  lfdem::RunOptions od = ob;
  od.force = false;
  CHECK_THROWS_WITH(lfdem::run(od), ContainsSubstring("exists"));
}

TEST_CASE("run: an LF_DEM parameter file converted to a scene reproduces LF_DEM at t = 0",
          "[io][sim]") {
  // spec §10.1: LF_DEM master on D3N200VF0.45Bidi1.4_0.5Cubic_1.dat with repulsive_stress.txt
  const std::string ref = lfdem_test::shared_dir() + "/reference/lfdem/";
  const std::string conf = ref + "D3N200VF0.45Bidi1.4_0.5Cubic_1.dat";
  std::string text;
  {
    std::ifstream in(ref + "repulsive_stress.txt");
    text.assign((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  }
  std::string sd1 = text;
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
    lfdem::RunOptions o;
    o.scene_path = scene;
    o.output_path = out;
    o.quiet = true;
    o.force = true;
    o.backend = "serial";
    o.strain_override = 1e-4;
    REQUIRE(lfdem::run(o) == 0);
    lfdem::TrajectoryReader r(out);
    CHECK(r.observable("shear_rate").value.front() == Catch::Approx(c.gdot).epsilon(2e-5));
    CHECK(r.observable("viscosity").value.front() == Catch::Approx(c.eta).epsilon(2e-5));
    CHECK(r.observable("min_gap").value.front() == Catch::Approx(0.0576).epsilon(2e-3));
  }
}

#ifdef LFDEM_BINARY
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
  CHECK_THAT(err, ContainsSubstring("mean eta_r"));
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
