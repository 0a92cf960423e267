#pragma once
// Helpers of the tests that run whole simulations or the `lfdem` binary: bitwise comparison of
// two trajectories, and child processes of the binary with stderr on a pipe.
#include <catch2/catch_test_macros.hpp>

#include <fcntl.h>
#include <sys/wait.h>
#include <unistd.h>

#include <string>
#include <vector>

#include "src/io/h5md.hpp"
#include "tests/test_paths.hpp"

namespace lfdem_test {

// Every frame (positions, velocities, rotations, shear offset, contacts) and every observable
// series of two trajectories are bitwise equal.
inline void require_same_trajectory(const std::string& a, const std::string& b) {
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
// threads: OMP_NUM_THREADS of the child.
inline Child spawn(const std::vector<std::string>& args, const char* threads = "2") {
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
    ::setenv("OMP_NUM_THREADS", threads, 1);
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
inline int run_binary(const std::vector<std::string>& args, std::string& err, const char* threads = "2") {
  Child c = spawn(args, threads);
  return finish(c, err);
}
#endif

}  // namespace lfdem_test
