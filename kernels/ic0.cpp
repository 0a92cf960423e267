// Block IC(0) preconditioner of the resistance operator. See kernels/ic0.hpp.
#include "kernels/ic0.hpp"

#include <stdexcept>

namespace lfdem {

template <class Exec, int DIM>
void BlockIC0<Exec, DIM>::build_pattern(const ResistanceOperator<Exec, DIM>& R) {
  const int n = R.n();
  n_ = n;
  if ((int)lo_offsets.extent(0) != n + 1) lo_offsets = IView1D<Mem>("lfdem::ic0_offsets", n + 1);
  if ((int)Dinv.extent(0) != n) Dinv = BlockView("lfdem::ic0_dinv", n);
  const bool pairs = R.has_pair_blocks() && R.pt.full_offsets.extent(0) > 0;
  if (!pairs || n == 0) {
    Kokkos::deep_copy(lo_offsets, 0);
    nnz_ = 0;
    return;
  }
  auto offs = R.pt.full_offsets;
  auto fp = R.pt.full_pairs;
  auto p0 = R.pt.p0, p1 = R.pt.p1;
  auto kd = R.kind;
  auto lo = lo_offsets;
  const int cr = chunk_rows_;
  // count -> scan: row i keeps the active pairs whose other particle has a lower index in
  // the same chunk
  int nnz = 0;
  Kokkos::parallel_scan(
      "lfdem::ic0_pattern_scan", Kokkos::RangePolicy<Exec>(0, n),
      KOKKOS_LAMBDA(const int i, int& upd, const bool final) {
        int c = 0;
        for (int e = offs(i); e < offs(i + 1); ++e) {
          const int k = fp(e);
          if (kd(k) == PairNone) continue;
          const int j = p0(k) == i ? p1(k) : p0(k);
          if (j < i && j >= (i / cr) * cr) ++c;
        }
        if (final) lo(i) = upd;
        upd += c;
        if (final && i == n - 1) lo(n) = upd;
      },
      nnz);
  nnz_ = nnz;
  if ((int)lo_col.extent(0) < nnz) {
    const int cap = grown_capacity(nnz, R.npairs());  // one lower block per active pair at most
    lo_col = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::ic0_col"), cap);
    lo_pair = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::ic0_pair"), cap);
    W = BlockView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::ic0_W"), cap);
  }
  auto col = lo_col, pr = lo_pair;
  // fill, then sort each row by column (insertion sort: rows hold a handful of entries);
  // the result does not depend on the full list's order, so it is deterministic.
  Kokkos::parallel_for(
      "lfdem::ic0_pattern_fill", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int i) {
        const int b = lo(i);
        int pos = b;
        for (int e = offs(i); e < offs(i + 1); ++e) {
          const int k = fp(e);
          if (kd(k) == PairNone) continue;
          const int j = p0(k) == i ? p1(k) : p0(k);
          if (j >= i || j < (i / cr) * cr) continue;
          int q = pos++;
          while (q > b && col(q - 1) > j) {
            col(q) = col(q - 1);
            pr(q) = pr(q - 1);
            --q;
          }
          col(q) = j;
          pr(q) = k;
        }
      });
}

template <class Exec, int DIM>
bool BlockIC0<Exec, DIM>::numeric(const ResistanceOperator<Exec, DIM>& R, double alpha) {
  const int n = n_;
  auto lo = lo_offsets;
  auto col = lo_col, pr = lo_pair;
  auto DG = R.diag, OF = R.off;
  auto WW = W, DI = Dinv;
  const bool pairs = nnz_ > 0;
  const double sc = 1.0 + alpha;
  const int cr = chunk_rows_, nch = chunks();
  int bad = 0;
  // One work item per chunk: within a chunk the factorisation is a sequential recurrence.
  Kokkos::parallel_reduce(
      "lfdem::ic0_factor", Kokkos::RangePolicy<Exec>(0, nch),
      KOKKOS_LAMBDA(const int q, int& nbad) {
        const int i_end = (q + 1) * cr < n ? (q + 1) * cr : n;
        for (int i = q * cr; i < i_end; ++i) {
          double D[ND][ND];
          for (int a = 0; a < ND; ++a)
            for (int b = 0; b < ND; ++b) D[a][b] = DG(i, a, b);
          for (int a = 0; a < ND; ++a) D[a][a] *= sc;
          if (pairs) {
            for (int e = lo(i); e < lo(i + 1); ++e) {
              const int k = col(e);
              double w[ND][ND];
              // A_ik: pair (p0 = k) < (p1 = i), block at (row p1, column p0) = off
              for (int a = 0; a < ND; ++a)
                for (int b = 0; b < ND; ++b) w[a][b] = OF(pr(e), a, b);
              // w -= W_im Dinv_m W_km^T over common lower neighbours m < k (sorted merge)
              int f = lo(k);
              const int fe = lo(k + 1);
              for (int e2 = lo(i); e2 < e; ++e2) {
                const int m = col(e2);
                while (f < fe && col(f) < m) ++f;
                if (f >= fe) break;
                if (col(f) != m) continue;
                double T[ND][ND];
                for (int a = 0; a < ND; ++a)
                  for (int b = 0; b < ND; ++b) {
                    double s = 0;
                    for (int c = 0; c < ND; ++c) s += WW(e2, a, c) * DI(m, c, b);
                    T[a][b] = s;
                  }
                for (int a = 0; a < ND; ++a)
                  for (int b = 0; b < ND; ++b) {
                    double s = 0;
                    for (int c = 0; c < ND; ++c) s += T[a][c] * WW(f, b, c);
                    w[a][b] -= s;
                  }
              }
              for (int a = 0; a < ND; ++a)
                for (int b = 0; b < ND; ++b) WW(e, a, b) = w[a][b];
              // D -= w Dinv_k w^T
              double T[ND][ND];
              for (int a = 0; a < ND; ++a)
                for (int b = 0; b < ND; ++b) {
                  double s = 0;
                  for (int c = 0; c < ND; ++c) s += w[a][c] * DI(k, c, b);
                  T[a][b] = s;
                }
              for (int a = 0; a < ND; ++a)
                for (int b = 0; b < ND; ++b) {
                  double s = 0;
                  for (int c = 0; c < ND; ++c) s += T[a][c] * w[b][c];
                  D[a][b] -= s;
                }
            }
          }
          for (int a = 0; a < ND; ++a)
            for (int b = 0; b < a; ++b) {
              const double s = 0.5 * (D[a][b] + D[b][a]);
              D[a][b] = s;
              D[b][a] = s;
            }
          double Di[ND][ND];
          if (!spd_inverse<ND>(D, Di)) {
            nbad += 1;
            return;
          }
          for (int a = 0; a < ND; ++a)
            for (int b = 0; b < ND; ++b) DI(i, a, b) = Di[a][b];
        }
      },
      Kokkos::Sum<int>(bad));
  return bad == 0;
}

template <class Exec, int DIM>
bool BlockIC0<Exec, DIM>::factor(const ResistanceOperator<Exec, DIM>& R) {
  build_pattern(R);
  if ((int)t_.extent(0) != n_ * ND) t_ = Scratch("lfdem::ic0_t", n_ * ND, 2);
  // the column-split sweeps' output, only where apply_dot splits the columns over threads
  const bool split = chunks() < Exec().concurrency();
  if (split && (int)zs_.extent(0) != n_ * ND) zs_ = Scratch("lfdem::ic0_zs", n_ * ND, 2);
  if (!split) zs_ = Scratch();
  if ((int)dots_.extent(0) != chunks()) {
    dots_ = Kokkos::View<double* [2], Mem>("lfdem::ic0_dots", chunks());
    dots_host_ = Kokkos::create_mirror_view(dots_);
  }
  static const double shifts[] = {0.0, 1e-3, 1e-2, 1e-1, 1.0};
  for (double a : shifts) {
    if (numeric(R, a)) {
      shift_ = a;
      return true;
    }
  }
  shift_ = -1;
  return false;
}

template <class Exec, int DIM>
void BlockIC0<Exec, DIM>::apply(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const {
  double rz[2];
  apply_dot(r, z, ncols, rz);
}

template <class Exec, int DIM>
void BlockIC0<Exec, DIM>::apply_dot(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols, double rz[2]) const {
  if (ncols < 1 || ncols > 2) throw std::invalid_argument("BlockIC0::apply: 1 or 2 columns");
  rz[0] = rz[1] = 0;
  if (n_ == 0) return;
  // Each chunk's sweeps are sequential recurrences, independent of the other chunks. With
  // two columns and fewer chunks than threads, one work item per chunk and column (into the
  // column-separated scratch); otherwise one per chunk sweeping both columns together (every
  // block read once for both), straight into z. Same arithmetic either way.
  const int ngroups = (ncols == 2 && chunks() < Exec().concurrency() && (int)zs_.extent(0) == n_ * ND) ? 2 : 1;
  if (ngroups == 1) {
    sweeps(r, z, ncols, 1);
  } else {
    sweeps(r, zs_, ncols, 2);
    auto Z = z;
    auto ZS = zs_;
    Kokkos::parallel_for(
        "lfdem::ic0_scatter_cols", Kokkos::RangePolicy<Exec>(0, n_ * ND), KOKKOS_LAMBDA(const int q) {
          Z(q, 0) = ZS(q, 0);
          Z(q, 1) = ZS(q, 1);
        });
  }
  auto hd = dots_host_;
  Kokkos::deep_copy(hd, dots_);
  for (int q = 0; q < chunks(); ++q) {  // chunk order: deterministic
    rz[0] += hd(q, 0);
    if (ncols > 1) rz[1] += hd(q, 1);
  }
}

template <class Exec, int DIM>
template <class ZV>
void BlockIC0<Exec, DIM>::sweeps(const MultiVec<Mem>& r, const ZV& z, int ncols, int ngroups) const {
  const int n = n_;
  auto DOT = dots_;
  auto lo = lo_offsets;
  auto col = lo_col;
  auto WW = W, DI = Dinv;
  auto R = r;
  auto Z = z;
  auto T = t_;
  const bool pairs = nnz_ > 0;
  const int cr = chunk_rows_, nch = chunks();
  const int cpw = ncols / ngroups;
  Kokkos::parallel_for(
      "lfdem::ic0_sweeps", Kokkos::RangePolicy<Exec>(0, nch * ngroups), KOKKOS_LAMBDA(const int w) {
        const int q = w / ngroups, c0 = (w % ngroups) * cpw, nc = cpw;
        const int i_beg = q * cr, i_end = (q + 1) * cr < n ? (q + 1) * cr : n;
        // forward: u_i = D_i^-1 (r_i - sum_k W_ik u_k)   (u stored in z)
        for (int i = i_beg; i < i_end; ++i) {
          double s[2][ND];
          for (int c = 0; c < nc; ++c)
            for (int a = 0; a < ND; ++a) s[c][a] = R(i * ND + a, c0 + c);
          if (pairs)
            for (int e = lo(i); e < lo(i + 1); ++e) {
              const int rj = col(e) * ND;
              double u[2][ND];
              for (int c = 0; c < nc; ++c)
                for (int b = 0; b < ND; ++b) u[c][b] = Z(rj + b, c0 + c);
              for (int a = 0; a < ND; ++a)
                for (int b = 0; b < ND; ++b) {
                  const double wab = WW(e, a, b);
                  for (int c = 0; c < nc; ++c) s[c][a] -= wab * u[c][b];
                }
            }
          for (int a = 0; a < ND; ++a) {
            double acc[2] = {0, 0};
            for (int b = 0; b < ND; ++b) {
              const double d = DI(i, a, b);
              for (int c = 0; c < nc; ++c) acc[c] += d * s[c][b];
            }
            for (int c = 0; c < nc; ++c) Z(i * ND + a, c0 + c) = acc[c];
          }
        }
        if (pairs) {
          // backward: z_i = u_i - D_i^-1 t_i with t_i = sum_{j > i} W_ji^T z_j, scattered
          // from row j to its lower neighbours (same chunk) once z_j is final.
          for (int c = 0; c < nc; ++c)
            for (int r = i_beg * ND; r < i_end * ND; ++r) T(r, c0 + c) = 0;
          for (int i = i_end - 1; i >= i_beg; --i) {
            double zi[2][ND];
            for (int a = 0; a < ND; ++a) {
              double acc[2] = {0, 0};
              for (int b = 0; b < ND; ++b) {
                const double d = DI(i, a, b);
                for (int c = 0; c < nc; ++c) acc[c] += d * T(i * ND + b, c0 + c);
              }
              for (int c = 0; c < nc; ++c) {
                zi[c][a] = Z(i * ND + a, c0 + c) - acc[c];
                Z(i * ND + a, c0 + c) = zi[c][a];
              }
            }
            for (int e = lo(i); e < lo(i + 1); ++e) {
              const int rj = col(e) * ND;
              for (int b = 0; b < ND; ++b) {
                double acc[2] = {0, 0};
                for (int a = 0; a < ND; ++a) {
                  const double wab = WW(e, a, b);
                  for (int c = 0; c < nc; ++c) acc[c] += wab * zi[c][a];
                }
                for (int c = 0; c < nc; ++c) T(rj + b, c0 + c) += acc[c];
              }
            }
          }
        }
        for (int c = 0; c < nc; ++c) {
          double d = 0;
          for (int r = i_beg * ND; r < i_end * ND; ++r) d += R(r, c0 + c) * Z(r, c0 + c);
          DOT(q, c0 + c) = d;
        }
      });
}

LFDEM_INSTANTIATE(LFDEM_IC0_SIGNATURES, )

}  // namespace lfdem
