// OpenMP environment defaults (see omp_env.hpp).
#include "src/omp_env.hpp"

#include "src/contention.hpp"  // usable_cpus

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace lfdem {

bool omp_oversubscribed(double load1, int threads, int cpus) {
  return load1 + threads > cpus + 0.5;
}

int omp_free_core_threads(double other, int cpus) {
  const int busy = (int)std::lround(std::max(0.0, other));
  return std::max(1, std::min(cpus, cpus - busy));
}

namespace {
// The thread count the user chose: --kokkos-num-threads / --kokkos-threads, then
// KOKKOS_NUM_THREADS, OMP_NUM_THREADS (first entry); 0 when none (Kokkos: every usable core).
int user_threads(int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    for (const char* k : {"--kokkos-num-threads=", "--kokkos-threads="})
      if (!std::strncmp(a, k, std::strlen(k))) return std::max(1, std::atoi(a + std::strlen(k)));
  }
  for (const char* v : {"KOKKOS_NUM_THREADS", "OMP_NUM_THREADS"})
    if (const char* s = std::getenv(v))
      if (std::atoi(s) > 0) return std::atoi(s);
  return 0;
}
// Other runnable work now: the median over 5 samples 10 ms apart of the kernel's count of
// runnable tasks (/proc/stat procs_running) less this process. Not the 1-minute load average:
// it lags, so a job that has just ended (e.g. the previous run of a benchmark) still counted
// for a minute and made a 2-thread run wait passively on an idle machine, 2x slower at N = 500
// (perf/README.md). Without /proc/stat: the load average.
double other_runnable() {
  int v[5];
  int n = 0;
  for (int k = 0; k < 5; ++k) {
    if (k) ::usleep(10000);
    FILE* f = std::fopen("/proc/stat", "r");
    if (!f) break;
    char line[256];
    int r = -1;
    while (std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "procs_running %d", &r) == 1) break;
    std::fclose(f);
    if (r < 1) break;
    v[n++] = r - 1;
  }
  if (n == 5) {
    std::sort(v, v + n);
    return v[2];
  }
  double load1 = 0;
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    if (std::fscanf(f, "%lf", &load1) != 1) load1 = 0;
    std::fclose(f);
  }
  return load1;
}
}  // namespace

void apply_omp_env_defaults(int argc, char** argv) {
  const char* mark = std::getenv("LFDEM_OMP_ENV");
  const bool force = mark && !std::strcmp(mark, "passive");
  if (mark && !force) return;  // second start, or the user opted out
  ::setenv("LFDEM_OMP_ENV", "1", 1);
  if (!std::getenv("OMP_PROC_BIND")) ::setenv("OMP_PROC_BIND", "false", 1);  // read by Kokkos later
  const bool policy_set = std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT");
  bool reexec = false;
  if (force) {
    if (policy_set) return;
    ::setenv("OMP_WAIT_POLICY", "passive", 1);
    reexec = true;
  } else {
    const int cpus = usable_cpus();
    int threads = user_threads(argc, argv);
    const bool chosen = threads > 0;
    // sampled only when a decision needs it (40 ms): a chosen count keeps its threads, and one
    // thread or a policy of the user's own leaves nothing to decide
    const double other = chosen && (policy_set || threads == 1) ? 0.0 : other_runnable();
    if (!chosen) {
      ::setenv("LFDEM_OMP_THREADS_AUTO", "1", 1);  // lfdem run's adapt_threads = "auto"
      // no count chosen: the cores that are free at start (a thread on a busy core makes every
      // one of a step's ~80 parallel regions wait for it: perf/README.md "Shared machines")
      threads = omp_free_core_threads(other, cpus);
      if (threads < cpus) {
        const std::string t = std::to_string(threads);
        const long busy = std::lround(other);
        const std::string note = t + " of " + std::to_string(cpus) + " cores: " + std::to_string(busy) +
                                 " other runnable task" + (busy == 1 ? "" : "s") + " at start";
        ::setenv("LFDEM_OMP_FREE_CORES", note.c_str(), 1);
        // `lfdem run` left with one free core keeps every thread and starts stepping on one
        // (Kokkos Serial), so that it can go on to all of them once the cores are free
        // (src/contention.hpp); one thread waits for nobody: no passive policy, no re-exec
        if (threads == 1 && argc > 1 && !std::strcmp(argv[1], "run")) {
          ::setenv("LFDEM_OMP_START_SINGLE", "1", 1);
          return;
        }
        ::setenv("OMP_NUM_THREADS", t.c_str(), 1);
        reexec = true;
      }
    }
    if (!policy_set && threads > 1 && omp_oversubscribed(other, threads, cpus)) {
      ::setenv("OMP_WAIT_POLICY", "passive", 1);
      reexec = true;
    }
  }
  if (!reexec) return;
  ::execv("/proc/self/exe", argv);  // libgomp reads its environment again at load
  // exec failed (no /proc): run with libgomp's defaults
}

}  // namespace lfdem
