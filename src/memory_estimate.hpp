#pragma once
// A run's memory before anything is allocated: an estimate from N, dimension, phi and the
// interaction range (the neighbour count per particle), calibrated on measured peak resident
// sizes (see memory_estimate.cpp). `lfdem scene` prints it; `lfdem run` refuses a scene whose
// estimate exceeds the memory available (MemAvailable of /proc/meminfo) with both figures.
#include <string>

#include "src/params.hpp"

namespace lfdem {

// Estimated peak resident bytes of `lfdem run` for p on a host backend (GPU runs hold the
// same arrays in device memory).
double estimated_run_bytes(const SimParams& p);
// MemAvailable of /proc/meminfo in bytes; -1 when unknown.
long long available_memory_bytes();
// "1.5 GiB", "320 MiB"
std::string format_bytes(double b);
// InputError "<source>: the scene needs about X of memory (N = ..., ...), Y are available"
// when the estimate exceeds what is available (no check when unknown).
void check_memory(const SimParams& p, const std::string& source);

}  // namespace lfdem
