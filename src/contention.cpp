// Threads that follow the machine's load (see contention.hpp).
#include "src/contention.hpp"

#include <dirent.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>

namespace lfdem {

int usable_cpus() {
  cpu_set_t s;
  if (sched_getaffinity(0, sizeof s, &s) == 0) return CPU_COUNT(&s);
  long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? (int)n : 1;
}

int parse_loadavg_running(const char* text) {
  if (!text) return -1;
  double a, b, c;
  int run = -1, total = -1;
  if (std::sscanf(text, "%lf %lf %lf %d/%d", &a, &b, &c, &run, &total) != 5) return -1;
  return run >= 0 ? run : -1;
}

namespace {
int machine_runnable() {
  if (FILE* f = std::fopen("/proc/loadavg", "r")) {
    char buf[128] = {0};
    const bool ok = std::fgets(buf, sizeof buf, f) != nullptr;
    std::fclose(f);
    if (ok) {
      const int r = parse_loadavg_running(buf);
      if (r >= 0) return r;
    }
  }
  if (FILE* f = std::fopen("/proc/stat", "r")) {
    char line[256];
    int r = -1;
    while (std::fgets(line, sizeof line, f))
      if (std::sscanf(line, "procs_running %d", &r) == 1) break;
    std::fclose(f);
    return r;
  }
  return -1;
}
// this process's threads in state R (running or runnable), the calling one included
int own_runnable() {
  DIR* d = ::opendir("/proc/self/task");
  if (!d) return -1;
  int n = 0;
  while (dirent* e = ::readdir(d)) {
    if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
    char path[64];
    std::snprintf(path, sizeof path, "/proc/self/task/%s/stat", e->d_name);
    FILE* f = std::fopen(path, "r");
    if (!f) continue;
    char buf[512];
    const size_t len = std::fread(buf, 1, sizeof buf - 1, f);
    std::fclose(f);
    buf[len] = 0;
    // "tid (comm) S ...": the state follows the last ')' (comm may hold spaces or parentheses)
    const char* p = std::strrchr(buf, ')');
    if (p && p[1] == ' ' && p[2] == 'R') ++n;
  }
  ::closedir(d);
  return n;
}
}  // namespace

int other_runnable_now() {
  const int all = machine_runnable();
  const int own = own_runnable();
  if (all < 0 || own < 0) return -1;
  return std::max(0, all - own);
}

ThreadAdapter::ThreadAdapter(int cpus, int threads, bool start_single, double t0)
    : cpus_(std::max(1, cpus)), threads_(std::max(1, threads)), single_(start_single && threads > 1),
      since_(t0), next_(t0) {}

int ThreadAdapter::median_other() const {
  if (win_.empty()) return -1;
  std::vector<int> v = win_;
  std::nth_element(v.begin(), v.begin() + v.size() / 2, v.end());
  return v[v.size() / 2];
}

bool ThreadAdapter::sample(double t, int other) {
  next_ = t + kIntervalS;
  if (threads_ < 2 || other < 0) return single_;
  win_.push_back(other);
  if ((int)win_.size() > kWindow) win_.erase(win_.begin());
  if ((int)win_.size() < kWindow) return single_;
  const int free_cores = cpus_ - median_other();
  if (!single_) {
    if (free_cores <= 1 && free_cores < threads_ && t - since_ >= kMinMultiS) {
      // a return to all threads undone within 2 s: the load flickers, so stay longer on one
      // thread next time; a return that held resets the dwell
      if (last_return_ > -1e299)
        dwell_single_ = t - last_return_ < 2.0 ? std::min(kMaxSingleS, 2 * dwell_single_) : kMinSingleS;
      single_ = true;
      since_ = t;
      ++switches_;
      win_.clear();
    }
  } else if (free_cores >= threads_ && t - since_ >= dwell_single_) {
    single_ = false;
    since_ = t;
    last_return_ = t;
    ++switches_;
    win_.clear();
  }
  return single_;
}

}  // namespace lfdem
