#pragma once
// Threads that follow the machine's load during a run (`[run] adapt_threads`): a multi-threaded
// host run steps on one thread (Kokkos Serial) while other processes hold the cores its threads
// need, and on all its threads again once they are free. Kokkos-free; lfdem run (src/run.cpp)
// samples, decides and rebuilds the simulation on the other backend (Simulation::rebuild_on).
//
// Why: a step is ~40 parallel regions and ~6 barriers per CG iteration; when one of the threads
// shares its core with another process, every one of them waits for it while it is descheduled.
// Two threads beside one busy process on 2 cores took 4.2-4.9x their time alone, one thread
// 1.3-2.0x (about the two-thread speed-up) (perf/README.md "Threads that follow the load").
//
// What is measured: only what concerns the CPUs this process may run on (its affinity mask, so
// a Slurm or cgroup allocation on a busy node counts only its own cores), from cumulative
// counters read every kIntervalS = 0.05 s and differenced over the last kWindow = 5 intervals:
//   running  cores' worth of CPU time this process's threads got (spinning included)
//   waiting  threads' worth of time they were runnable but waiting for a CPU (schedstat run
//            delay): another process holds their cores
//   idle     cores' worth of idle time of the CPUs in the affinity mask (/proc/stat)
//
// PUBLIC API:
//   int usable_cpus()                  the CPUs this process may run on
//   double monotonic_s()               CLOCK_MONOTONIC in s (the samples' clock)
//   struct LoadSample                  the cumulative counters at one instant (ok = false: not
//                                      readable, e.g. no /proc; then nothing adapts)
//   LoadSample read_load_sample()      now (~30 us: /proc/stat and one schedstat per thread)
//   bool parse_cpu_stat_line(line, cpu, idle, total)   one "cpuN ..." line of /proc/stat
//   bool parse_schedstat(text, run_ns, wait_ns)         a /proc/<pid>/task/<tid>/schedstat
//   struct LoadWindow { running, waiting, idle }; load_between(a, b)   over an interval
//   LoadSample modelled_sample(prev, dt, threads, single, other, cpus)
//     the counters dt after prev for a run of `threads` threads (one if `single`) beside
//     `other` CPU-bound threads on `cpus` cores under fair sharing (every runnable thread gets
//     min(1, cpus / runnable) of a core): what tests and LFDEM_TEST_OTHER_CORES (src/run.cpp)
//     feed ThreadAdapter instead of /proc
//   ThreadAdapter a(threads, start_single)
//     the decision, fed one sample at a time (a.sample(s) with s.t the sample's time in s);
//     returns the mode to run in from now on (true = one thread). With w the window of the last
//     kWindow intervals since the last switch (none before the window is full):
//       to one thread   when the threads wait (w.waiting >= 0.3) and what they get is at most
//                       1.65 cores and less than threads - 0.3, after at least kMinMultiS = 0.25 s
//                       on all threads: on 2 cores one busy process gives them 4/3 of a core;
//                       on 16 cores one process leaves them ~15 (kept: there the team loses ~2x,
//                       one thread would lose the whole speed-up); an idle spell of the run's own
//                       (output) waits for nothing and switches nothing;
//       to all threads  when the other CPUs are idle: w.idle >= threads - 1.3 cores, after at
//                       least kMinSingleS = 0.5 s on one thread; the dwell doubles after each
//                       return that had to be undone within 2 s, up to kMaxSingleS = 8 s, so that
//                       a load that flickers does not make the run flip back and forth.
//     a.switches(): mode changes so far; a.window(): the last full window (for the log).
#include <deque>

namespace lfdem {

int usable_cpus();
double monotonic_s();

struct LoadSample {
  double t = 0;                 // s, monotonic
  double run_ns = 0, wait_ns = 0;  // this process's threads, summed
  double idle_ticks = 0, total_ticks = 0;  // the affinity mask's CPUs, summed
  int cpus = 0;                 // CPUs of the mask found in /proc/stat
  bool ok = false;
};
LoadSample read_load_sample();
bool parse_cpu_stat_line(const char* line, int& cpu, double& idle, double& total);
bool parse_schedstat(const char* text, double& run_ns, double& wait_ns);

struct LoadWindow {
  double running = 0, waiting = 0, idle = 0;  // cores / threads' worth over the interval
  bool ok = false;
};
LoadWindow load_between(const LoadSample& a, const LoadSample& b);
LoadSample modelled_sample(const LoadSample& prev, double dt, int threads, bool single, double other, int cpus);

class ThreadAdapter {
 public:
  static constexpr double kIntervalS = 0.05;
  static constexpr double kMinMultiS = 0.25;
  static constexpr double kMinSingleS = 0.5;
  static constexpr double kMaxSingleS = 8.0;
  static constexpr int kWindow = 5;

  ThreadAdapter(int threads, bool start_single, double t0 = 0);
  bool sample(const LoadSample& s);
  bool due(double t) const { return t >= next_; }
  bool single() const { return single_; }
  long switches() const { return switches_; }
  const LoadWindow& window() const { return last_; }

 private:
  int threads_;
  bool single_;
  double since_, next_, dwell_single_ = kMinSingleS, last_return_ = 0;
  bool returned_ = false;  // last_return_ holds a return to all threads
  long switches_ = 0;
  std::deque<LoadSample> win_;
  LoadWindow last_;
};

}  // namespace lfdem
