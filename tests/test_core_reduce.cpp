// reduce_rows (kernels/row_reduce.hpp): chunked row sums equal a plain reference for every
// row count around the chunk size, with 1, 2 and 4 sums, on the backend under test; fold_rows'
// maxima, minima and counts equal a brute-force loop; and
// grown_capacity (kernels/types.hpp) keeps its bounds.
#include <Kokkos_Core.hpp>
#include <catch2/catch_test_macros.hpp>
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <vector>

#include "kernels/compat.hpp"
#include "kernels/row_reduce.hpp"
#include "kernels/types.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_backend_tol.hpp"

using namespace lfdem;

namespace {
KOKKOS_INLINE_FUNCTION double row_value(int r, int k) {
  return kx::sin(0.37 * r + k) + 1.0 / (1.0 + r + 3 * k);
}

// reference sums in long double, row order
std::vector<long double> reference(int n) {
  std::vector<long double> s(4, 0.0L);
  for (int r = 0; r < n; ++r)
    for (int k = 0; k < 4; ++k) s[k] += (long double)(std::sin(0.37 * r + k) + 1.0 / (1.0 + r + 3 * k));
  return s;
}

bool close(double a, long double ref, double scale) {
  return std::fabs((long double)a - ref) <= 1e-13L * (scale > 1 ? scale : 1.0);
}

template <class Exec>
void check_counts() {
  const int CH = RowChunk<Exec>::rows;
  for (int n : {0, 1, 2, CH - 1, CH, CH + 1, 2 * CH + 5, 1000, 4097}) {
    const auto ref = reference(n);
    double a0 = -1, b0 = -1, b1 = -1, c0 = -1, c1 = -1, c2 = -1, c3 = -1;
    reduce_rows<Exec>(
        "test::reduce1", n, KOKKOS_LAMBDA(const int r, double& s0) { s0 += row_value(r, 0); }, a0);
    reduce_rows<Exec>(
        "test::reduce2", n,
        KOKKOS_LAMBDA(const int r, double& s0, double& s1) {
          s0 += row_value(r, 0);
          s1 += row_value(r, 1);
        },
        b0, b1);
    reduce_rows<Exec>(
        "test::reduce4", n,
        KOKKOS_LAMBDA(const int r, double& s0, double& s1, double& s2, double& s3) {
          s0 += row_value(r, 0);
          s1 += row_value(r, 1);
          s2 += row_value(r, 2);
          s3 += row_value(r, 3);
        },
        c0, c1, c2, c3);
    INFO("n = " << n << ", rows per work item " << CH);
    const double scale = n;
    CHECK(close(a0, ref[0], scale));
    CHECK(close(b0, ref[0], scale));
    CHECK(close(b1, ref[1], scale));
    CHECK(close(c0, ref[0], scale));
    CHECK(close(c1, ref[1], scale));
    CHECK(close(c2, ref[2], scale));
    CHECK(close(c3, ref[3], scale));
    if (n == 0) {  // the outputs are set, not left as they were
      CHECK(a0 == 0.0);
      CHECK(c3 == 0.0);
    }
  }
}
}  // namespace

namespace {
// fold_rows against a brute-force loop: maxima and minima exactly, counts exactly, a sum to
// rounding; a fold over no rows gives the identities
template <class Exec>
void check_folds() {
  const int CH = RowChunk<Exec>::rows;
  for (int n : {0, 1, 2, CH - 1, CH, CH + 1, 2 * CH + 5, 1000, 4097}) {
    double mx = -DBL_MAX, mn = DBL_MAX, cnt = 0, mx2 = -DBL_MAX;
    long double sum = 0;
    for (int r = 0; r < n; ++r) {
      const double v = std::sin(0.37 * r) + 1.0 / (1.0 + r);
      mx = std::max(mx, v);
      mn = std::min(mn, v);
      if (v > 0.5) cnt += 1;
      mx2 = std::max(mx2, -v * v);
      sum += v;
    }
    double a = 1, b = 1, c = -1, d = 1, e = -1;
    fold_rows<Exec>(
        "test::fold5", n,
        KOKKOS_LAMBDA(const int r, double& m, double& g, double& k, double& m2, double& s) {
          const double v = kx::sin(0.37 * r) + 1.0 / (1.0 + r);
          if (v > m) m = v;
          if (v < g) g = v;
          if (v > 0.5) k += 1;
          if (-v * v > m2) m2 = -v * v;
          s += v;
        },
        fold_max(a), fold_min(b), fold_sum(c), fold_max(d), fold_sum(e));
    double one = 0;
    fold_rows<Exec>(
        "test::fold1", n, KOKKOS_LAMBDA(const int r, double& m) {
          if (r > m) m = r;
        }, fold_max(one));
    INFO("n = " << n << ", rows per work item " << CH);
    CHECK(a == mx);
    CHECK(b == mn);
    CHECK(c == cnt);
    CHECK(d == mx2);
    CHECK(close(e, sum, n));
    CHECK(one == (n > 0 ? n - 1 : -DBL_MAX));
  }
}
}  // namespace

BACKEND_TEST_CASE("fold_rows: maxima, minima and counts equal a brute-force loop for every row count", "[core]") {
  check_folds<Exec>();
}

BACKEND_TEST_CASE("reduce_rows: chunked row sums equal the plain sum for every row count", "[core]") {
  check_counts<Exec>();
  // host backends chunk, GPUs do not
  CHECK((RowChunk<Exec>::rows > 1) == lfdem_test::bitwise_like_host<Exec>());
}

TEST_CASE("grown_capacity: at least what is needed, headroom within the bound", "[core]") {
  CHECK(grown_capacity(0, 0) == 0);
  CHECK(grown_capacity(100, 1000) == 141);  // 100 + 25 + 16
  CHECK(grown_capacity(100, 120) == 120);   // capped by the bound
  CHECK(grown_capacity(100, 100) == 100);
  CHECK(grown_capacity(100, 50) == 100);    // never below what is needed
  for (int need : {1, 7, 1000, 123456})
    for (int bound : {need, 2 * need, 10 * need}) {
      const int c = grown_capacity(need, bound);
      CHECK(c >= need);
      CHECK(c <= bound);
      if (bound >= need + need / 4) CHECK(c >= need + need / 4);
    }
}
