// Explicit instantiations of the neighbour list for the default execution space and Serial.
#include "kernels/neighbor_list.hpp"

namespace lfdem {
LFDEM_INSTANTIATE(LFDEM_NL_SIGNATURES, )
}  // namespace lfdem
