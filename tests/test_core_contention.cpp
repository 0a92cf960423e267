// [run] adapt_threads (src/contention.hpp): the load sample's parsing, the decision with its
// hysteresis, and a simulation rebuilt on another backend mid-run (Simulation::rebuild_on):
// bit-identical to never rebuilding on the same backend, continuous on another.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "src/contention.hpp"
#include "src/core/frame.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"
#include "src/simulation.hpp"
#include "tests/test_backend.hpp"

using lfdem::ThreadAdapter;

TEST_CASE("contention: /proc/loadavg's runnable count", "[core][contention]") {
  CHECK(lfdem::parse_loadavg_running("0.30 0.71 1.19 2/123 4567\n") == 2);
  CHECK(lfdem::parse_loadavg_running("12.00 3.50 1.00 17/900 1") == 17);
  CHECK(lfdem::parse_loadavg_running("0.30 0.71 1.19") == -1);
  CHECK(lfdem::parse_loadavg_running("garbage") == -1);
  CHECK(lfdem::parse_loadavg_running(nullptr) == -1);
  CHECK(lfdem::usable_cpus() >= 1);
  // this process alone (the test's threads are not runnable while it reads): a count, or -1
  // where /proc cannot be read
  CHECK(lfdem::other_runnable_now() >= -1);
}

namespace {
// feeds `other` at the adapter's own cadence from time t; returns the time after the last
struct Feed {
  ThreadAdapter& a;
  double t = 0;
  std::vector<bool> modes;  // the mode after each sample
  void operator()(int other, int n) {
    for (int k = 0; k < n; ++k) {
      t += ThreadAdapter::kIntervalS;
      modes.push_back(a.sample(t, other));
    }
  }
};
// the index of the first sample from `from` whose mode is `m` (-1: none)
int first(const std::vector<bool>& v, bool m, size_t from = 0) {
  for (size_t k = from; k < v.size(); ++k)
    if (v[k] == m) return (int)k;
  return -1;
}
}  // namespace

TEST_CASE("contention: onto one thread while another process holds a core, back once free", "[core][contention]") {
  ThreadAdapter a(2, 2, false);
  Feed f{a};
  f(0, 20);  // an idle machine: all threads
  CHECK(first(f.modes, true) == -1);
  // a short-lived process (two samples of five): nothing switches
  f(1, 2);
  f(0, 10);
  CHECK(first(f.modes, true) == -1);
  CHECK(a.switches() == 0);
  // a lasting one: one thread once the median of five says so (the third sample)
  const size_t begin = f.modes.size();
  f(1, 20);
  CHECK(first(f.modes, true, begin) == (int)begin + 2);
  CHECK(a.switches() == 1);
  CHECK(a.single());
  // it ends: all threads again after at least kMinSingleS on one (here already past), once the
  // median of five says so
  const size_t end = f.modes.size();
  f(0, 20);
  CHECK(first(f.modes, false, end) == (int)end + 2);
  CHECK(a.switches() == 2);
  CHECK_FALSE(a.single());
}

TEST_CASE("contention: a machine whose load flickers does not make the run flip back and forth", "[core][contention]") {
  ThreadAdapter a(2, 2, true);  // busy at start
  CHECK(a.single());
  Feed f{a};
  // free for a while, then busy again within 2 s of each return, many times
  for (int round = 0; round < 6; ++round) {
    f(0, 40);  // 2 s free
    f(1, 12);  // 0.6 s busy
  }
  const long flips = a.switches();
  // each return is followed by a stay on one thread twice as long (0.5, 1, 2, 4 s): fewer than
  // one return per round once the dwell exceeds the free spell
  ThreadAdapter b(2, 2, true);
  Feed g{b};
  for (int round = 0; round < 6; ++round) {
    g(0, 40);
    g(1, 12);
  }
  CHECK(b.switches() == flips);  // deterministic
  CHECK(flips >= 2);
  CHECK(flips < 12);  // without the growing dwell: a return and a switch every round
  // the dwell does not grow past kMaxSingleS: a long free spell always brings the threads back
  f(0, (int)(ThreadAdapter::kMaxSingleS / ThreadAdapter::kIntervalS) + 10);
  CHECK_FALSE(a.single());
}

TEST_CASE("contention: many cores keep all threads beside one process; one thread never switches", "[core][contention]") {
  ThreadAdapter a(16, 16, false);
  Feed f{a};
  f(1, 30);  // 15 cores free: the team loses ~2x, one thread would lose the whole speed-up
  CHECK(first(f.modes, true) == -1);
  f(15, 30);  // one core free
  CHECK(a.single());
  ThreadAdapter one(2, 1, false);
  Feed g{one};
  g(5, 30);
  CHECK(first(g.modes, true) == -1);
  // unknown samples (no /proc) change nothing
  ThreadAdapter u(2, 2, false);
  Feed h{u};
  h(-1, 30);
  CHECK(first(h.modes, true) == -1);
  // no switch within kMinMultiS of the start even when busy from the first sample
  ThreadAdapter s(2, 2, false);
  CHECK_FALSE(s.sample(0.05, 1));
  CHECK_FALSE(s.sample(0.10, 1));
  CHECK_FALSE(s.sample(0.15, 1));
  CHECK_FALSE(s.sample(0.20, 1));
  CHECK_FALSE(s.sample(0.24, 1));  // a full window, but only 0.24 s on all threads
  CHECK(s.sample(0.26, 1));
}

namespace {
lfdem::SimParams small_params(const std::string& backend) {
  lfdem::SimParams p;
  p.dim = 2;
  p.N = 64;
  p.phi = 0.74;
  p.seed = 5;
  p.control_value = 10;
  p.mu = 1;
  p.backend = backend;
  return p;
}
lfdem::HostFrame frame_of(const lfdem::Simulation& s) {
  lfdem::HostFrame f;
  s.snapshot(f);
  return f;
}
}  // namespace

TEST_CASE("contention: a simulation rebuilt on its own backend goes on bit-identically; on another, continuously",
          "[core][contention]") {
  // the backend under test and Serial (where the test runs on Serial: both the same)
  const std::string other = lfdem_test::backend_is_serial() ? "serial" : "default";
  lfdem::SimParams p = small_params(lfdem_test::backend_is_serial() ? "serial" : "default");
  const lfdem::InitialConfig c = lfdem::generate_bidisperse(2, p.N, p.size_ratio, p.large_share, p.phi, p.seed);
  lfdem::Simulation a(p, c), b(p, c);
  for (int k = 0; k < 20; ++k) a.step();
  for (int k = 0; k < 10; ++k) b.step();
  b.rebuild_on(p.backend, 1);
  for (int k = 0; k < 10; ++k) b.step();
  const auto fa = frame_of(a), fb = frame_of(b);
  CHECK(fa.pos == fb.pos);
  CHECK(fa.vel == fb.vel);
  CHECK(a.strain() == b.strain());
  CHECK(a.steps() == b.steps());
  CHECK(a.observables().viscosity == b.observables().viscosity);
  // the phase times carry over: the summary counts every step
  CHECK(b.phase_times().steps == 20);
  CHECK(b.phase_times().cg_iterations == a.phase_times().cg_iterations);
  // Serial and back: the run goes on from the same state (other rounding after the switch)
  lfdem::Simulation s(p, c);
  for (int k = 0; k < 10; ++k) s.step();
  const double strain10 = s.strain();
  s.rebuild_on("serial", 1);
  CHECK(s.strain() == strain10);
  CHECK(s.steps() == 10);
  CHECK(s.params().backend == "serial");
  for (int k = 0; k < 5; ++k) s.step();
  s.rebuild_on(other, 1);
  for (int k = 0; k < 5; ++k) s.step();
  CHECK(s.steps() == 20);
  CHECK(s.phase_times().steps == 20);
  const auto fs = frame_of(s);
  double dmax = 0;
  for (size_t i = 0; i < fs.pos.size(); ++i) dmax = std::max(dmax, std::abs(fs.pos[i] - fa.pos[i]));
  INFO("largest position difference after 10 steps on the other backend: " << dmax);
  CHECK(dmax < 1e-3);  // rounding, not another trajectory, over 10 steps
  CHECK(s.observables().shear_rate > 0);
}
