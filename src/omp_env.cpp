// OpenMP environment defaults (see omp_env.hpp).
#include "src/omp_env.hpp"

#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

namespace lfdem {

bool omp_oversubscribed(double load1, int threads, int cpus) {
  return load1 + threads > cpus + 0.5;
}

namespace {
int usable_cpus() {
  cpu_set_t s;
  if (sched_getaffinity(0, sizeof s, &s) == 0) return CPU_COUNT(&s);
  long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? (int)n : 1;
}
// The thread count Kokkos will use: --kokkos-num-threads / --kokkos-threads, then
// KOKKOS_NUM_THREADS, OMP_NUM_THREADS (first entry), else every usable core.
int planned_threads(int argc, char** argv, int cpus) {
  for (int i = 1; i < argc; ++i) {
    const char* a = argv[i];
    for (const char* k : {"--kokkos-num-threads=", "--kokkos-threads="})
      if (!std::strncmp(a, k, std::strlen(k))) return std::max(1, std::atoi(a + std::strlen(k)));
  }
  for (const char* v : {"KOKKOS_NUM_THREADS", "OMP_NUM_THREADS"})
    if (const char* s = std::getenv(v))
      if (std::atoi(s) > 0) return std::atoi(s);
  return cpus;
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
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  if (!force) {
    const int cpus = usable_cpus();
    if (!omp_oversubscribed(other_runnable(), planned_threads(argc, argv, cpus), cpus)) return;
  }
  ::setenv("OMP_WAIT_POLICY", "passive", 1);
  ::execv("/proc/self/exe", argv);  // libgomp reads its environment again at load
  // exec failed (no /proc): run with libgomp's defaults
}

}  // namespace lfdem
