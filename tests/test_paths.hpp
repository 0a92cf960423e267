#pragma once
// Where the tests find their data and the `lfdem` binary: the paths CMake compiled in, unless
// the environment names others (a build copied to another machine, e.g. by
// scripts/gpu-check.sh, where the checkout and shared/ sit elsewhere):
//   LFDEM_TEST_SHARED_DIR   shared/ (cases/, reference/)      default: LFDEM_SHARED_DIR
//   LFDEM_TEST_SOURCE_DIR   the checkout (scenes/)             default: LFDEM_SOURCE_DIR
//   LFDEM_TEST_BINARY       the lfdem executable               default: LFDEM_BINARY
#include <cstdlib>
#include <string>

namespace lfdem_test {
inline std::string env_or(const char* name, const char* fallback) {
  const char* v = std::getenv(name);
  return v && *v ? std::string(v) : std::string(fallback);
}
inline std::string shared_dir() { return env_or("LFDEM_TEST_SHARED_DIR", LFDEM_SHARED_DIR); }
inline std::string source_dir() { return env_or("LFDEM_TEST_SOURCE_DIR", LFDEM_SOURCE_DIR); }
#ifdef LFDEM_BINARY
inline std::string lfdem_binary() { return env_or("LFDEM_TEST_BINARY", LFDEM_BINARY); }
#endif
}  // namespace lfdem_test
