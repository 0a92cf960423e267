// Catch2 v3 main that owns Kokkos' lifetime. Listing (--list-*, used by catch_discover_tests)
// skips Kokkos initialisation so Kokkos' stdout warnings cannot confuse test discovery.
// First of all, the OpenMP defaults of `lfdem` (src/omp_env.hpp): on an oversubscribed machine
// the process re-executes itself once with OMP_WAIT_POLICY=passive (spinning threads of the
// many short parallel regions made one stiff test take > 6 min instead of 8 s on a loaded
// 2-core machine). Listing is unaffected (same argv, nothing printed).
#include <Kokkos_Core.hpp>
#include <catch2/catch_session.hpp>

#include <cstdio>
#include <cstdlib>
#include <cstring>

#include "src/omp_env.hpp"
#include "tests/test_backend.hpp"

int main(int argc, char* argv[]) {
  lfdem::apply_omp_env_defaults(argc, argv);
  // the decision is made: children (the `lfdem` binary some tests start) make their own
  ::unsetenv("LFDEM_OMP_ENV");
  bool listing = false;
  for (int i = 1; i < argc; ++i)
    if (std::strncmp(argv[i], "--list", 6) == 0 || std::strcmp(argv[i], "-h") == 0 ||
        std::strcmp(argv[i], "--help") == 0)
      listing = true;
  if (listing) return Catch::Session().run(argc, argv);
  Kokkos::initialize(argc, argv);
  const std::string bad = lfdem_test::backend_error();
  int rc = 2;
  if (bad.empty()) rc = Catch::Session().run(argc, argv);
  else std::fprintf(stderr, "lfdem_tests: %s\n", bad.c_str());
  Kokkos::finalize();
  return rc;
}
