// OpenMP environment defaults (see omp_env.hpp).
#include "src/omp_env.hpp"

#include <unistd.h>

#include <cstdlib>

namespace lfdem {

void apply_omp_env_defaults(int argc, char** argv) {
  (void)argc;
  if (std::getenv("LFDEM_OMP_ENV")) return;  // second start, or the user opted out
  ::setenv("LFDEM_OMP_ENV", "1", 1);
  if (!std::getenv("OMP_PROC_BIND")) ::setenv("OMP_PROC_BIND", "false", 1);  // read by Kokkos later
  if (std::getenv("OMP_WAIT_POLICY") || std::getenv("GOMP_SPINCOUNT")) return;
  ::setenv("OMP_WAIT_POLICY", "passive", 1);
  ::execv("/proc/self/exe", argv);  // libgomp re-reads its environment at load
  // exec failed (no /proc): run with libgomp's defaults
}

}  // namespace lfdem
