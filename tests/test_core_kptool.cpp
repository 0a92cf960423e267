// perf/tools/kp_copy_counter.cpp, the Kokkos Tools library of the GPU run (scripts/gpu-check.sh):
// loaded here with dlopen and driven through its Kokkos Tools entry points by hand, the counts
// it writes at finalize are checked (regions, cross-space copies vs fills, per-region entries).
#include <catch2/catch_test_macros.hpp>

#ifdef LFDEM_KP_COPY_COUNTER
#include <dlfcn.h>
#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <set>
#include <string>

#include "tests/test_paths.hpp"

namespace {
struct SpaceHandle {
  char name[64];
};
SpaceHandle space(const char* n) {
  SpaceHandle h{};
  std::strncpy(h.name, n, sizeof h.name - 1);
  return h;
}
}  // namespace

TEST_CASE("kp_copy_counter: deep-copy bytes between spaces per region, fills apart", "[core][tools]") {
  // LFDEM_TEST_KP_LIB: the library where the build runs elsewhere (scripts/gpu-check.sh)
  const std::string lib = lfdem_test::env_or("LFDEM_TEST_KP_LIB", LFDEM_KP_COPY_COUNTER);
  void* h = ::dlopen(lib.c_str(), RTLD_NOW | RTLD_LOCAL);
  INFO(lib << ": " << (h ? "" : ::dlerror()));
  REQUIRE(h != nullptr);
  using Push = void (*)(const char*);
  using Pop = void (*)();
  using Copy = void (*)(SpaceHandle, const char*, const void*, SpaceHandle, const char*, const void*, uint64_t);
  using Alloc = void (*)(SpaceHandle, const char*, const void*, uint64_t);
  using Fin = void (*)();
  auto push = reinterpret_cast<Push>(::dlsym(h, "kokkosp_push_profile_region"));
  auto pop = reinterpret_cast<Pop>(::dlsym(h, "kokkosp_pop_profile_region"));
  auto copy = reinterpret_cast<Copy>(::dlsym(h, "kokkosp_begin_deep_copy"));
  auto alloc = reinterpret_cast<Alloc>(::dlsym(h, "kokkosp_allocate_data"));
  auto dealloc = reinterpret_cast<Alloc>(::dlsym(h, "kokkosp_deallocate_data"));
  auto fin = reinterpret_cast<Fin>(::dlsym(h, "kokkosp_finalize_library"));
  REQUIRE(push);
  REQUIRE(pop);
  REQUIRE(copy);
  REQUIRE(alloc);
  REQUIRE(dealloc);
  REQUIRE(fin);
  const SpaceHandle dev = space("Cuda"), host = space("Host");
  int a[4], b[4];
  alloc(dev, "x", a, 1000);
  alloc(dev, "y", b, 500);
  dealloc(dev, "y", b, 500);
  alloc(dev, "z", b, 200);  // peak 1500, total 1700
  push("lfdem::step");
  copy(dev, "x", a, host, "hx", b, 800);        // host -> device, a particle array
  copy(host, "Scalar", b, dev, "red", a, 16);   // device -> host, a reduction
  copy(dev, "x", a, host, "Scalar", b, 8000);   // deep_copy(view, value): a fill
  copy(dev, "bk", b, dev, "x", a, 4000);        // device -> device
  pop();
  push("lfdem::step");
  push("inner");
  copy(host, "Scalar", b, dev, "red", a, 16);
  pop();
  pop();
  copy(dev, "x", a, host, "hx", b, 1000);       // outside any region
  copy(dev, "x", a, dev, "x", a, 64);           // a view onto itself: not a copy
  const char* tmp = std::getenv("TMPDIR");
  const std::string csv = std::string(tmp && *tmp ? tmp : "/tmp") + "/kp_copy_counter_test_" +
                          std::to_string((long)::getpid()) + ".csv";
  ::setenv("LFDEM_KP_CSV", csv.c_str(), 1);
  fin();
  ::unsetenv("LFDEM_KP_CSV");
  std::ifstream in(csv);
  REQUIRE(in.good());
  std::set<std::string> rows;
  std::string line;
  std::getline(in, line);
  CHECK(line == "kind,region,entries,dst_space,src_space,copies,bytes,max_bytes");
  while (std::getline(in, line)) rows.insert(line);
  std::string all;
  for (const auto& r : rows) all += r + "\n";
  INFO(all);
  CHECK(rows.count("copy,lfdem::step,2,Cuda,Host,1,800,800"));
  CHECK(rows.count("copy,lfdem::step,2,Host,Cuda,2,32,16"));
  CHECK(rows.count("copy,lfdem::step,2,Cuda,Cuda,1,4000,4000"));
  CHECK(rows.count("fill,lfdem::step,2,Cuda,Host,1,8000,8000"));
  CHECK(rows.count("copy,inner,1,Host,Cuda,1,16,16"));
  CHECK(rows.count("copy,(all),1,Cuda,Host,2,1800,1000"));
  CHECK(rows.count("alloc,(all),1,Cuda,,3,1700,1500"));
  CHECK(rows.count("copy,(all),1,Host,Cuda,2,32,16"));
  CHECK(rows.count("copy,(all),1,Cuda,Cuda,1,4000,4000"));
  CHECK(rows.count("fill,(all),1,Cuda,Host,1,8000,8000"));
  CHECK(rows.size() == 10);
  std::remove(csv.c_str());
  ::dlclose(h);
}
#endif
