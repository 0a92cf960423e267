#pragma once
// The backend under test. ctest runs the engine tests once per backend configuration
// (tests/CMakeLists.txt, lfdem_add_backend_tests): `serial`, `openmp1`, `openmp2`, `openmp4`
// where the default execution space is OpenMP, `cuda` where it is CUDA. The configuration
// reaches the tests in LFDEM_TEST_BACKEND:
//   serial        Kokkos::Serial, SimParams::backend = "serial"
//   openmp<N>     the default execution space (OpenMP) on N threads (ctest also sets
//                 OMP_NUM_THREADS and KOKKOS_NUM_THREADS to N), SimParams::backend = "default"
//   cuda, hip...  the default execution space (a device; the name is Kokkos' name, lower case)
//   unset, ""     "default": the default execution space, any thread count (a direct run of
//                 build/tests/lfdem_tests)
// A test written once for every backend:
//   BACKEND_TEST_CASE("what it checks", "[hydro]") {   // adds the tag [per_backend]
//     using Mem = typename Exec::memory_space;          // Exec: the backend under test
//     ...
//   }
// and a simulation on it: lfdem::SimParams p = lfdem_test::backend_params(); or
// lfdem_test::use_backend(p). Elsewhere on_backend(f) calls f(Exec()) with the backend's space.
// The body of a BACKEND_TEST_CASE is a named function template, so KOKKOS_LAMBDAs may be
// written in it (nvcc allows no extended lambda inside a generic lambda: on_backend's f must
// only call functions).
#include <Kokkos_Core.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cctype>
#include <cstdlib>
#include <string>

#include "src/params.hpp"

namespace lfdem_test {

inline std::string backend_name() {
  const char* v = std::getenv("LFDEM_TEST_BACKEND");
  return v && *v ? std::string(v) : std::string("default");
}
inline bool backend_is_serial() { return backend_name() == "serial"; }

// N of "openmp<N>" (the thread count the configuration asks for); 0 for any other backend
inline int backend_threads() {
  const std::string b = backend_name();
  size_t k = b.size();
  while (k > 0 && std::isdigit((unsigned char)b[k - 1])) --k;
  return k < b.size() && b.compare(0, k, "openmp") == 0 ? std::atoi(b.c_str() + k) : 0;
}

// Empty when this build can run the backend under test, else why not (tests/test_main.cpp
// refuses to start with it).
inline std::string backend_error() {
  const std::string b = backend_name();
  if (b == "default") return "";
  if (b == "serial") {
#if defined(KOKKOS_ENABLE_SERIAL)
    return "";
#else
    return "LFDEM_TEST_BACKEND=serial, but Kokkos was built without the Serial backend";
#endif
  }
  std::string dflt = Kokkos::DefaultExecutionSpace::name();
  for (char& c : dflt) c = (char)std::tolower((unsigned char)c);
  std::string base = b;
  while (!base.empty() && std::isdigit((unsigned char)base.back())) base.pop_back();
  if (base != dflt)
    return "LFDEM_TEST_BACKEND=" + b + " is not \"serial\", \"default\" or this build's default execution space \"" +
           dflt + "\" (with a thread count for openmp: openmp2)";
  if (base == "openmp" && backend_threads() < 1) return "LFDEM_TEST_BACKEND=" + b + ": give openmp a thread count";
  return "";
}

// SimParams::backend of the backend under test
inline const char* sim_backend() { return backend_is_serial() ? "serial" : "default"; }
inline lfdem::SimParams& use_backend(lfdem::SimParams& p) {
  p.backend = sim_backend();
  return p;
}
inline lfdem::SimParams backend_params() {
  lfdem::SimParams p;
  return use_backend(p);
}

// f(Exec()) with the execution space of the backend under test.
template <class F>
void on_backend(F&& f) {
#if defined(KOKKOS_ENABLE_SERIAL)
  if (backend_is_serial()) {
    f(Kokkos::Serial());
    return;
  }
#endif
  f(Kokkos::DefaultExecutionSpace());
}

}  // namespace lfdem_test

#define LFDEM_TEST_CAT2(a, b) a##b
#define LFDEM_TEST_CAT(a, b) LFDEM_TEST_CAT2(a, b)
#define LFDEM_BACKEND_TEST_CASE_IMPL(fn, name, tags)                                               \
  template <class Exec>                                                                            \
  static void fn();                                                                                \
  TEST_CASE(name, tags "[per_backend]") {                                                          \
    INFO("backend under test: " << lfdem_test::backend_name());                                    \
    lfdem_test::on_backend([](auto space) { fn<decltype(space)>(); });                              \
  }                                                                                                \
  template <class Exec>                                                                            \
  static void fn()
#define BACKEND_TEST_CASE(name, tags) \
  LFDEM_BACKEND_TEST_CASE_IMPL(LFDEM_TEST_CAT(lfdem_backend_test_, __COUNTER__), name, tags)
