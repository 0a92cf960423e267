// Foundation: reductions and Kokkos Kernels BLAS-1 calls on the backend under test equal plain
// C++; they give the same answers on the Serial and OpenMP (default host) execution spaces, and
// on the default device space (CUDA) where the build has one; Kokkos runs with the thread
// count of the test configuration.
#include <KokkosBlas1_axpby.hpp>
#include <KokkosBlas1_dot.hpp>
#include <KokkosBlas1_nrm2.hpp>
#include <Kokkos_Core.hpp>
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>
#include <string>
#include <type_traits>

#include "kernels/compat.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_backend_tol.hpp"
#include "tests/test_paths.hpp"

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

// sum of x(i)^2 in plain C++ (x of run_case)
double reference_sum(int n) {
  double ref = 0;
  for (int i = 0; i < n; ++i) {
    double xi = std::sin(0.001 * i) + 1.0 / (1.0 + i);
    ref += xi * xi;
  }
  return ref;
}
}  // namespace

BACKEND_TEST_CASE("reduction and BLAS-1 on the backend under test equal plain C++", "[core]") {
  const int n = 100003;
  auto r = run_case<Exec>(n);
  const double ref = reference_sum(n);
  INFO(Exec::name() << " sum " << r.sum << " nrm " << r.nrm << " ref " << ref);
  // another summation order: a few ulps of the sum, 1e-12 relative
  CHECK(r.sum == Catch::Approx(ref).epsilon(1e-12));
  CHECK(r.nrm == Catch::Approx(std::sqrt(ref)).epsilon(1e-12));
  CHECK(r.ax0 == 1.5);  // x(0) = y(0) = 1 exactly: 2 - 0.5 (one FMA or not)
  const double xl = std::sin(0.001 * (n - 1)) + 1.0 / n, yl = std::cos(0.002 * (n - 1));
  CHECK(r.axlast == Catch::Approx(2 * xl - 0.5 * yl).epsilon(1e-14).margin(1e-14));
}

TEST_CASE("reduction and BLAS-1 agree on Serial and the default host space", "[core][backend]") {
  const int n = 100003;
  auto a = run_case<Kokkos::Serial>(n);
  auto b = run_case<Kokkos::DefaultHostExecutionSpace>(n);
  const double ref = reference_sum(n);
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
  if (std::is_same<D, Kokkos::DefaultHostExecutionSpace>::value)
    SKIP("the default space is the host space (the case above)");
  const int n = 100003;
  auto a = run_case<Kokkos::Serial>(n);
  auto d = run_case<D>(n);
  const double ref = reference_sum(n);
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

// The configuration's thread count (tests/CMakeLists.txt) is the one Kokkos runs with: openmp<N>
// on N threads, serial on Kokkos::Serial with the idle OpenMP pool on 1, a device with its host
// space beside it. (A direct run of lfdem_tests, backend "default", has no count to check.)
BACKEND_TEST_CASE("the backend under test runs with the requested thread count", "[core]") {
  const std::string b = lfdem_test::backend_name();
  const int host = (int)Kokkos::DefaultHostExecutionSpace().concurrency();
  INFO("backend " << b << ": " << Exec::name() << " concurrency " << Exec().concurrency() << ", host space "
                  << Kokkos::DefaultHostExecutionSpace::name() << " " << host << ", OMP_NUM_THREADS "
                  << lfdem_test::env_or("OMP_NUM_THREADS", "(unset)") << ", KOKKOS_NUM_THREADS "
                  << lfdem_test::env_or("KOKKOS_NUM_THREADS", "(unset)"));
  if (b == "default") SKIP("LFDEM_TEST_BACKEND is not set: no configuration to check");
  if (b == "serial") {
    CHECK(std::is_same<Exec, Kokkos::Serial>::value);
    CHECK(Exec().concurrency() == 1);
    CHECK(host == 1);  // the unused default space does not compete for the cores
  } else if (lfdem_test::backend_threads() > 0) {
    CHECK(std::is_same<Exec, Kokkos::DefaultExecutionSpace>::value);
    CHECK((int)Exec().concurrency() == lfdem_test::backend_threads());
  } else {  // a device configuration
    CHECK_FALSE(lfdem_test::bitwise_like_host<Exec>());
    CHECK(host >= 1);
  }
}
