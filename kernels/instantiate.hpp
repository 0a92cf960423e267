#pragma once
// The one instantiation list of the kernels. A kernel header writes its explicit-instantiation
// signatures once, as a macro SIGS(X, E, D) whose every line starts with X (`X template ...;`),
// then declares them with LFDEM_INSTANTIATE(SIGS, extern) (callers do not instantiate the
// templates themselves); its .cpp defines them with LFDEM_INSTANTIATE(SIGS, ) (empty X). The
// list: every execution space the kernels are built for (the default one and, where it is a
// different one, Kokkos::Serial, see LFDEM_SERIAL_DIFFERENT in kernels/types.hpp) times the
// dimensions 2 and 3.
#include "kernels/types.hpp"

#define LFDEM_INSTANTIATE_DEFAULT_(SIGS, X) \
  SIGS(X, Kokkos::DefaultExecutionSpace, 2) SIGS(X, Kokkos::DefaultExecutionSpace, 3)
#ifdef LFDEM_SERIAL_DIFFERENT
#define LFDEM_INSTANTIATE(SIGS, X) \
  LFDEM_INSTANTIATE_DEFAULT_(SIGS, X) SIGS(X, Kokkos::Serial, 2) SIGS(X, Kokkos::Serial, 3)
#else
#define LFDEM_INSTANTIATE(SIGS, X) LFDEM_INSTANTIATE_DEFAULT_(SIGS, X)
#endif
