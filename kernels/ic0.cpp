// Block IC(0) preconditioner of the resistance operator. See kernels/ic0.hpp.
#include "kernels/ic0.hpp"
#include "kernels/row_reduce.hpp"

#include <stdexcept>

namespace lfdem {

namespace ic0_detail {
// The m domains are contiguous index ranges: i is in domain floor(i m / n), domain d starts at
// ceil(d n / m).
KOKKOS_INLINE_FUNCTION int domain_of(int i, int n, int m) { return (int)(((long long)i * m) / n); }
KOKKOS_INLINE_FUNCTION int domain_begin(int d, int n, int m) { return (int)(((long long)d * n + m - 1) / m); }
// elimination rank: interior particles by index (domain by domain), then the separator by index
template <class SV>
KOKKOS_INLINE_FUNCTION int rank_key(const SV& sep, const int j, const int n, const bool has_sep) {
  return has_sep && sep(j) ? n + j : j;
}

// One row of the left-looking factorisation (kernels/ic0.hpp). The row's lower blocks are
// sorted by elimination rank key(j) = j for interior particles, n + j for separator ones.
template <int ND, class IV, class BV, class SV>
struct RowFactor {
  IV lo, col, pr, p1;
  BV DG, OF, WW, DI;
  SV sep;
  int n;
  bool has_sep;
  double sc;
  bool local;  // a pivot block that is not SPD is replaced by its row's own (shifted) A_ii
  KOKKOS_INLINE_FUNCTION int key(int j) const { return rank_key(sep, j, n, has_sep); }
  // 0: row factored; 1: its pivot replaced (local); -1: breakdown
  KOKKOS_INLINE_FUNCTION int operator()(const int i, const bool pairs) const {
    double D[ND][ND];
    for (int a = 0; a < ND; ++a)
      for (int b = 0; b < ND; ++b) D[a][b] = DG(i, a, b);
    for (int a = 0; a < ND; ++a) D[a][a] *= sc;
    if (pairs) {
      for (int e = lo(i); e < lo(i + 1); ++e) {
        const int k = col(e);
        double w[ND][ND];
        // A_ik: the pair block at (row p1, column p0) is off, at (row p0, column p1) off^T
        if (p1(pr(e)) == i) {
          for (int a = 0; a < ND; ++a)
            for (int b = 0; b < ND; ++b) w[a][b] = OF(pr(e), a, b);
        } else {
          for (int a = 0; a < ND; ++a)
            for (int b = 0; b < ND; ++b) w[a][b] = OF(pr(e), b, a);
        }
        // w -= W_im Dinv_m W_km^T over common lower neighbours m before k (sorted merge)
        int f = lo(k);
        const int fe = lo(k + 1);
        for (int e2 = lo(i); e2 < e; ++e2) {
          const int m = col(e2), km = key(m);
          while (f < fe && key(col(f)) < km) ++f;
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
    int fixed = 0;
    if (!spd_inverse<ND>(D, Di)) {
      if (!local) return -1;
      // D_i := A_ii (its diagonal times sc where the factorisation is shifted, sc > 1): a
      // principal block of the SPD R, so SPD, and M = (D + W) D^-1 (D + W)^T stays SPD with
      // every W kept; only this row's Schur update is dropped
      const double g = sc > 1 ? sc : 1.0;
      for (int a = 0; a < ND; ++a)
        for (int b = 0; b < ND; ++b) D[a][b] = DG(i, a, b) * (a == b ? g : 1.0);
      if (!spd_inverse<ND>(D, Di)) return -1;
      fixed = 1;
    }
    for (int a = 0; a < ND; ++a)
      for (int b = 0; b < ND; ++b) DI(i, a, b) = Di[a][b];
    return fixed;
  }
};

// The sweeps' row operations on columns c0 .. c0+nc-1. Force-inlined: a sweep's work item is a
// loop over rows, and with the row loop called from two places (for_rows: inline on a host-task
// thread, else Kokkos) GCC 12 stopped inlining them, +20 % instructions in the sweeps (callgrind).
template <int ND, class IV, class BV, class RV, class ZV, class TV>
struct RowSweep {
  IV lo, col;
  BV WW, DI;
  RV R;
  ZV Z;
  TV T;
  // forward: u_i = D_i^-1 (r_i - sum_k W_ik u_k)   (u stored in z)
  // The column count is a template parameter (NC = 1 or 2) so that the block loops unroll and
  // the accumulators stay in registers: with a run-time count the N = 500 sweeps took 34 us per
  // call (perf/README.md "IC(0) sweeps"); the arithmetic and its order are the same either way.
  template <int NC>
  KOKKOS_FORCEINLINE_FUNCTION void forward_nc(const int i, const int c0, const bool pairs) const {
    double s[NC][ND];
    for (int c = 0; c < NC; ++c)
      for (int a = 0; a < ND; ++a) s[c][a] = R(i * ND + a, c0 + c);
    if (pairs)
      for (int e = lo(i); e < lo(i + 1); ++e) {
        const int rj = col(e) * ND;
        double u[NC][ND];
        for (int c = 0; c < NC; ++c)
          for (int b = 0; b < ND; ++b) u[c][b] = Z(rj + b, c0 + c);
        for (int a = 0; a < ND; ++a)
          for (int b = 0; b < ND; ++b) {
            const double wab = WW(e, a, b);
            for (int c = 0; c < NC; ++c) s[c][a] -= wab * u[c][b];
          }
      }
    for (int a = 0; a < ND; ++a) {
      double acc[NC];
      for (int c = 0; c < NC; ++c) acc[c] = 0;
      for (int b = 0; b < ND; ++b) {
        const double d = DI(i, a, b);
        for (int c = 0; c < NC; ++c) acc[c] += d * s[c][b];
      }
      for (int c = 0; c < NC; ++c) Z(i * ND + a, c0 + c) = acc[c];
    }
  }
  KOKKOS_FORCEINLINE_FUNCTION void forward(const int i, const int c0, const int nc, const bool pairs) const {
    if (nc == 2) forward_nc<2>(i, c0, pairs);
    else forward_nc<1>(i, c0, pairs);
  }
  // backward: z_i = u_i - D_i^-1 t_i with t_i = sum_{j after i} W_ji^T z_j, scattered from row
  // j to its lower neighbours once z_j is final
  template <int NC>
  KOKKOS_FORCEINLINE_FUNCTION void backward_nc(const int i, const int c0) const {
    double zi[NC][ND];
    for (int a = 0; a < ND; ++a) {
      double acc[NC];
      for (int c = 0; c < NC; ++c) acc[c] = 0;
      for (int b = 0; b < ND; ++b) {
        const double d = DI(i, a, b);
        for (int c = 0; c < NC; ++c) acc[c] += d * T(i * ND + b, c0 + c);
      }
      for (int c = 0; c < NC; ++c) {
        zi[c][a] = Z(i * ND + a, c0 + c) - acc[c];
        Z(i * ND + a, c0 + c) = zi[c][a];
      }
    }
    for (int e = lo(i); e < lo(i + 1); ++e) {
      const int rj = col(e) * ND;
      for (int b = 0; b < ND; ++b) {
        double acc[NC];
        for (int c = 0; c < NC; ++c) acc[c] = 0;
        for (int a = 0; a < ND; ++a) {
          const double wab = WW(e, a, b);
          for (int c = 0; c < NC; ++c) acc[c] += wab * zi[c][a];
        }
        for (int c = 0; c < NC; ++c) T(rj + b, c0 + c) += acc[c];
      }
    }
  }
  KOKKOS_FORCEINLINE_FUNCTION void backward(const int i, const int c0, const int nc) const {
    if (nc == 2) backward_nc<2>(i, c0);
    else backward_nc<1>(i, c0);
  }
  KOKKOS_INLINE_FUNCTION void zero_t(const int i_beg, const int i_end, const int c0, const int nc) const {
    for (int c = 0; c < nc; ++c)
      for (int r = i_beg * ND; r < i_end * ND; ++r) T(r, c0 + c) = 0;
  }
  KOKKOS_INLINE_FUNCTION double dot(const int i_beg, const int i_end, const int c) const {
    double d = 0;
    for (int r = i_beg * ND; r < i_end * ND; ++r) d += R(r, c) * Z(r, c);
    return d;
  }
};
}  // namespace ic0_detail

template <class Exec, int DIM>
int BlockIC0<Exec, DIM>::domains_for(int n, int chunk_rows) {
  int m = 1;
  while (2 * m <= kMaxDomains && n / (2 * m) >= chunk_rows) m *= 2;
  return m;
}

// Every allocation of a factorisation, before it starts (a host team may not allocate): the
// per-particle views, the separator list, the lower blocks (one per active pair at most: each
// active pair is a lower block of exactly the row of its later end), the sweeps' scratch
template <class Exec, int DIM>
void BlockIC0<Exec, DIM>::reserve(const ResistanceOperator<Exec, DIM>& R) {
  const int n = n_;
  if ((int)lo_offsets.extent(0) != n + 1) lo_offsets = IView1D<Mem>("lfdem::ic0_offsets", n + 1);
  if ((int)Dinv.extent(0) != n) Dinv = BlockView("lfdem::ic0_dinv", n);
  if ((int)sep.extent(0) != n) sep = IView1D<Mem>("lfdem::ic0_sep", n);
  if (m_ > 1 && (int)sep_list.extent(0) != n) sep_list = IView1D<Mem>("lfdem::ic0_sep_list", n);
  const int need = R.active_pairs();
  if ((int)lo_col.extent(0) < need) {
    const int cap = grown_capacity(need, R.npairs());
    lo_col = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::ic0_col"), cap);
    lo_pair = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::ic0_pair"), cap);
    W = BlockView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::ic0_W"), cap);
  }
  // the column-split sweeps' output, only where apply_dot splits the columns over threads
  const bool split = m_ == 1 && Exec().concurrency() > 1;
  if (split && (int)zs_.extent(0) != n * ND) zs_ = Scratch("lfdem::ic0_zs", n * ND, 2);
  if (!split) zs_ = Scratch();
  size_sweep_scratch();
}

// the sweeps' accumulator and per-domain r.z for n_ particles in chunks() domains
template <class Exec, int DIM>
void BlockIC0<Exec, DIM>::size_sweep_scratch() {
  if ((int)t_.extent(0) != n_ * ND) t_ = Scratch("lfdem::ic0_t", n_ * ND, 2);
  if ((int)dots_.extent(0) != chunks()) {
    dots_ = Kokkos::View<double* [2], Mem>("lfdem::ic0_dots", chunks());
    dots_host_ = Kokkos::create_mirror_view(dots_);
  }
}

// The pattern into the reserved views: the separator and its list, the lower blocks per row.
// Its loops are for_rows / scan_rows, so that factor() can run it in a host team; nsep and nnz
// come back by value (every member computes the same). False: the lower blocks did not fit
// (not after reserve(); kept as a guard).
template <class Exec, int DIM>
bool BlockIC0<Exec, DIM>::build_pattern(const ResistanceOperator<Exec, DIM>& R, int& nsep, int& nnz) {
  const int n = n_;
  nsep = nnz = 0;
  auto lo = lo_offsets;
  auto S = sep;
  const bool pairs = R.has_pair_blocks() && R.pt.full_offsets.extent(0) > 0;
  if (!pairs || n == 0) {
    for_rows<Exec>(
        "lfdem::ic0_pattern_none", n + 1, KOKKOS_LAMBDA(const int i) {
          lo(i) = 0;
          if (i < n) S(i) = 0;
        });
    return true;
  }
  auto offs = R.pt.full_offsets;
  auto fp = R.pt.full_pairs;
  auto p0 = R.pt.p0, p1 = R.pt.p1;
  auto kd = R.kind;
  const int m = m_;
  const bool has_sep = m > 1;
  // separator: a particle with an active pair into a lower-numbered domain (so every pair
  // between two domains has an end in the separator, and domain interiors never couple)
  for_rows<Exec>(
      "lfdem::ic0_separator", n, KOKKOS_LAMBDA(const int i) {
        int s = 0;
        if (has_sep) {
          const int di = ic0_detail::domain_of(i, n, m);
          for (int e = offs(i); e < offs(i + 1); ++e) {
            const int k = fp(e);
            if (kd(k) == PairNone) continue;
            const int j = p0(k) == i ? p1(k) : p0(k);
            if (ic0_detail::domain_of(j, n, m) < di) s = 1;
          }
        }
        S(i) = s;
      });
  if (has_sep) {
    auto SL = sep_list;
    scan_rows<Exec>(
        "lfdem::ic0_separator_list", n,
        KOKKOS_LAMBDA(const int i, int& upd, const bool final) {
          if (S(i)) {
            if (final) SL(upd) = i;
            ++upd;
          }
        },
        nsep);
  }
  // count -> scan: row i keeps the active pairs whose other particle comes before it
  scan_rows<Exec>(
      "lfdem::ic0_pattern_scan", n,
      KOKKOS_LAMBDA(const int i, int& upd, const bool final) {
        int c = 0;
        const int ki = ic0_detail::rank_key(S, i, n, has_sep);
        for (int e = offs(i); e < offs(i + 1); ++e) {
          const int k = fp(e);
          if (kd(k) == PairNone) continue;
          const int j = p0(k) == i ? p1(k) : p0(k);
          if (ic0_detail::rank_key(S, j, n, has_sep) < ki) ++c;
        }
        if (final) lo(i) = upd;
        upd += c;
        if (final && i == n - 1) lo(n) = upd;
      },
      nnz);
  if ((int)lo_col.extent(0) < nnz) return false;
  auto col = lo_col, pr = lo_pair;
  // fill, then sort each row by rank (insertion sort: rows hold a handful of entries);
  // the result does not depend on the full list's order, so it is deterministic.
  for_rows<Exec>(
      "lfdem::ic0_pattern_fill", n, KOKKOS_LAMBDA(const int i) {
        const int b = lo(i);
        const int ki = ic0_detail::rank_key(S, i, n, has_sep);
        int pos = b;
        for (int e = offs(i); e < offs(i + 1); ++e) {
          const int k = fp(e);
          if (kd(k) == PairNone) continue;
          const int j = p0(k) == i ? p1(k) : p0(k);
          const int kj = ic0_detail::rank_key(S, j, n, has_sep);
          if (kj >= ki) continue;
          int q = pos++;
          while (q > b && ic0_detail::rank_key(S, col(q - 1), n, has_sep) > kj) {
            col(q) = col(q - 1);
            pr(q) = pr(q - 1);
            --q;
          }
          col(q) = j;
          pr(q) = k;
        }
      });
  return true;
}

// One factorisation at shift alpha; fixed = the pivots replaced (local_pivots). Loops:
// count_rows, so that it runs in a host team too.
template <class Exec, int DIM>
bool BlockIC0<Exec, DIM>::numeric(const ResistanceOperator<Exec, DIM>& R, double alpha, int nnz, int nsep,
                                  int& fixed) {
  const int n = n_, m = m_;
  const bool pairs = nnz > 0;
  const ic0_detail::RowFactor<ND, IView1D<Mem>, BlockView, IView1D<Mem>> row{
      lo_offsets, lo_col, lo_pair, R.pt.p1, R.diag, R.off, W, Dinv, sep, n, m > 1, 1.0 + alpha, local_pivots_};
  auto S = sep;
  int bad = 0, fix = 0, fix_sep = 0;
  // One work item per domain: within it the factorisation is a sequential recurrence over its
  // interior particles; then the separator, in one work item after every domain.
  count_rows<Exec>(
      "lfdem::ic0_factor", m,
      KOKKOS_LAMBDA(const int d, int& nbad, int& nfix) {
        const int i_end = ic0_detail::domain_begin(d + 1, n, m);
        for (int i = ic0_detail::domain_begin(d, n, m); i < i_end; ++i) {
          if (m > 1 && S(i)) continue;
          const int st = row(i, pairs);
          if (st < 0) {
            nbad += 1;
            return;
          }
          nfix += st;
        }
      },
      bad, fix);
  if (bad == 0 && nsep > 0) {
    auto SL = sep_list;
    const int ns = nsep;
    count_rows<Exec>(
        "lfdem::ic0_factor_separator", 1,
        KOKKOS_LAMBDA(const int, int& nbad, int& nfix) {
          for (int s = 0; s < ns; ++s) {
            const int st = row(SL(s), pairs);
            if (st < 0) {
              nbad += 1;
              return;
            }
            nfix += st;
          }
        },
        bad, fix_sep);
  }
  fixed = fix + fix_sep;
  return bad == 0;
}

// The pattern and the first shift that factors; on a host of several threads (set_team) in
// one host team: the ~6 loops of a factorisation as one OpenMP region (each was a Kokkos region
// of its own: perf/README.md "Session 19"). Integer sums only, so the same factor either way.
template <class Exec, int DIM>
bool BlockIC0<Exec, DIM>::factor(const ResistanceOperator<Exec, DIM>& R) {
  n_ = R.n();
  m_ = n_ > 0 ? domains_for(n_, chunk_rows_) : 1;
  reserve(R);
  struct Out {
    bool fits = true, ok = false;
    int nsep = 0, nnz = 0, fixed = 0;
    double shift = -1;
  };
  auto run = [&](Out& o) {
    o.fits = build_pattern(R, o.nsep, o.nnz);
    if (!o.fits) return;
    static const double shifts[] = {0.0, 1e-3, 1e-2, 1e-1, 1.0};
    for (double a : shifts) {
      if (numeric(R, a, o.nnz, o.nsep, o.fixed)) {
        o.ok = true;
        o.shift = a;
        return;
      }
    }
  };
  Out out;
  bool done = false;
  if constexpr (RowChunk<Exec>::host) {
    if (opens_host_team<Exec>(team_)) {
      run_host_team(Exec().concurrency(), [&]() {
        Out o;
        run(o);
        if (host_team_rank() == 0) out = o;
      });
      done = true;
    }
  }
  if (!done) run(out);
  if (!out.fits) throw std::logic_error("BlockIC0::factor: the lower blocks exceed the reserved active pairs");
  nsep_ = out.nsep;
  nnz_ = out.nnz;
  local_fixed_ = out.fixed;
  shift_ = out.shift;
  return out.ok;
}

template <class Exec, int DIM>
void BlockIC0<Exec, DIM>::share_factor(const BlockIC0& f) {
  // all of f (its views shared), then this object's own scratch back
  const Scratch t = t_;
  const auto d = dots_;
  const auto dh = dots_host_;
  *this = f;
  t_ = t;
  dots_ = d;
  dots_host_ = dh;
  zs_ = Scratch();  // apply_dot's column split is for two columns in one call
  size_sweep_scratch();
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
  // One domain: its sweeps are one sequential recurrence. With two columns and more than one
  // thread, one work item per column (into the column-separated scratch); otherwise one
  // sweeping both columns together (every block read once for both), straight into z. Same
  // arithmetic either way. Several domains: sweeps_domains.
  const int ngroups = (m_ == 1 && ncols == 2 && (int)zs_.extent(0) == n_ * ND) ? 2 : 1;
  if (m_ > 1) {
    sweeps_domains(r, z, ncols);
  } else if (ngroups == 1) {
    sweeps(r, z, ncols, 1);
  } else {
    sweeps(r, zs_, ncols, 2);
    auto Z = z;
    auto ZS = zs_;
    for_rows<Exec>(
        "lfdem::ic0_scatter_cols", n_ * ND, KOKKOS_LAMBDA(const int q) {
          Z(q, 0) = ZS(q, 0);
          Z(q, 1) = ZS(q, 1);
        });
  }
  // domain order: deterministic. A host-task thread (kernels/host_tasks.hpp) or host-team member
  // (kernels/host_team.hpp) skips the deep_copy, which may fence or call profiling hooks from
  // two threads: on a host space the mirror is dots_ itself
  bool copy = true;
  if constexpr (RowChunk<Exec>::host) copy = !inline_dispatch() && current_host_team() == nullptr;
  auto hd = dots_host_;
  if (copy) Kokkos::deep_copy(hd, dots_);
  for (int q = 0; q < chunks(); ++q) {
    rz[0] += hd(q, 0);
    if (ncols > 1) rz[1] += hd(q, 1);
  }
}

template <class Exec, int DIM>
template <class ZV>
void BlockIC0<Exec, DIM>::sweeps(const MultiVec<Mem>& r, const ZV& z, int ncols, int ngroups) const {
  const int n = n_;
  auto DOT = dots_;
  const ic0_detail::RowSweep<ND, IView1D<Mem>, BlockView, MultiVec<Mem>, ZV, Scratch> rs{
      lo_offsets, lo_col, W, Dinv, r, z, t_};
  const bool pairs = nnz_ > 0;
  const int cpw = ncols / ngroups;
  for_rows<Exec>(
      "lfdem::ic0_sweeps", ngroups, KOKKOS_LAMBDA(const int w) {
        const int c0 = w * cpw, nc = cpw;
        for (int i = 0; i < n; ++i) rs.forward(i, c0, nc, pairs);
        if (pairs) {
          rs.zero_t(0, n, c0, nc);
          for (int i = n - 1; i >= 0; --i) rs.backward(i, c0, nc);
        }
        for (int c = 0; c < nc; ++c) DOT(0, c0 + c) = rs.dot(0, n, c0 + c);
      });
}

template <class Exec, int DIM>
void BlockIC0<Exec, DIM>::sweeps_domains(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const {
  const int n = n_, m = m_, ns = nsep_;
  auto DOT = dots_;
  auto S = sep;
  auto SL = sep_list;
  const ic0_detail::RowSweep<ND, IView1D<Mem>, BlockView, MultiVec<Mem>, MultiVec<Mem>, Scratch> rs{
      lo_offsets, lo_col, W, Dinv, r, z, t_};
  const bool pairs = nnz_ > 0;
  // 1. forward over each domain's interior (in parallel), clearing the backward accumulator
  for_rows<Exec>(
      "lfdem::ic0_sweeps_forward", m, KOKKOS_LAMBDA(const int d) {
        const int i_beg = ic0_detail::domain_begin(d, n, m), i_end = ic0_detail::domain_begin(d + 1, n, m);
        for (int i = i_beg; i < i_end; ++i)
          if (!S(i)) rs.forward(i, 0, ncols, pairs);
        rs.zero_t(i_beg, i_end, 0, ncols);
      });
  // 2. the separator: forward, then backward (scattering into every domain's interior)
  if (ns > 0)
    for_rows<Exec>(
        "lfdem::ic0_sweeps_separator", 1, KOKKOS_LAMBDA(const int) {
          for (int s = 0; s < ns; ++s) rs.forward(SL(s), 0, ncols, pairs);
          for (int s = ns - 1; s >= 0; --s) rs.backward(SL(s), 0, ncols);
        });
  // 3. backward over each domain's interior (in parallel), then its rows' r.z
  for_rows<Exec>(
      "lfdem::ic0_sweeps_backward", m, KOKKOS_LAMBDA(const int d) {
        const int i_beg = ic0_detail::domain_begin(d, n, m), i_end = ic0_detail::domain_begin(d + 1, n, m);
        if (pairs)
          for (int i = i_end - 1; i >= i_beg; --i)
            if (!S(i)) rs.backward(i, 0, ncols);
        for (int c = 0; c < ncols; ++c) DOT(d, c) = rs.dot(i_beg, i_end, c);
      });
}

LFDEM_INSTANTIATE(LFDEM_IC0_SIGNATURES, )

}  // namespace lfdem
