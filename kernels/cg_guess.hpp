#pragma once
// The initial guess of a CG solve from the last few solutions of the same column
// ([solver] cg_guess_history, docs/physics.md §7 "Initial guess").
//
// PUBLIC API. Mem = typename Exec::memory_space.
//   CGGuess<Exec> g;  g.resize(nrows, K)   K >= 2 solutions kept (K < 2: off, guess() does nothing)
//   bool g.guess(b, bc, x, xc)   x(:,xc) := sum_j c_j X_j, the c minimising |b(:,bc) - sum_j c_j P_j|_2,
//                                P_j = A_j X_j the product stored with X_j (see record); false and x
//                                untouched while fewer than 2 are stored
//   g.record(x, xc, b, bc, r, rc)   the end of a solve: X_0 := x(:,xc), P_0 := b(:,bc) - r(:,rc)
//                                (A x from CG's own residual, no extra operator apply), the older
//                                ones shifted down, the oldest dropped
//   g.count(), g.clear(); g.x(), g.p() (nrows x K: newest in column 0) and count_state() for
//   checkpoints (SimImpl::visit_unbacked_state)
// Why: under stress control the rate-independent column's solution oscillates from one step to
// the next (an explicit step at its stability limit; perf/README.md "Extrapolated initial
// guesses"), so the last solution alone is a poor guess and linear extrapolation a worse one;
// the least-squares combination of the last three, with the operator each was solved with
// (the operator changes little over a step), took the column's CG iterations from 14.7 to 7.5
// per step at N = 500, phi 0.70 (perf/README.md "Session 15"). The accuracy is unchanged: CG
// stops at the same residual rule from any initial guess.
// Normal equations G c = g (G = P^T P, g = P^T b) by a Cholesky that leaves out a solution
// nearly dependent on the newer ones (pivot below 1e-10 of its diagonal); the sums go through
// reduce_rows (deterministic, inline on a host-task thread), the solve on the host.
// G is kept between solves: record() adds the new P_0's products with itself and the older
// ones in its own pass over the rows (the older entries only move), so guess() sums g alone,
// one pass instead of three (K = 3; perf/README.md "Session 21"). The entries are the same sums
// in the same chunk order as a full recomputation, so the guess is bitwise the one of before.
// Where the kept G is not known to belong to the stored P (after clear, resize, set_count or a
// checkpoint's count_state), guess() sums it whole once.
#include <cmath>

#include "kernels/row_reduce.hpp"
#include "kernels/types.hpp"

namespace lfdem {

template <class Exec>
class CGGuess {
 public:
  using Mem = typename Exec::memory_space;
  static constexpr int kMax = 4;

  void resize(int nrows, int k) {
    k_ = k < 2 ? 0 : (k > kMax ? kMax : k);
    n_ = 0;
    gn_ = 0;
    if (k_ == 0) {
      x_ = p_ = MultiVec<Mem>();
      return;
    }
    if ((int)x_.extent(0) != nrows || (int)x_.extent(1) != k_) {
      x_ = MultiVec<Mem>("lfdem::cg_guess_x", nrows, k_);
      p_ = MultiVec<Mem>("lfdem::cg_guess_p", nrows, k_);
    }
  }
  int capacity() const { return k_; }
  int count() const { return n_; }
  void set_count(int n) {
    n_ = n < 0 ? 0 : (n > k_ ? k_ : n);
    gn_ = -1;
  }
  // the count as checkpoint state (SimImpl::visit_unbacked_state; a load may change x, p)
  int& count_state() {
    gn_ = -1;
    return n_;
  }
  const int& count_state() const { return n_; }
  void clear() { n_ = 0, gn_ = 0; }
  const MultiVec<Mem>& x() const { return x_; }
  const MultiVec<Mem>& p() const { return p_; }

  bool guess(const MultiVec<Mem>& b, int bc, const MultiVec<Mem>& x, int xc) const {
    if (k_ == 0 || n_ < 2) return false;
    const int nrows = (int)b.extent(0), m = n_;
    // the sums: g_j, and G_jk (j <= k) where the kept ones do not belong to the stored P; four
    // per pass
    const bool kept = gn_ == n_;
    double G[kMax][kMax] = {}, g[kMax] = {};
    int jobs[kMax * (kMax + 1) / 2 + kMax][2];
    int nj = 0;
    for (int j = 0; j < m; ++j) {
      if (!kept)
        for (int k = j; k < m; ++k) jobs[nj][0] = j, jobs[nj][1] = k, ++nj;
      jobs[nj][0] = j, jobs[nj][1] = -1, ++nj;  // P_j . b
    }
    const auto P = p_;
    const auto B = b;
    for (int q0 = 0; q0 < nj; q0 += 4) {
      int a[4], c[4];
      for (int t = 0; t < 4; ++t) {
        const int q = q0 + t < nj ? q0 + t : q0;  // a spare slot repeats the first job
        a[t] = jobs[q][0];
        c[t] = jobs[q][1];
      }
      const int a0 = a[0], a1 = a[1], a2 = a[2], a3 = a[3], c0 = c[0], c1 = c[1], c2 = c[2], c3 = c[3];
      double s[4];
      reduce_rows<Exec>(
          "lfdem::cg_guess_sums", nrows,
          KOKKOS_LAMBDA(const int r, double& t0, double& t1, double& t2, double& t3) {
            t0 += P(r, a0) * (c0 >= 0 ? P(r, c0) : B(r, bc));
            t1 += P(r, a1) * (c1 >= 0 ? P(r, c1) : B(r, bc));
            t2 += P(r, a2) * (c2 >= 0 ? P(r, c2) : B(r, bc));
            t3 += P(r, a3) * (c3 >= 0 ? P(r, c3) : B(r, bc));
          },
          s[0], s[1], s[2], s[3]);
      for (int t = 0; t < 4 && q0 + t < nj; ++t) {
        const int j = jobs[q0 + t][0], k = jobs[q0 + t][1];
        if (k < 0) g[j] = s[t];
        else G[j][k] = G[k][j] = s[t];
      }
    }
    if (kept) {
      for (int j = 0; j < m; ++j)
        for (int k = 0; k < m; ++k) G[j][k] = g_[j][k];
    } else if (host_team_rank() == 0) {  // kept from now on (one writer in a team; every member
      for (int j = 0; j < m; ++j)        // computed the same sums)
        for (int k = 0; k < m; ++k) g_[j][k] = G[j][k];
      gn_ = m;
    }
    // Cholesky G = L L^T, newest first; a solution nearly in the span of the newer ones is left out
    double L[kMax][kMax] = {};
    bool use[kMax] = {};
    for (int j = 0; j < m; ++j) {
      double d = G[j][j];
      for (int k = 0; k < j; ++k)
        if (use[k]) d -= L[j][k] * L[j][k];
      if (!(G[j][j] > 0) || !(d > 1e-10 * G[j][j])) continue;
      use[j] = true;
      L[j][j] = std::sqrt(d);
      for (int i = j + 1; i < m; ++i) {
        double v = G[i][j];
        for (int k = 0; k < j; ++k)
          if (use[k]) v -= L[i][k] * L[j][k];
        L[i][j] = v / L[j][j];
      }
    }
    double y[kMax] = {}, cc[kMax] = {};
    int used = 0;
    for (int j = 0; j < m; ++j) {
      if (!use[j]) continue;
      ++used;
      double v = g[j];
      for (int k = 0; k < j; ++k)
        if (use[k]) v -= L[j][k] * y[k];
      y[j] = v / L[j][j];
    }
    if (used == 0) return false;
    for (int j = m - 1; j >= 0; --j) {
      if (!use[j]) continue;
      double v = y[j];
      for (int k = j + 1; k < m; ++k)
        if (use[k]) v -= L[k][j] * cc[k];
      cc[j] = v / L[j][j];
    }
    for (int j = 0; j < m; ++j)
      if (!std::isfinite(cc[j])) return false;
    const double w0 = cc[0], w1 = m > 1 ? cc[1] : 0.0, w2 = m > 2 ? cc[2] : 0.0, w3 = m > 3 ? cc[3] : 0.0;
    const auto X = x, H = x_;
    for_rows<Exec>(
        "lfdem::cg_guess_x0", nrows, KOKKOS_LAMBDA(const int r) {
          double v = w0 * H(r, 0) + w1 * H(r, 1);
          if (m > 2) v += w2 * H(r, 2);
          if (m > 3) v += w3 * H(r, 3);
          X(r, xc) = v;
        });
    return true;
  }

  void record(const MultiVec<Mem>& x, int xc, const MultiVec<Mem>& b, int bc, const MultiVec<Mem>& r,
              int rc) {
    if (k_ == 0) return;
    const int nrows = (int)x.extent(0), k = k_;
    const auto H = x_, P = p_, X = x, B = b, R = r;
    const int nn = n_ < k_ ? n_ + 1 : k_;  // stored after this record
    // the shift, and the new P_0's products with itself and the nn - 1 older ones that stay (as
    // guess()'s sums: P_j . P_k with j the newer, in reduce_rows' chunk order)
    const int no = nn - 1;
    double s[4];
    reduce_rows<Exec>(
        "lfdem::cg_guess_record_sums", nrows,
        KOKKOS_LAMBDA(const int q, double& t0, double& t1, double& t2, double& t3) {
          const double p0 = B(q, bc) - R(q, rc);
          t0 += p0 * p0;
          if (no > 0) t1 += p0 * P(q, 0);
          if (no > 1) t2 += p0 * P(q, 1);
          if (no > 2) t3 += p0 * P(q, 2);
          for (int j = k - 1; j > 0; --j) {
            H(q, j) = H(q, j - 1);
            P(q, j) = P(q, j - 1);
          }
          H(q, 0) = X(q, xc);
          P(q, 0) = p0;
        },
        s[0], s[1], s[2], s[3]);
    // in a host team every member runs record(): the count and G move once (rank 0; nothing
    // reads them before the team's region ends). A kept G not of the stored P (gn_ != n_) stays
    // unknown: guess() sums it whole.
    if (host_team_rank() == 0) {
      if (gn_ == n_) {
        for (int j = nn - 1; j > 0; --j)
          for (int i = nn - 1; i > 0; --i) g_[j][i] = g_[j - 1][i - 1];
        g_[0][0] = s[0];
        for (int i = 1; i < nn; ++i) g_[0][i] = g_[i][0] = s[i];
        gn_ = nn;
      } else {
        gn_ = -1;
      }
      n_ = nn;
    }
  }

 private:
  int k_ = 0, n_ = 0;
  // g_: G of the stored P (newest first) where gn_ == n_ (-1: not known)
  mutable int gn_ = 0;
  mutable double g_[kMax][kMax] = {};
  MultiVec<Mem> x_, p_;
};

}  // namespace lfdem
