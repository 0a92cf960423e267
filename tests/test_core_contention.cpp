// [run] adapt_threads (src/contention.hpp): the load counters' parsing, the decision with its
// hysteresis, and a simulation rebuilt on another backend mid-run (Simulation::rebuild_on):
// bit-identical to never rebuilding on the same backend, continuous on another.
#include <catch2/catch_test_macros.hpp>

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "src/contention.hpp"
#include "src/core/errors.hpp"
#include "src/core/frame.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"
#include "src/simulation.hpp"
#include "tests/test_backend.hpp"

using lfdem::ThreadAdapter;

TEST_CASE("contention: the counters of /proc/stat and schedstat", "[core][contention]") {
  int cpu = -1;
  double idle = 0, total = 0;
  REQUIRE(lfdem::parse_cpu_stat_line("cpu1 1159167 413618 144991 1372439 4097 0 1207 1370 0 0\n", cpu, idle, total));
  CHECK(cpu == 1);
  CHECK(idle == 1372439.0 + 4097);
  CHECK(total == 1159167.0 + 413618 + 144991 + 1372439 + 4097 + 0 + 1207 + 1370);
  CHECK_FALSE(lfdem::parse_cpu_stat_line("cpu  2419256 766548 296908 2700174 6665 0 1354 2629 0 0", cpu, idle, total));
  CHECK_FALSE(lfdem::parse_cpu_stat_line("intr 1 2 3", cpu, idle, total));
  CHECK_FALSE(lfdem::parse_cpu_stat_line(nullptr, cpu, idle, total));
  double r = 0, w = 0;
  REQUIRE(lfdem::parse_schedstat("1196220 52 2\n", r, w));
  CHECK(r == 1196220.0);
  CHECK(w == 52.0);
  CHECK_FALSE(lfdem::parse_schedstat("x", r, w));
  CHECK(lfdem::usable_cpus() >= 1);
  // this process now, and 50 ms of its own busy loop later: it ran about that long
  const lfdem::LoadSample a = lfdem::read_load_sample();
  if (!a.ok) SKIP("no /proc/stat or schedstat here");
  CHECK(a.cpus == lfdem::usable_cpus());
  volatile double x = 0;
  while (lfdem::monotonic_s() - a.t < 0.05) x = x + 1;
  const lfdem::LoadWindow lw = lfdem::load_between(a, lfdem::read_load_sample());
  REQUIRE(lw.ok);
  CHECK(lw.running > 0.5);  // about one core (this thread), less what the VM took
  CHECK(lw.running < 1.5);
  CHECK(lw.idle >= 0);
  CHECK(lw.idle <= a.cpus);
}

namespace {
// feeds the adapter the counters of fair sharing (modelled_sample) with `other` CPU-bound
// threads beside the run on `cpus` cores, one sample per interval, in the adapter's own mode
struct Feed {
  ThreadAdapter& a;
  int threads, cpus;
  lfdem::LoadSample s;
  std::vector<bool> modes;  // the mode after each sample
  Feed(ThreadAdapter& ad, int th, int c) : a(ad), threads(th), cpus(c) {}
  void operator()(double other, int n) {
    for (int k = 0; k < n; ++k) {
      s = lfdem::modelled_sample(s, ThreadAdapter::kIntervalS, threads, a.single(), other, cpus);
      modes.push_back(a.sample(s));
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
  ThreadAdapter a(2, false);
  Feed f(a, 2, 2);
  f(0, 20);  // an idle machine: all threads
  CHECK(first(f.modes, true) == -1);
  // a short-lived process (two intervals of five): nothing switches
  f(1, 2);
  f(0, 10);
  CHECK(first(f.modes, true) == -1);
  CHECK(a.switches() == 0);
  // a lasting one: one thread once 3 of the last 5 intervals had it (the threads then got 1.6
  // cores and waited 0.4 of a thread)
  const size_t begin = f.modes.size();
  f(1, 3);
  CHECK(first(f.modes, true, begin) == (int)begin + 2);
  CHECK(a.window().running < 1.65);  // the window it decided on
  CHECK(a.window().waiting >= 0.3);
  f(1, 17);
  CHECK(a.switches() == 1);
  CHECK(a.single());
  // it ends: all threads again once 4 of the last 5 intervals had the other core idle (and at
  // least kMinSingleS on one thread, here already past)
  const size_t end = f.modes.size();
  f(0, 20);
  CHECK(first(f.modes, false, end) == (int)end + 3);
  CHECK(a.switches() == 2);
  CHECK_FALSE(a.single());
  // a light competitor (a quarter of a core's demand) is no reason: the threads wait too little
  ThreadAdapter l(2, false);
  Feed g(l, 2, 2);
  g(0.25, 60);
  CHECK(first(g.modes, true) == -1);
}

TEST_CASE("contention: a machine whose load flickers does not make the run flip back and forth", "[core][contention]") {
  auto flips = [] {
    ThreadAdapter a(2, true);  // busy at start
    Feed f(a, 2, 2);
    for (int round = 0; round < 6; ++round) {
      f(0, 40);  // 2 s free
      f(1, 12);  // 0.6 s busy
    }
    return a.switches();
  };
  const long n = flips();
  CHECK(flips() == n);  // deterministic
  CHECK(n >= 2);
  // without the growing dwell: a return and a switch every round (12)
  CHECK(n < 12);
  // the dwell stops growing at kMaxSingleS: a long free spell always brings the threads back
  ThreadAdapter a(2, true);
  Feed f(a, 2, 2);
  for (int round = 0; round < 6; ++round) {
    f(0, 40);
    f(1, 12);
  }
  f(0, (int)(ThreadAdapter::kMaxSingleS / ThreadAdapter::kIntervalS) + 10);
  CHECK_FALSE(a.single());
}

TEST_CASE("contention: many cores keep all threads beside one process; one thread never switches", "[core][contention]") {
  ThreadAdapter a(16, false);
  Feed f(a, 16, 16);
  f(1, 30);  // ~15 cores left: the team loses ~2x, one thread would lose the whole speed-up
  CHECK(first(f.modes, true) == -1);
  f(30, 30);  // 16 threads beside 30: ~5 cores for them
  CHECK(first(f.modes, true) == -1);
  ThreadAdapter b(4, false);
  Feed g(b, 4, 2);  // 4 threads on 2 cores beside one process: 1.6 cores for 4 threads
  g(1, 30);
  CHECK(b.single());
  ThreadAdapter one(1, false);
  Feed h(one, 1, 2);
  h(5, 30);
  CHECK(first(h.modes, true) == -1);
  // unreadable counters change nothing
  ThreadAdapter u(2, false);
  lfdem::LoadSample bad;
  for (int k = 0; k < 30; ++k) {
    bad.t += ThreadAdapter::kIntervalS;
    CHECK_FALSE(u.sample(bad));
  }
  // no switch within kMinMultiS of the start even when busy from the first sample
  ThreadAdapter s(2, false, 0.0);
  Feed q(s, 2, 2);
  q(1, 5);  // t = 0.25: five samples, no full window yet
  CHECK(first(q.modes, true) == -1);
  q(1, 1);
  CHECK(s.single());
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
  // another rounding makes CG stop elsewhere within its tolerance (1e-4 relative): 2e-5 here
  // after 10 steps of up to 1e-3 each; another trajectory would differ by the steps themselves
  CHECK(dmax < 1e-3);
  CHECK(s.observables().shear_rate > 0);
  // a backend that cannot be built: the exception, and the run goes on as it was, whether the
  // new simulation was built beside the old one or after freeing it (too little memory)
  for (int free_first : {-1, 1}) {
    const long before = s.steps();
    const auto f0 = frame_of(s);
    CHECK_THROWS_AS(s.rebuild_on("no such backend", 1, free_first), lfdem::InputError);
    CHECK(s.steps() == before);
    CHECK(s.params().backend == other);
    CHECK(frame_of(s).pos == f0.pos);
    s.step();
    CHECK(s.steps() == before + 1);
    CHECK(s.phase_times().steps == before + 1);
  }
  // freeing first goes on bit-identically too
  lfdem::Simulation u(p, c), v(p, c);
  for (int k = 0; k < 6; ++k) u.step(), v.step();
  v.rebuild_on(p.backend, 1, 1);
  for (int k = 0; k < 6; ++k) u.step(), v.step();
  CHECK(frame_of(u).pos == frame_of(v).pos);
  CHECK(v.phase_times().steps == 12);
}
