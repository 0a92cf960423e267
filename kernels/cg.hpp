#pragma once
// Block-Jacobi preconditioned conjugate gradients over a matrix-free SPD operator, for one or
// two right-hand sides sharing every operator pass (docs/physics.md §7).
//
// PUBLIC API:
//   CGWorkspace<Exec> ws;   ws.resize(nrows, ncols)       (reused between solves)
//   CGResult r = pcg_solve<Exec>(op, b, x, ncols, tol, max_iter, ws)
//     op: any type with op.apply(x, y, ncols) (y = A x) and op.precondition(r, z, ncols)
//     (z = M^-1 r), e.g. ResistanceOperator. x holds the initial guess (warm start) and
//     receives the solution. Per column: converged when |r| <= tol |b| (b = 0: x = 0).
//     Vector operations are Kokkos Kernels BLAS-1 (dot, nrm2, axpby, update), multivector form
//     on unmanaged views of Device<Exec, memory_space>, so they run in Exec and both columns
//     share every launch.
//   The result reports iterations and the final relative residual of every column; the caller
//   decides what to do with a failure (the Simulation throws DivergenceError).
//   pcg_solve fuses the vector work of an iteration into two small kernels (x/r update with
//   |r|^2; p update) and takes p.Ap and r.z from the operator's apply_dot/precondition_dot
//   when it has them (else one reduction each), returning the scalars by value: at the
//   sizes of a DEM step (10^3-10^5 rows) launch and host-copy overhead, not bandwidth, bound
//   the Kokkos Kernels BLAS-1 sequence, which pcg_solve_kkblas keeps as the reference
//   (same iterates up to rounding; tested against each other, compared in perf/bench_operator).
#include "kernels/types.hpp"  // Kokkos_Core first
#include "kernels/row_reduce.hpp"

#include <KokkosBlas1_axpby.hpp>
#include <KokkosBlas1_dot.hpp>
#include <KokkosBlas1_nrm2.hpp>
#include <KokkosBlas1_update.hpp>
#include <cmath>
#include <string>
#include <type_traits>
#include <utility>

namespace lfdem {

struct CGResult {
  int ncols = 0;
  int iterations[2] = {0, 0};
  double residual[2] = {0, 0};  // final |r| / |b|
  bool converged = true;
  bool breakdown = false;       // p.Ap <= 0 or non-finite
  int total_iterations() const { return iterations[0] + (ncols > 1 ? iterations[1] : 0); }
  int max_iterations() const { return iterations[0] > iterations[1] ? iterations[0] : iterations[1]; }
  double max_residual() const { return residual[0] > residual[1] ? residual[0] : residual[1]; }
};

template <class Exec>
struct CGWorkspace {
  using Mem = typename Exec::memory_space;
  MultiVec<Mem> r, z, p, q;
  // exactly ncols columns: with interleaved columns a spare one would be streamed for nothing
  void resize(int nrows, int ncols = 2) {
    if ((int)r.extent(0) == nrows && (int)r.extent(1) == ncols) return;
    r = MultiVec<Mem>("lfdem::cg_r", nrows, ncols);
    z = MultiVec<Mem>("lfdem::cg_z", nrows, ncols);
    p = MultiVec<Mem>("lfdem::cg_p", nrows, ncols);
    q = MultiVec<Mem>("lfdem::cg_q", nrows, ncols);
  }
};

namespace cg_detail {
// Columns of a MultiVec (interleaved, so strided) as views of Device<Exec, Mem>, which the
// Kokkos Kernels calls take.
template <class Exec>
using Col = Kokkos::View<double*, Kokkos::LayoutStride, Kokkos::Device<Exec, typename Exec::memory_space>,
                         Kokkos::MemoryTraits<Kokkos::Unmanaged>>;
template <class Exec>
using Cols = Kokkos::View<double**, Kokkos::LayoutStride, Kokkos::Device<Exec, typename Exec::memory_space>,
                          Kokkos::MemoryTraits<Kokkos::Unmanaged>>;
template <class Exec>
Col<Exec> col(const MultiVec<typename Exec::memory_space>& v, int c) {
  return Col<Exec>(Kokkos::subview(v, Kokkos::ALL(), c));
}
// the first ncols columns as a multivector
template <class Exec>
Cols<Exec> cols(const MultiVec<typename Exec::memory_space>& v, int ncols) {
  return Cols<Exec>(Kokkos::subview(v, Kokkos::ALL(), Kokkos::make_pair(0, ncols)));
}
template <class Exec>
using Coef = Kokkos::View<double*, Kokkos::Device<Exec, typename Exec::memory_space>>;
// The per-column scalar recurrences of PCG, shared by both variants. A column that is done
// keeps zero coefficients (frozen).
// alpha = r.z / p.Ap; p.Ap <= 0 or non-finite is a breakdown that ends the column.
inline void cg_step_lengths(CGResult& res, bool done[2], const double rz[2], const double pq[2], int ncols, int it,
                            double alpha[2]) {
  alpha[0] = alpha[1] = 0;
  for (int c = 0; c < ncols; ++c) {
    if (done[c]) continue;
    if (!(pq[c] > 0) || !std::isfinite(pq[c]) || !std::isfinite(rz[c])) {
      res.breakdown = true;
      res.iterations[c] = it;
      done[c] = true;
      res.residual[c] = std::isfinite(res.residual[c]) ? res.residual[c] : 1e300;
      continue;
    }
    alpha[c] = rz[c] / pq[c];
    res.iterations[c] = it;
  }
}
// relative residuals from |r|; a column is done when converged or non-finite (breakdown)
inline void cg_check_residuals(CGResult& res, bool done[2], const double rnorm[2], const double bnorm[2], double tol,
                               int ncols) {
  for (int c = 0; c < ncols; ++c) {
    if (done[c]) continue;
    res.residual[c] = rnorm[c] / bnorm[c];
    if (!std::isfinite(rnorm[c])) {
      res.breakdown = true;
      done[c] = true;
    } else if (res.residual[c] <= tol) {
      done[c] = true;
    }
  }
}
// p = g z + beta p with beta = (r.z)_new / (r.z)_old and g = 1 for active columns, 0 for done
inline void cg_directions(const bool done[2], double rz[2], const double rzn[2], int ncols, double g[2],
                          double beta[2]) {
  g[0] = g[1] = beta[0] = beta[1] = 0;
  for (int c = 0; c < ncols; ++c) {
    if (done[c]) continue;
    beta[c] = rzn[c] / rz[c];
    rz[c] = rzn[c];
    g[c] = 1.0;
  }
}
inline void cg_finish(CGResult& res, double tol, int ncols) {
  res.converged = !res.breakdown;
  for (int c = 0; c < ncols; ++c)
    if (!(res.residual[c] <= tol)) res.converged = false;
}
}  // namespace cg_detail

// Reference variant (pcg_solve_kkblas): both columns advance together, every vector operation
// is ONE multivector Kokkos Kernels call (dot, nrm2, axpby with per-column coefficient views), so a two-column solve costs the
// kernel launches of a one-column solve. A converged column gets zero coefficients (frozen).
template <class Exec, class Op>
CGResult pcg_solve_kkblas(const Op& A, const MultiVec<typename Exec::memory_space>& b,
                   const MultiVec<typename Exec::memory_space>& x, int ncols, double tol,
                   int max_iter, CGWorkspace<Exec>& ws) {
  using namespace cg_detail;
  const int nrows = (int)b.extent(0);
  CGResult res;
  res.ncols = ncols;
  if (nrows == 0 || ncols < 1) return res;
  ws.resize(nrows, ncols);
  auto B = cols<Exec>(b, ncols), X = cols<Exec>(x, ncols);
  auto R = cols<Exec>(ws.r, ncols), Z = cols<Exec>(ws.z, ncols), P = cols<Exec>(ws.p, ncols),
       Q = cols<Exec>(ws.q, ncols);
  Coef<Exec> ca("lfdem::cg_a", ncols), cb("lfdem::cg_b", ncols), red("lfdem::cg_red", ncols);
  auto ha = Kokkos::create_mirror_view(ca), hb = Kokkos::create_mirror_view(cb);
  auto hred = Kokkos::create_mirror_view(red);
  bool done[2] = {true, true};
  double bnorm[2] = {0, 0}, rz[2] = {0, 0};
  auto all_done = [&]() { return done[0] && (ncols < 2 || done[1]); };
  auto set_coefs = [&](const double a[2], const double bb[2]) {
    for (int c = 0; c < ncols; ++c) {
      ha(c) = a[c];
      hb(c) = bb[c];
    }
    Kokkos::deep_copy(ca, ha);
    Kokkos::deep_copy(cb, hb);
  };
  // r = b - A x
  A.apply(x, ws.q, ncols);
  KokkosBlas::update(1.0, B, -1.0, Q, 0.0, R);
  KokkosBlas::nrm2(red, B);
  Kokkos::deep_copy(hred, red);
  for (int c = 0; c < ncols; ++c) bnorm[c] = hred(c);
  KokkosBlas::nrm2(red, R);
  Kokkos::deep_copy(hred, red);
  for (int c = 0; c < ncols; ++c) {
    if (bnorm[c] == 0.0) {
      Kokkos::deep_copy(col<Exec>(x, c), 0.0);
      Kokkos::deep_copy(col<Exec>(ws.r, c), 0.0);
      res.residual[c] = 0;
      done[c] = true;
      continue;
    }
    res.residual[c] = hred(c) / bnorm[c];
    done[c] = res.residual[c] <= tol;
  }
  if (all_done()) return res;
  A.precondition(ws.r, ws.z, ncols);
  {  // p = z for active columns, 0 for converged ones
    double a[2], bb[2];
    for (int c = 0; c < ncols; ++c) {
      a[c] = done[c] ? 0.0 : 1.0;
      bb[c] = 0.0;
    }
    set_coefs(a, bb);
    Kokkos::deep_copy(P, 0.0);
    KokkosBlas::axpby(ca, Z, cb, P);
  }
  KokkosBlas::dot(red, R, Z);
  Kokkos::deep_copy(hred, red);
  for (int c = 0; c < ncols; ++c) rz[c] = hred(c);
  for (int it = 1; it <= max_iter; ++it) {
    A.apply(ws.p, ws.q, ncols);
    KokkosBlas::dot(red, P, Q);
    Kokkos::deep_copy(hred, red);
    double alpha[2], malpha[2], one[2] = {1, 1};
    {
      const double pq[2] = {hred(0), ncols > 1 ? hred(1) : 0.0};
      cg_step_lengths(res, done, rz, pq, ncols, it, alpha);
      malpha[0] = -alpha[0];
      malpha[1] = -alpha[1];
    }
    set_coefs(alpha, one);
    KokkosBlas::axpby(ca, P, cb, X);  // x += alpha p
    set_coefs(malpha, one);
    KokkosBlas::axpby(ca, Q, cb, R);  // r -= alpha q
    KokkosBlas::nrm2(red, R);
    Kokkos::deep_copy(hred, red);
    {
      const double rn[2] = {hred(0), ncols > 1 ? hred(1) : 0.0};
      cg_check_residuals(res, done, rn, bnorm, tol, ncols);
    }
    if (all_done()) break;
    A.precondition(ws.r, ws.z, ncols);
    KokkosBlas::dot(red, R, Z);
    Kokkos::deep_copy(hred, red);
    double a[2], beta[2];
    {
      const double rzn[2] = {hred(0), ncols > 1 ? hred(1) : 0.0};
      cg_directions(done, rz, rzn, ncols, a, beta);
    }
    set_coefs(a, beta);
    KokkosBlas::axpby(ca, Z, cb, P);  // p = z + beta p
  }
  cg_finish(res, tol, ncols);
  return res;
}

namespace cg_detail {
// sum_r a(r,c) b(r,c) for c < ncols, both columns in one pass
template <class Exec>
void dot_cols(const MultiVec<typename Exec::memory_space>& a, const MultiVec<typename Exec::memory_space>& b,
              int nrows, int ncols, double out[2]) {
  double s0 = 0, s1 = 0;
  if (ncols == 2)
    reduce_rows<Exec>(
        "lfdem::cg_dot2", nrows,
        KOKKOS_LAMBDA(const int r, double& u0, double& u1) {
          u0 += a(r, 0) * b(r, 0);
          u1 += a(r, 1) * b(r, 1);
        },
        s0, s1);
  else
    reduce_rows<Exec>(
        "lfdem::cg_dot1", nrows,
        KOKKOS_LAMBDA(const int r, double& u0) { u0 += a(r, 0) * b(r, 0); }, s0);
  out[0] = s0;
  out[1] = s1;
}

// Optional fused members of an operator: apply_dot(x, y, ncols, xy) = apply + x.y per column,
// precondition_dot(r, z, ncols, rz) = precondition + r.z per column.
template <class Op, class MV, class = void>
struct has_apply_dot : std::false_type {};
template <class Op, class MV>
struct has_apply_dot<Op, MV,
                     std::void_t<decltype(std::declval<const Op&>().apply_dot(
                         std::declval<const MV&>(), std::declval<const MV&>(), 0, std::declval<double*>()))>>
    : std::true_type {};
template <class Op, class MV, class = void>
struct has_precondition_dot : std::false_type {};
template <class Op, class MV>
struct has_precondition_dot<Op, MV,
                            std::void_t<decltype(std::declval<const Op&>().precondition_dot(
                                std::declval<const MV&>(), std::declval<const MV&>(), 0, std::declval<double*>()))>>
    : std::true_type {};

template <class Exec, class Op>
void apply_and_dot(const Op& A, const MultiVec<typename Exec::memory_space>& x,
                   const MultiVec<typename Exec::memory_space>& y, int nrows, int ncols, double out[2]) {
  if constexpr (has_apply_dot<Op, MultiVec<typename Exec::memory_space>>::value) {
    (void)nrows;
    A.apply_dot(x, y, ncols, out);
  } else {
    A.apply(x, y, ncols);
    dot_cols<Exec>(x, y, nrows, ncols, out);
  }
}
template <class Exec, class Op>
void precondition_and_dot(const Op& A, const MultiVec<typename Exec::memory_space>& r,
                          const MultiVec<typename Exec::memory_space>& z, int nrows, int ncols, double out[2]) {
  if constexpr (has_precondition_dot<Op, MultiVec<typename Exec::memory_space>>::value) {
    (void)nrows;
    A.precondition_dot(r, z, ncols, out);
  } else {
    A.precondition(r, z, ncols);
    dot_cols<Exec>(r, z, nrows, ncols, out);
  }
}
}  // namespace cg_detail

template <class Exec, class Op>
CGResult pcg_solve(const Op& A, const MultiVec<typename Exec::memory_space>& b,
                   const MultiVec<typename Exec::memory_space>& x, int ncols, double tol,
                   int max_iter, CGWorkspace<Exec>& ws) {
  using Mem = typename Exec::memory_space;
  const int nrows = (int)b.extent(0);
  CGResult res;
  res.ncols = ncols;
  if (nrows == 0 || ncols < 1) return res;
  ws.resize(nrows, ncols);
  const MultiVec<Mem> B = b, X = x, R = ws.r, Z = ws.z, P = ws.p, Q = ws.q;
  const bool two = ncols == 2;
  bool done[2] = {true, true};
  double bnorm[2] = {0, 0}, rz[2] = {0, 0}, red[2];
  auto all_done = [&]() { return done[0] && (!two || done[1]); };
  // r = b - A x, with |b|^2 and |r|^2
  A.apply(x, ws.q, ncols);
  double bb0 = 0, bb1 = 0, rr0 = 0, rr1 = 0;
  reduce_rows<Exec>(
      "lfdem::cg_init", nrows,
      KOKKOS_LAMBDA(const int r, double& sb0, double& sb1, double& sr0, double& sr1) {
        const double v0 = B(r, 0) - Q(r, 0);
        R(r, 0) = v0;
        sb0 += B(r, 0) * B(r, 0);
        sr0 += v0 * v0;
        if (two) {
          const double v1 = B(r, 1) - Q(r, 1);
          R(r, 1) = v1;
          sb1 += B(r, 1) * B(r, 1);
          sr1 += v1 * v1;
        }
      },
      bb0, bb1, rr0, rr1);
  const double bbs[2] = {bb0, bb1}, rrs[2] = {rr0, rr1};
  bool zero_col[2] = {false, false};
  for (int c = 0; c < ncols; ++c) {
    bnorm[c] = std::sqrt(bbs[c]);
    if (bnorm[c] == 0.0) {
      zero_col[c] = true;
      res.residual[c] = 0;
      done[c] = true;
      continue;
    }
    res.residual[c] = std::sqrt(rrs[c]) / bnorm[c];
    done[c] = res.residual[c] <= tol;
  }
  if (zero_col[0] || zero_col[1]) {  // b = 0: x = 0 exactly
    const bool z0 = zero_col[0], z1 = zero_col[1];
    for_rows<Exec>(
        "lfdem::cg_zero_cols", nrows, KOKKOS_LAMBDA(const int r) {
          if (z0) X(r, 0) = R(r, 0) = 0;
          if (z1 && two) X(r, 1) = R(r, 1) = 0;
        });
  }
  if (all_done()) return res;
  cg_detail::precondition_and_dot<Exec>(A, ws.r, ws.z, nrows, ncols, red);
  rz[0] = red[0];
  rz[1] = red[1];
  {  // p = z for active columns, 0 for converged ones
    const double g0 = done[0] ? 0.0 : 1.0, g1 = done[1] ? 0.0 : 1.0;
    for_rows<Exec>(
        "lfdem::cg_p0", nrows, KOKKOS_LAMBDA(const int r) {
          P(r, 0) = g0 * Z(r, 0);
          if (two) P(r, 1) = g1 * Z(r, 1);
        });
  }
  for (int it = 1; it <= max_iter; ++it) {
    cg_detail::apply_and_dot<Exec>(A, ws.p, ws.q, nrows, ncols, red);
    double alpha[2];
    cg_detail::cg_step_lengths(res, done, rz, red, ncols, it, alpha);
    {  // x += alpha p, r -= alpha q, |r|^2
      const double a0 = alpha[0], a1 = alpha[1];
      double s0 = 0, s1 = 0;
      reduce_rows<Exec>(
          "lfdem::cg_update_xr", nrows,
          KOKKOS_LAMBDA(const int r, double& u0, double& u1) {
            X(r, 0) += a0 * P(r, 0);
            const double v0 = R(r, 0) - a0 * Q(r, 0);
            R(r, 0) = v0;
            u0 += v0 * v0;
            if (two) {
              X(r, 1) += a1 * P(r, 1);
              const double v1 = R(r, 1) - a1 * Q(r, 1);
              R(r, 1) = v1;
              u1 += v1 * v1;
            }
          },
          s0, s1);
      red[0] = s0;
      red[1] = s1;
    }
    {
      const double rn[2] = {std::sqrt(red[0]), std::sqrt(red[1])};
      cg_detail::cg_check_residuals(res, done, rn, bnorm, tol, ncols);
    }
    if (all_done()) break;
    cg_detail::precondition_and_dot<Exec>(A, ws.r, ws.z, nrows, ncols, red);
    double g[2], beta[2];
    cg_detail::cg_directions(done, rz, red, ncols, g, beta);
    {  // p = z + beta p
      const double g0 = g[0], g1 = g[1], b0 = beta[0], b1 = beta[1];
      for_rows<Exec>(
          "lfdem::cg_update_p", nrows, KOKKOS_LAMBDA(const int r) {
            P(r, 0) = g0 * Z(r, 0) + b0 * P(r, 0);
            if (two) P(r, 1) = g1 * Z(r, 1) + b1 * P(r, 1);
          });
    }
  }
  cg_detail::cg_finish(res, tol, ncols);
  return res;
}

// pcg_solve with every host thread of Exec in one OpenMP region for the whole solve
// (kernels/host_team.hpp) where Exec is a host space with more than one thread and team is
// true; elsewhere (one thread, a device, already inside a team or a host task) pcg_solve
// itself. In a team the iterates are those of pcg_solve on Kokkos::Serial (its reductions
// add the same 64-row chunk sums in the same order), whatever the thread count; pcg_solve on
// OpenMP joins the threads' partial sums in Kokkos' order instead. Why: perf/README.md
// "Session 16" (N = 500: the solve's ~6 row loops per iteration as Kokkos regions made two
// threads no faster than one).
// (whether it does: opens_host_team<Exec>(team), kernels/row_reduce.hpp; the run summary
// counts those solves)
template <class Exec, class Op>
CGResult pcg_solve_team(const Op& A, const MultiVec<typename Exec::memory_space>& b,
                        const MultiVec<typename Exec::memory_space>& x, int ncols, double tol,
                        int max_iter, CGWorkspace<Exec>& ws, bool team) {
  if constexpr (RowChunk<Exec>::host) {
    if (opens_host_team<Exec>(team) && b.extent(0) > 0) {
      ws.resize((int)b.extent(0), ncols);  // no allocation inside the team
      CGResult out;
      run_host_team(Exec().concurrency(), [&]() {
        const CGResult r = pcg_solve<Exec>(A, b, x, ncols, tol, max_iter, ws);
        if (host_team_rank() == 0) out = r;
      });
      return out;
    }
  }
  return pcg_solve<Exec>(A, b, x, ncols, tol, max_iter, ws);
}

}  // namespace lfdem
