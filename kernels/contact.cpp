// Explicit instantiations of the contact kernels.
#include "kernels/contact.hpp"

namespace lfdem {
#define LFDEM_CONTACT_INST(E, D)                                                               \
  template void tangential_increment<E, D>(                                                    \
      const PairTable<E::memory_space>&, const Particles<E::memory_space>&,                    \
      const ContactHistory<E::memory_space>&, const Vec3View<E::memory_space>&,                \
      const Vec3View<E::memory_space>&, double, double, const Box&, const ContactParams&);     \
  template void coulomb_update<E, D>(const PairTable<E::memory_space>&,                        \
                                     const Particles<E::memory_space>&,                        \
                                     const ContactHistory<E::memory_space>&,                   \
                                     const ContactParams&);                                    \
  template void contact_spring_forces<E, D>(                                                   \
      const PairTable<E::memory_space>&, const Particles<E::memory_space>&,                    \
      const ContactHistory<E::memory_space>&, const ContactParams&,                            \
      const PairForces<E::memory_space>&);                                                     \
  template void gather_pair_forces<E, D>(                                                      \
      const PairTable<E::memory_space>&, const Vec3View<E::memory_space>&,                     \
      const Vec3View<E::memory_space>&, const Vec3View<E::memory_space>&,                      \
      const Vec3View<E::memory_space>&, const Vec3View<E::memory_space>&, bool);
LFDEM_CONTACT_INST(Kokkos::DefaultExecutionSpace, 2)
LFDEM_CONTACT_INST(Kokkos::DefaultExecutionSpace, 3)
#ifdef LFDEM_SERIAL_DIFFERENT
LFDEM_CONTACT_INST(Kokkos::Serial, 2)
LFDEM_CONTACT_INST(Kokkos::Serial, 3)
#endif
#undef LFDEM_CONTACT_INST
}  // namespace lfdem
