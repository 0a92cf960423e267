// Explicit instantiations of the repulsion kernel.
#include "kernels/repulsion.hpp"

namespace lfdem {
#define LFDEM_REP_INST(E, D)                                                                \
  template bool repulsive_pair_forces<E, D>(const PairTable<E::memory_space>&,              \
                                            const Particles<E::memory_space>&,              \
                                            const RepulsionParams&,                         \
                                            const Vec3View<E::memory_space>&, bool);
LFDEM_REP_INST(Kokkos::DefaultExecutionSpace, 2)
LFDEM_REP_INST(Kokkos::DefaultExecutionSpace, 3)
#ifdef LFDEM_SERIAL_DIFFERENT
LFDEM_REP_INST(Kokkos::Serial, 2)
LFDEM_REP_INST(Kokkos::Serial, 3)
#endif
#undef LFDEM_REP_INST
}  // namespace lfdem
