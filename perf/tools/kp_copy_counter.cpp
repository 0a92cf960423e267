// kp_copy_counter: a tiny Kokkos Tools library that counts the bytes Kokkos::deep_copy moves
// between memory spaces, per profiling region, and the bytes allocated per memory space.
// Plain C++ (no Kokkos headers: the C interface of Kokkos Tools is reproduced below), loaded by
// Kokkos at initialize from
//   KOKKOS_PROFILE_LIBRARY=/path/libkp_copy_counter.so   (Kokkos 3.x)
//   KOKKOS_TOOLS_LIBS=/path/libkp_copy_counter.so        (Kokkos 4.x)
// At finalize it writes a CSV to $LFDEM_KP_CSV (default: stderr as '# kp_copy_counter' lines):
//   kind,region,entries,dst_space,src_space,copies,bytes,max_bytes
// kind = "copy": deep copies from src_space to dst_space made while `region` was on the region
//   stack (a copy inside nested regions counts for each of them; region "(all)" counts every
//   copy of the run), entries = how often the region was entered (so bytes / entries is the
//   per-step figure when a program pushes one region per step), max_bytes = the largest copy.
// kind = "fill": deep_copy(view, value) (Kokkos reports it as a copy from a host "Scalar" or
//   "(none)"): no data crosses between spaces, counted apart.
// kind = "alloc": per memory space (dst_space), copies = allocations, bytes = their total,
//   max_bytes = the peak of the bytes allocated at one time (region "(all)").
// What it cannot see: transfers Kokkos makes without deep_copy (a parallel_reduce's result
// copied to a host scalar, a lambda's captured arguments), and UVM page migration.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <map>
#include <string>
#include <tuple>
#include <vector>

extern "C" {
struct Kokkos_Profiling_SpaceHandle {
  char name[64];
};
}

namespace {
struct Tally {
  long long copies = 0;
  unsigned long long bytes = 0, max_bytes = 0;
  void add(uint64_t b) {
    ++copies;
    bytes += b;
    if (b > max_bytes) max_bytes = b;
  }
};
using Key = std::tuple<std::string, std::string, std::string, std::string>;  // kind, region, dst, src
std::map<Key, Tally> g_tally;
std::map<std::string, long long> g_entries;  // region -> times entered
std::vector<std::string> g_stack;
struct Space {
  unsigned long long now = 0, peak = 0;
  long long allocs = 0, total = 0;
};
std::map<std::string, Space> g_alloc;

bool is_fill(const char* src_name) {
  return src_name && (!std::strcmp(src_name, "Scalar") || !std::strcmp(src_name, "(none)"));
}
}  // namespace

extern "C" {
void kokkosp_init_library(const int, const uint64_t, const uint32_t, void*) {}

void kokkosp_push_profile_region(const char* name) {
  g_stack.emplace_back(name ? name : "");
  ++g_entries[g_stack.back()];
}
void kokkosp_pop_profile_region() {
  if (!g_stack.empty()) g_stack.pop_back();
}

void kokkosp_begin_deep_copy(Kokkos_Profiling_SpaceHandle dst_handle, const char* dst_name, const void* dst_ptr,
                             Kokkos_Profiling_SpaceHandle src_handle, const char* src_name, const void* src_ptr,
                             uint64_t size) {
  (void)dst_name;
  if (dst_ptr == src_ptr && !is_fill(src_name)) return;  // a view onto itself: no copy made
  const std::string kind = is_fill(src_name) ? "fill" : "copy";
  const std::string dst = dst_handle.name, src = src_handle.name;
  g_tally[Key{kind, "(all)", dst, src}].add(size);
  for (const auto& r : g_stack) g_tally[Key{kind, r, dst, src}].add(size);
}
void kokkosp_end_deep_copy() {}

void kokkosp_allocate_data(const Kokkos_Profiling_SpaceHandle h, const char*, const void*, const uint64_t size) {
  Space& s = g_alloc[h.name];
  s.now += size;
  s.total += (long long)size;
  ++s.allocs;
  if (s.now > s.peak) s.peak = s.now;
}
void kokkosp_deallocate_data(const Kokkos_Profiling_SpaceHandle h, const char*, const void*, const uint64_t size) {
  Space& s = g_alloc[h.name];
  s.now = s.now >= size ? s.now - size : 0;
}

void kokkosp_finalize_library() {
  const char* path = std::getenv("LFDEM_KP_CSV");
  FILE* f = path && *path ? std::fopen(path, "w") : nullptr;
  if (path && *path && !f) std::fprintf(stderr, "kp_copy_counter: cannot write LFDEM_KP_CSV=%s\n", path);
  const char* pre = f ? "" : "# kp_copy_counter ";
  FILE* o = f ? f : stderr;
  std::fprintf(o, "%skind,region,entries,dst_space,src_space,copies,bytes,max_bytes\n", pre);
  for (const auto& [k, t] : g_tally) {
    const auto& [kind, region, dst, src] = k;
    const long long entries = region == "(all)" ? 1 : g_entries[region];
    std::fprintf(o, "%s%s,%s,%lld,%s,%s,%lld,%llu,%llu\n", pre, kind.c_str(), region.c_str(), entries, dst.c_str(),
                 src.c_str(), t.copies, t.bytes, t.max_bytes);
  }
  for (const auto& [name, s] : g_alloc)
    std::fprintf(o, "%salloc,(all),1,%s,,%lld,%lld,%llu\n", pre, name.c_str(), s.allocs, s.total, s.peak);
  // regions entered but without any copy inside: listed with zero copies so that "none" is visible
  for (const auto& [region, n] : g_entries) {
    bool any = false;
    for (const auto& [k, t] : g_tally)
      if (std::get<1>(k) == region && std::get<0>(k) == "copy") any = true;
    if (!any) std::fprintf(o, "%scopy,%s,%lld,,,0,0,0\n", pre, region.c_str(), n);
  }
  if (f) std::fclose(f);
}
}
