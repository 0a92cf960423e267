#pragma once
#include <stdexcept>
#include <string>

namespace lfdem {
// Bad user input: malformed scene/config/HDF5 file, impossible parameter. The message names
// the file, key or line and the problem.
struct InputError : std::runtime_error { using std::runtime_error::runtime_error; };
// A run that cannot continue: NaN/Inf, overlap beyond bound, CG failure, shear jamming.
// The message names what happened and at which strain; the state before the step is kept.
struct DivergenceError : std::runtime_error { using std::runtime_error::runtime_error; };
}  // namespace lfdem
