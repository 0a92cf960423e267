// Explicit instantiations of the stresslet reduction (kernels/stress.hpp).
#include "kernels/stress.hpp"

namespace lfdem {
LFDEM_INSTANTIATE(LFDEM_STRESS_SIGNATURES, )
}  // namespace lfdem
