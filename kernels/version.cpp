// Build information of the kernels library.
#include <Kokkos_Core.hpp>
#include <string>

namespace lfdem {
std::string kokkos_configuration_summary() {
  std::string s = "Kokkos " + std::to_string(KOKKOS_VERSION / 10000) + "." +
                  std::to_string((KOKKOS_VERSION / 100) % 100) + "." +
                  std::to_string(KOKKOS_VERSION % 100) + ", default execution space " +
                  Kokkos::DefaultExecutionSpace::name();
  return s;
}
}  // namespace lfdem
