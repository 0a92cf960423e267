// Explicit instantiations of the stresslet reduction (kernels/stress.hpp).
#include "kernels/stress.hpp"

namespace lfdem {
#define LFDEM_STRESS_INST(E, D)                                                              \
  template StressSums stress_sums<E, D>(const ResistanceOperator<E, D>&,                     \
                                        const MultiVec<E::memory_space>&, int,               \
                                        const StressColumn[2], const Vec3View<E::memory_space>&, \
                                        const Vec3View<E::memory_space>&);
LFDEM_STRESS_INST(Kokkos::DefaultExecutionSpace, 2)
LFDEM_STRESS_INST(Kokkos::DefaultExecutionSpace, 3)
#ifdef LFDEM_SERIAL_DIFFERENT
LFDEM_STRESS_INST(Kokkos::Serial, 2)
LFDEM_STRESS_INST(Kokkos::Serial, 3)
#endif
#undef LFDEM_STRESS_INST
}  // namespace lfdem
