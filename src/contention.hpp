#pragma once
// Threads that follow the machine's load during a run (`[run] adapt_threads`): a multi-threaded
// host run steps on one thread (Kokkos Serial) while other processes hold the cores its threads
// need, and on all its threads again once they are free. Kokkos-free; lfdem run (src/run.cpp)
// samples, decides and rebuilds the simulation on the other backend (Simulation::rebuild_on).
//
// Why: a step is ~40 parallel regions and ~6 barriers per CG iteration; when one of the threads
// shares its core with another process, every one of them waits for it while it is descheduled.
// Two threads beside one busy process on 2 cores took 2.7x their time alone at N = 2000 and
// 4-5x at N = 500, one thread 1.8x (its time alone against two threads': the two-thread speed-up)
// (perf/README.md "Shared machines", "Threads that follow the load").
//
// PUBLIC API:
//   int usable_cpus()   the CPUs this process may run on (its affinity mask)
//   int parse_loadavg_running(const char* text)
//     the runnable count of /proc/loadavg's 4th field ("0.30 0.71 1.19 2/123 4567" -> 2);
//     -1 when malformed
//   int other_runnable_now()
//     runnable tasks on the machine now (/proc/loadavg, else /proc/stat procs_running) less
//     this process's own runnable threads (/proc/self/task/*/stat state R); -1 where /proc is
//     not readable (then nothing adapts). ~20 us.
//   ThreadAdapter a(cpus, threads, start_single)
//     the decision, fed one sample at a time (a.sample(t_seconds, other)); returns the mode to
//     run in from now on (true = one thread). Rules, with the median of the last 5 samples
//     (samples every interval_s = 0.05 s, so a short-lived process such as a shell command
//     does not switch anything):
//       to one thread    when the cores free for us (cpus - other) are at most 1 and fewer than
//                        our threads, after at least min_multi_s = 0.25 s on all threads;
//       to all threads   when cpus - other >= threads, after at least min_single_s = 0.5 s on
//                        one thread (and the dwell doubles after each return that had to be
//                        undone within 2 s, up to 8 s, so that a machine whose load flickers
//                        does not make the run flip back and forth).
//     "At most 1 free core" keeps a many-core run on all its threads beside one process (there
//     the team loses ~2x, one thread would lose the whole speed-up); on 2 cores one other
//     process is enough.
//   a.switches(): mode changes so far.
#include <string>
#include <vector>

namespace lfdem {

int usable_cpus();
int parse_loadavg_running(const char* text);
int other_runnable_now();

class ThreadAdapter {
 public:
  static constexpr double kIntervalS = 0.05;
  static constexpr double kMinMultiS = 0.25;
  static constexpr double kMinSingleS = 0.5;
  static constexpr double kMaxSingleS = 8.0;
  static constexpr int kWindow = 5;

  ThreadAdapter(int cpus, int threads, bool start_single, double t0 = 0);
  // a sample of other runnable tasks (< 0: unknown, ignored) at time t (s); returns the mode
  bool sample(double t, int other);
  bool due(double t) const { return t >= next_; }
  bool single() const { return single_; }
  long switches() const { return switches_; }
  // the median of the window (-1 before the first sample)
  int median_other() const;

 private:
  int cpus_, threads_;
  bool single_;
  double since_, next_, dwell_single_ = kMinSingleS, last_return_ = -1e300;
  long switches_ = 0;
  std::vector<int> win_;
};

}  // namespace lfdem
