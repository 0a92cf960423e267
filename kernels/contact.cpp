// Explicit instantiations of the contact kernels.
#include "kernels/contact.hpp"

namespace lfdem {
LFDEM_INSTANTIATE(LFDEM_CONTACT_SIGNATURES, )
}  // namespace lfdem
