#pragma once
// Thin shim over the Kokkos versions we support (3.4 from Debian's trilinos, 4.x and 5.x on
// clusters). Kernels include this instead of reaching into Kokkos::Impl or Experimental::.
#include <Kokkos_Core.hpp>
#include <cmath>

#ifndef KOKKOS_VERSION
#error "Kokkos version macro missing"
#endif

namespace lfdem {
namespace kx {

// Math: Kokkos 3.4 has only Kokkos::Experimental::{sqrt,...}; 4.x+ has Kokkos::sqrt and friends.
#if KOKKOS_VERSION >= 40000
using Kokkos::sqrt; using Kokkos::exp; using Kokkos::log; using Kokkos::fabs;
using Kokkos::fmin; using Kokkos::fmax; using Kokkos::isfinite; using Kokkos::floor; using Kokkos::round;
using Kokkos::atan2; using Kokkos::cos; using Kokkos::sin; using Kokkos::pow; using Kokkos::tanh;
#else
// In 3.4 the std:: overloads of these are usable in device code through the CUDA math headers
// (nvcc maps ::sqrt etc. to device intrinsics), so plain wrappers suffice.
KOKKOS_INLINE_FUNCTION double sqrt(double x) { return ::sqrt(x); }
KOKKOS_INLINE_FUNCTION double exp(double x) { return ::exp(x); }
KOKKOS_INLINE_FUNCTION double log(double x) { return ::log(x); }
KOKKOS_INLINE_FUNCTION double fabs(double x) { return ::fabs(x); }
KOKKOS_INLINE_FUNCTION double fmin(double a, double b) { return ::fmin(a, b); }
KOKKOS_INLINE_FUNCTION double fmax(double a, double b) { return ::fmax(a, b); }
// x - x is 0 for finite x and NaN for +-Inf/NaN (valid without -ffast-math).
KOKKOS_INLINE_FUNCTION bool isfinite(double x) { return (x - x) == 0.0; }
KOKKOS_INLINE_FUNCTION double floor(double x) { return ::floor(x); }
KOKKOS_INLINE_FUNCTION double round(double x) { return ::round(x); }
KOKKOS_INLINE_FUNCTION double atan2(double y, double x) { return ::atan2(y, x); }
KOKKOS_INLINE_FUNCTION double cos(double x) { return ::cos(x); }
KOKKOS_INLINE_FUNCTION double sin(double x) { return ::sin(x); }
KOKKOS_INLINE_FUNCTION double pow(double x, double y) { return ::pow(x, y); }
KOKKOS_INLINE_FUNCTION double tanh(double x) { return ::tanh(x); }
#endif

// Fence with a label where the version supports one.
template <class Exec>
inline void fence(const Exec& ex, const char* label) {
#if KOKKOS_VERSION >= 30500
  ex.fence(label);
#else
  (void)label;
  ex.fence();
#endif
}
inline void fence(const char* label) {
#if KOKKOS_VERSION >= 30500
  Kokkos::fence(label);
#else
  (void)label;
  Kokkos::fence();
#endif
}

// Reference counting of View copies made on this host thread off / on (Kokkos does the same
// around its own functor copies): copies made while it is off neither count nor release.
inline void view_tracking(bool on) {
  if (on) Kokkos::Impl::shared_allocation_tracking_enable();
  else Kokkos::Impl::shared_allocation_tracking_disable();
}

KOKKOS_INLINE_FUNCTION double max(double a, double b) { return a > b ? a : b; }
KOKKOS_INLINE_FUNCTION double min(double a, double b) { return a < b ? a : b; }
KOKKOS_INLINE_FUNCTION int maxi(int a, int b) { return a > b ? a : b; }

}  // namespace kx
}  // namespace lfdem

// Custom reducers' join: Kokkos < 4 calls `join(volatile T&, const volatile T&)`;
// 4.x+ calls the non-volatile one. Define both through this macro:
//   LFDEM_REDUCER_JOIN(MyVal, dst, src) { dst.a += src.a; }
#if KOKKOS_VERSION < 40000
#define LFDEM_VOLATILE_JOIN(T, body)                                              \
  KOKKOS_INLINE_FUNCTION void join(volatile T& dst, const volatile T& src) const { \
    body                                                                         \
  }
#else
#define LFDEM_VOLATILE_JOIN(T, body)
#endif

// printf from kernels: Kokkos::printf is 4.2+; 3.4 has KOKKOS_IMPL_DO_NOT_USE_PRINTF.
#if KOKKOS_VERSION >= 40200
#define LFDEM_KPRINTF(...) Kokkos::printf(__VA_ARGS__)
#else
#define LFDEM_KPRINTF(...) printf(__VA_ARGS__)
#endif
