// Explicit instantiations of the neighbour list for the default execution space and Serial.
#include "kernels/neighbor_list.hpp"

namespace lfdem {
#define LFDEM_NL_INST(E, D)                                                                  \
  template class NeighborList<E, D>;                                                         \
  template void update_pair_geometry<E, D>(const Particles<E::memory_space>&, const Box&,    \
                                           const PairTable<E::memory_space>&);
LFDEM_NL_INST(Kokkos::DefaultExecutionSpace, 2)
LFDEM_NL_INST(Kokkos::DefaultExecutionSpace, 3)
#ifdef LFDEM_SERIAL_DIFFERENT
LFDEM_NL_INST(Kokkos::Serial, 2)
LFDEM_NL_INST(Kokkos::Serial, 3)
#endif
#undef LFDEM_NL_INST
}  // namespace lfdem
