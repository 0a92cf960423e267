// Explicit instantiations of the repulsion kernel.
#include "kernels/terms/repulsion.hpp"

namespace lfdem {
LFDEM_INSTANTIATE(LFDEM_REP_SIGNATURES, )
}  // namespace lfdem
