#pragma once
// How closely two execution spaces must agree in the backend-comparison tests.
//   Host backends (Serial, OpenMP): the same compiler-generated arithmetic in the same order ->
//     bitwise equal (tolerance 0).
//   A device space (CUDA): nvcc contracts a*b + c into fused multiply-adds and its exp/log/sin
//     differ from glibc's by an ulp or two, so equal there means max |a - b| <= 1e-12 max |b|
//     over the compared vector (recurrences such as the IC(0) sweeps amplify the ulps by the
//     conditioning, far below 1e-12 for the test systems).
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>

namespace lfdem_test {
template <class Exec>
constexpr bool bitwise_like_host() {
  return Kokkos::SpaceAccessibility<Exec, Kokkos::HostSpace>::accessible;
}
// relative tolerance of Exec against Serial, per the rule above
template <class Exec>
constexpr double backend_rel_tol() {
  return bitwise_like_host<Exec>() ? 0.0 : 1e-12;
}
// Running max of |a - b| and |b| over a comparison; ok() applies Exec's tolerance.
struct MaxDiff {
  double diff = 0, scale = 0;
  long unequal = 0;
  void add(double a, double b) {
    diff = std::max(diff, std::fabs(a - b));
    scale = std::max(scale, std::fabs(b));
    unequal += a != b;
  }
  template <class Exec>
  bool ok() const {
    return bitwise_like_host<Exec>() ? unequal == 0 : diff <= backend_rel_tol<Exec>() * scale;
  }
};
}  // namespace lfdem_test
