#pragma once
// Helpers of the tests that run whole simulations or the `lfdem` binary: options of quiet runs,
// bitwise comparison of two trajectories, and child processes of the binary with stderr on a
// pipe.
#include <catch2/catch_test_macros.hpp>

#include <fcntl.h>
#include <cstdlib>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "src/io/h5md.hpp"
#include "src/run.hpp"
#include "tests/test_io_util.hpp"
#include "tests/test_paths.hpp"

namespace lfdem_test {

// A quiet run (plain progress lines, none printed) of `scene` into `out`; strain: the end strain
// (-1: the scene's [run].strain, 0: the starting configuration only); force: replace `out`.
inline lfdem::RunOptions quiet_run(const std::string& scene, const std::string& out, double strain = -1,
                                   bool force = true) {
  lfdem::RunOptions o;
  o.scene_path = scene;
  o.output_path = out;
  o.quiet = true;
  o.tty = 0;
  o.force = force;
  o.strain_override = strain;
  return o;
}
// A quiet continuation of the run in checkpoint `ckpt` to `strain`.
inline lfdem::RunOptions quiet_restart(const std::string& ckpt, double strain) {
  lfdem::RunOptions o;
  o.restart_path = ckpt;
  o.quiet = true;
  o.tty = 0;
  o.strain_override = strain;
  return o;
}

// Two frames are equal to the bit: step, strain, time, box, particles, contacts, viscosity and CG
// iterations.
inline void check_same_frame(const lfdem::HostFrame& a, const lfdem::HostFrame& b) {
  CHECK(b.step == a.step);
  CHECK(b.strain == a.strain);
  CHECK(b.time == a.time);
  CHECK(b.lx == a.lx);
  CHECK(b.ly == a.ly);
  CHECK(b.lz == a.lz);
  CHECK(b.shear_disp == a.shear_disp);
  CHECK(b.pos == a.pos);
  CHECK(b.vel == a.vel);
  CHECK(b.omega == a.omega);
  CHECK(b.radius == a.radius);
  CHECK(b.species == a.species);
  CHECK(b.c_p0 == a.c_p0);
  CHECK(b.c_p1 == a.c_p1);
  CHECK(b.c_state == a.c_state);
  CHECK(b.c_fn == a.c_fn);
  CHECK(b.c_ft == a.c_ft);
  CHECK(b.c_image == a.c_image);
  CHECK(b.obs.viscosity == a.obs.viscosity);
  CHECK(b.obs.cg_iterations == a.obs.cg_iterations);
}

// Every frame (check_same_frame) and every observable series of two trajectories are bitwise
// equal.
inline void require_same_trajectory(const std::string& a, const std::string& b) {
  lfdem::TrajectoryReader ra(a), rb(b);
  REQUIRE(ra.n_frames() == rb.n_frames());
  REQUIRE(ra.n_frames() >= 2);
  for (int t = 0; t < ra.n_frames(); ++t) {
    INFO("frame " << t);
    lfdem::HostFrame fa, fb;
    ra.read_frame(t, fa);
    rb.read_frame(t, fb);
    check_same_frame(fa, fb);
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
// Start `lfdem ARGS` with stderr on a pipe, stdout to `out_path` (or /dev/null when empty).
// threads: the child's thread count, set as both OMP_NUM_THREADS and KOKKOS_NUM_THREADS (ctest's
// backend configurations set the latter, which Kokkos prefers). nullptr: the configuration's
// (the test's own environment), 2 where it sets none.
inline Child spawn(const std::vector<std::string>& args, const char* threads = nullptr,
                   const std::string& out_path = "") {
  int fds[2];
  REQUIRE(::pipe(fds) == 0);
  Child c;
  c.pid = ::fork();
  REQUIRE(c.pid >= 0);
  if (c.pid == 0) {
    ::dup2(fds[1], 2);
    int outfd = out_path.empty() ? ::open("/dev/null", O_WRONLY)
                                 : ::open(out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(outfd, 1);
    ::close(fds[0]);
    ::close(fds[1]);
    std::vector<char*> av;
    std::string bin = lfdem_test::lfdem_binary();
    av.push_back(&bin[0]);
    std::vector<std::string> copy = args;
    for (auto& a : copy) av.push_back(&a[0]);
    av.push_back(nullptr);
    if (threads) {
      ::setenv("OMP_NUM_THREADS", threads, 1);
      ::setenv("KOKKOS_NUM_THREADS", threads, 1);
    } else if (!std::getenv("OMP_NUM_THREADS") && !std::getenv("KOKKOS_NUM_THREADS")) {
      ::setenv("OMP_NUM_THREADS", "2", 1);
    }
    ::setenv("OMP_PROC_BIND", "false", 1);
    ::execv(bin.c_str(), av.data());
    ::_exit(127);
  }
  ::close(fds[1]);
  c.err_fd = fds[0];
  return c;
}
// Read stderr until `marker` appears (true) or EOF (false); the text read so far in `out`.
inline bool read_until(int fd, const std::string& marker, std::string& out) {
  char buf[512];
  while (out.find(marker) == std::string::npos) {
    ssize_t n = ::read(fd, buf, sizeof buf);
    if (n <= 0) return false;
    out.append(buf, (size_t)n);
  }
  return true;
}
inline int finish(Child& c, std::string& out) {
  read_until(c.err_fd, "\x01never\x01", out);
  ::close(c.err_fd);
  int st = 0;
  ::waitpid(c.pid, &st, 0);
  if (WIFEXITED(st)) return WEXITSTATUS(st);
  if (WIFSIGNALED(st)) return 1000 + WTERMSIG(st);
  return -1;
}
inline int run_binary(const std::vector<std::string>& args, std::string& err, const char* threads = nullptr) {
  Child c = spawn(args, threads);
  return finish(c, err);
}
// The same, returning stdout (the exit status in `rc`).
inline std::string run_binary_stdout(const std::vector<std::string>& args, std::string& err, int* rc = nullptr,
                                     const char* threads = nullptr) {
  const std::string path = scratch_dir("stdout") + "/out.txt";
  Child c = spawn(args, threads, path);
  const int r = finish(c, err);
  if (rc) *rc = r;
  return read_file(path);
}
#endif

}  // namespace lfdem_test
