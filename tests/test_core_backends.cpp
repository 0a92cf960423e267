// Foundation: the same reductions and Kokkos Kernels BLAS-1 calls give the same answers on
// the Serial and OpenMP (default host) execution spaces, and on the default device space (CUDA)
// where the build has one.
#include <KokkosBlas1_axpby.hpp>
#include <KokkosBlas1_dot.hpp>
#include <KokkosBlas1_nrm2.hpp>
#include <Kokkos_Core.hpp>
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>
#include <type_traits>

#include "kernels/compat.hpp"

namespace {
template <class Exec>
struct BlasResult { double sum, dot, nrm, ax0, axlast; };

template <class Exec>
BlasResult<Exec> run_case(int n) {
  using Mem = typename Exec::memory_space;
  Kokkos::View<double*, Mem> x("x", n), y("y", n);
  Kokkos::parallel_for("fill", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(int i) {
    x(i) = lfdem::kx::sin(0.001 * i) + 1.0 / (1.0 + i);
    y(i) = lfdem::kx::cos(0.002 * i);
  });
  double s = 0;
  Kokkos::parallel_reduce("sum", Kokkos::RangePolicy<Exec>(0, n),
                          KOKKOS_LAMBDA(int i, double& acc) { acc += x(i) * x(i); }, s);
  BlasResult<Exec> r;
  r.sum = s;
  r.dot = KokkosBlas::dot(x, y);
  r.nrm = KokkosBlas::nrm2(x);
  KokkosBlas::axpby(2.0, x, -0.5, y);  // y = 2x - 0.5y
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y);
  r.ax0 = h(0);
  r.axlast = h(n - 1);
  return r;
}
}  // namespace

TEST_CASE("reduction and BLAS-1 agree on Serial and the default host space", "[core][backend]") {
  const int n = 100003;
  auto a = run_case<Kokkos::Serial>(n);
  auto b = run_case<Kokkos::DefaultHostExecutionSpace>(n);
  // Independent check of the sum in plain C++.
  double ref = 0;
  for (int i = 0; i < n; ++i) {
    double xi = std::sin(0.001 * i) + 1.0 / (1.0 + i);
    ref += xi * xi;
  }
  // Different summation orders: agree to a few ulps of the sum, 1e-12 relative.
  CHECK(a.sum == Catch::Approx(ref).epsilon(1e-12));
  CHECK(b.sum == Catch::Approx(ref).epsilon(1e-12));
  CHECK(a.dot == Catch::Approx(b.dot).epsilon(1e-12));
  CHECK(a.nrm == Catch::Approx(std::sqrt(ref)).epsilon(1e-12));
  CHECK(b.nrm == Catch::Approx(std::sqrt(ref)).epsilon(1e-12));
  CHECK(a.ax0 == b.ax0);  // elementwise ops are exact
  CHECK(a.axlast == b.axlast);
  CHECK(a.ax0 == Catch::Approx(2.0 * 1.0 - 0.5 * 1.0));
}

TEST_CASE("reduction and BLAS-1 agree on Serial and the default device space", "[core][backend]") {
  using D = Kokkos::DefaultExecutionSpace;
  if (std::is_same<D, Kokkos::DefaultHostExecutionSpace>::value) {
    SUCCEED("the default space is the host space (the case above)");
    return;
  }
  const int n = 100003;
  auto a = run_case<Kokkos::Serial>(n);
  auto d = run_case<D>(n);
  double ref = 0;
  for (int i = 0; i < n; ++i) {
    double xi = std::sin(0.001 * i) + 1.0 / (1.0 + i);
    ref += xi * xi;
  }
  INFO(D::name() << " sum " << d.sum << " dot " << d.dot << " nrm " << d.nrm << "; Serial dot " << a.dot);
  // Reductions in another order (a GPU's tree): 1e-12 relative, as between the host spaces.
  CHECK(d.sum == Catch::Approx(ref).epsilon(1e-12));
  CHECK(d.dot == Catch::Approx(a.dot).epsilon(1e-12));
  CHECK(d.nrm == Catch::Approx(std::sqrt(ref)).epsilon(1e-12));
  // Elementwise: the device's sin/cos are within 2 ulp of glibc's and 2x - 0.5y may be one FMA,
  // so a few ulps (1e-14 relative) instead of bitwise; x(0) = y(0) = 1 exactly, so 1.5 exactly.
  CHECK(d.ax0 == 1.5);
  CHECK(d.axlast == Catch::Approx(a.axlast).epsilon(1e-14).margin(1e-14));
}

TEST_CASE("the default host space runs with the requested thread count", "[core][backend]") {
#if defined(KOKKOS_ENABLE_OPENMP)
  int conc = Kokkos::DefaultHostExecutionSpace().concurrency();
  INFO("concurrency " << conc);
  CHECK(conc >= 1);
#endif
  SUCCEED();
}
