// kp_kernel_timer: a tiny Kokkos Tools library that times every parallel_for / reduce / scan
// by its label (wall time from begin to end hook, so on host backends it includes the fork,
// the work, the imbalance and the join of each region). Plain C++, no Kokkos headers; loaded by
//   KOKKOS_PROFILE_LIBRARY=/path/libkp_kernel_timer.so   (Kokkos 3.x)
//   KOKKOS_TOOLS_LIBS=/path/libkp_kernel_timer.so        (Kokkos 4.x)
// At finalize it writes to $LFDEM_KP_CSV (default stderr, '# kp_kernel_timer' lines):
//   kind,label,calls,total_s,mean_us
// sorted by total time; the last row, kind "all", is the sum over every region (time inside
// regions; the rest of a run is serial host code, allocation, I/O). What it is for: counting
// the regions per step and seeing which ones get slower, not faster, on more threads
// (perf/README.md "Regions per step").
#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <string>
#include <vector>

namespace {
using Clock = std::chrono::steady_clock;
struct Stat {
  long long calls = 0;
  double total = 0;
};
std::map<std::string, Stat> g_stat;  // "kind label" -> stat
struct Open {
  std::string key;
  Clock::time_point t0;
};
std::vector<Open> g_open;  // indexed by kernel id

void begin(const char* kind, const char* name, uint64_t* kid) {
  *kid = g_open.size();
  g_open.push_back({std::string(kind) + "," + (name ? name : "(unnamed)"), Clock::now()});
}
void end(uint64_t kid) {
  if (kid >= g_open.size()) return;
  const double dt = std::chrono::duration<double>(Clock::now() - g_open[kid].t0).count();
  Stat& s = g_stat[g_open[kid].key];
  ++s.calls;
  s.total += dt;
  if (kid + 1 == g_open.size()) g_open.pop_back();  // kernels do not overlap on host backends
}
}  // namespace

extern "C" {
void kokkosp_init_library(const int, const uint64_t, const uint32_t, void*) {}
void kokkosp_begin_parallel_for(const char* name, uint32_t, uint64_t* kid) { begin("for", name, kid); }
void kokkosp_end_parallel_for(uint64_t kid) { end(kid); }
void kokkosp_begin_parallel_reduce(const char* name, uint32_t, uint64_t* kid) { begin("reduce", name, kid); }
void kokkosp_end_parallel_reduce(uint64_t kid) { end(kid); }
void kokkosp_begin_parallel_scan(const char* name, uint32_t, uint64_t* kid) { begin("scan", name, kid); }
void kokkosp_end_parallel_scan(uint64_t kid) { end(kid); }
void kokkosp_finalize_library() {
  std::vector<std::pair<std::string, Stat>> v(g_stat.begin(), g_stat.end());
  std::sort(v.begin(), v.end(), [](const auto& a, const auto& b) { return a.second.total > b.second.total; });
  const char* path = std::getenv("LFDEM_KP_CSV");
  FILE* f = path ? std::fopen(path, "w") : stderr;
  if (!f) f = stderr;
  const char* pre = f == stderr ? "# kp_kernel_timer " : "";
  std::fprintf(f, "%skind,label,calls,total_s,mean_us\n", pre);
  Stat all;
  for (const auto& [k, s] : v) {
    std::fprintf(f, "%s%s,%lld,%.6f,%.3f\n", pre, k.c_str(), s.calls, s.total, 1e6 * s.total / s.calls);
    all.calls += s.calls;
    all.total += s.total;
  }
  std::fprintf(f, "%sall,(every region),%lld,%.6f,%.3f\n", pre, all.calls, all.total,
               all.calls ? 1e6 * all.total / all.calls : 0.0);
  if (f != stderr) std::fclose(f);
}
}
