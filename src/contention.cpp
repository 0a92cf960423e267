// Threads that follow the machine's load (see contention.hpp).
#include "src/contention.hpp"

#include <dirent.h>
#include <sched.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>

namespace lfdem {

int usable_cpus() {
  cpu_set_t s;
  if (sched_getaffinity(0, sizeof s, &s) == 0) return CPU_COUNT(&s);
  long n = ::sysconf(_SC_NPROCESSORS_ONLN);
  return n > 0 ? (int)n : 1;
}

bool parse_cpu_stat_line(const char* line, int& cpu, double& idle, double& total) {
  // "cpuN user nice system idle iowait irq softirq steal [guest guest_nice]" (ticks); guest
  // time is already in user. Idle = idle + iowait.
  if (!line || std::strncmp(line, "cpu", 3) != 0 || line[3] < '0' || line[3] > '9') return false;
  unsigned long long v[8] = {0};
  int n = -1;
  if (std::sscanf(line + 3, "%d %llu %llu %llu %llu %llu %llu %llu %llu", &n, &v[0], &v[1], &v[2], &v[3], &v[4],
                  &v[5], &v[6], &v[7]) < 5)
    return false;
  cpu = n;
  idle = (double)(v[3] + v[4]);
  total = 0;
  for (auto x : v) total += (double)x;
  return true;
}

bool parse_schedstat(const char* text, double& run_ns, double& wait_ns) {
  unsigned long long r = 0, w = 0;
  if (!text || std::sscanf(text, "%llu %llu", &r, &w) != 2) return false;
  run_ns = (double)r;
  wait_ns = (double)w;
  return true;
}

double monotonic_s() {
  timespec ts;
  ::clock_gettime(CLOCK_MONOTONIC, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

LoadSample read_load_sample() {
  LoadSample s;
  s.t = monotonic_s();
  cpu_set_t mask;
  const bool have_mask = sched_getaffinity(0, sizeof mask, &mask) == 0;
  if (FILE* f = std::fopen("/proc/stat", "r")) {
    char line[512];
    while (std::fgets(line, sizeof line, f)) {
      if (std::strncmp(line, "cpu", 3) != 0) break;  // the cpu lines come first
      int c;
      double idle, total;
      if (!parse_cpu_stat_line(line, c, idle, total)) continue;
      if (have_mask && (c < 0 || c >= CPU_SETSIZE || !CPU_ISSET(c, &mask))) continue;
      s.idle_ticks += idle;
      s.total_ticks += total;
      ++s.cpus;
    }
    std::fclose(f);
  }
  DIR* d = ::opendir("/proc/self/task");
  if (!d || s.cpus == 0) {
    if (d) ::closedir(d);
    return s;
  }
  int tasks = 0;
  while (dirent* e = ::readdir(d)) {
    if (e->d_name[0] < '0' || e->d_name[0] > '9') continue;
    char path[96];
    std::snprintf(path, sizeof path, "/proc/self/task/%s/schedstat", e->d_name);
    FILE* f = std::fopen(path, "r");
    if (!f) continue;
    char buf[128] = {0};
    const bool got = std::fgets(buf, sizeof buf, f) != nullptr;
    std::fclose(f);
    double r, w;
    if (got && parse_schedstat(buf, r, w)) {
      s.run_ns += r;
      s.wait_ns += w;
      ++tasks;
    }
  }
  ::closedir(d);
  s.ok = tasks > 0;
  return s;
}

LoadWindow load_between(const LoadSample& a, const LoadSample& b) {
  LoadWindow w;
  const double dt = b.t - a.t, dtot = b.total_ticks - a.total_ticks;
  if (!a.ok || !b.ok || !(dt > 0) || !(dtot > 0) || a.cpus != b.cpus || b.cpus <= 0) return w;
  // counters of threads that ended in between are gone: never below zero
  w.running = std::max(0.0, 1e-9 * (b.run_ns - a.run_ns) / dt);
  w.waiting = std::max(0.0, 1e-9 * (b.wait_ns - a.wait_ns) / dt);
  w.idle = std::max(0.0, b.cpus * (b.idle_ticks - a.idle_ticks) / dtot);
  w.ok = true;
  return w;
}

LoadSample modelled_sample(const LoadSample& prev, double dt, int threads, bool single, double other, int cpus) {
  LoadSample s = prev;
  s.ok = true;
  s.cpus = std::max(1, cpus);
  s.t = prev.t + dt;
  const double ours = single ? 1.0 : (double)std::max(1, threads);
  const double runnable = ours + std::max(0.0, other);
  const double share = std::min(1.0, s.cpus / runnable);  // of a core, per runnable thread
  s.run_ns += 1e9 * dt * ours * share;
  s.wait_ns += 1e9 * dt * ours * (1 - share);
  const double ticks = 100 * dt;  // per CPU (USER_HZ)
  s.total_ticks += ticks * s.cpus;
  s.idle_ticks += ticks * std::max(0.0, s.cpus - runnable * share);
  return s;
}

ThreadAdapter::ThreadAdapter(int threads, bool start_single, double t0)
    : threads_(std::max(1, threads)), single_(start_single && threads > 1), since_(t0), next_(t0) {}

bool ThreadAdapter::sample(const LoadSample& s) {
  next_ = s.t + kIntervalS;
  if (threads_ < 2 || !s.ok) return single_;
  win_.push_back(s);
  if ((int)win_.size() > kWindow + 1) win_.pop_front();
  if ((int)win_.size() < kWindow + 1) return single_;
  const LoadWindow w = load_between(win_.front(), win_.back());
  if (!w.ok) return single_;
  last_ = w;
  const double t = s.t;
  bool to = single_;
  if (!single_) {
    if (w.waiting >= 0.3 && w.running <= 1.65 && w.running < threads_ - 0.3 && t - since_ >= kMinMultiS) {
      // a return to all threads undone within 2 s: the load flickers, so stay longer on one
      // thread next time; a return that held resets the dwell
      if (returned_)
        dwell_single_ = t - last_return_ < 2.0 ? std::min(kMaxSingleS, 2 * dwell_single_) : kMinSingleS;
      to = true;
    }
  } else if (w.idle >= threads_ - 1.3 && t - since_ >= dwell_single_) {
    to = false;
    last_return_ = t;
    returned_ = true;
  }
  if (to != single_) {
    single_ = to;
    since_ = t;
    ++switches_;
    win_.clear();
    win_.push_back(s);  // the next window starts here, in the new mode
  }
  return single_;
}

}  // namespace lfdem
