// Resistance operator: pair blocks, block-diagonal preconditioner, matrix-free apply, hydro
// right-hand side and the assembled CrsMatrix. See kernels/resistance.hpp.
#include "kernels/resistance.hpp"

#include "kernels/row_reduce.hpp"

#include <algorithm>
#include <stdexcept>
#include <vector>

namespace lfdem {

namespace {
// entry q of the coefficient views: the size-ratio coefficients of radii a0 (p0), a1 (p1)
template <class RCV, class SCV>
KOKKOS_INLINE_FUNCTION void store_coeffs(const RCV& RC, const SCV& SC, int q, double a0, double a1) {
  lub::ResistanceCoeffs c;
  lub::resistance_coeffs(a0, a1, c);
  RC(q) = c;
  lub::StrainCoeffs s;
  lub::strain_coeffs(a0, a1, s);
  SC(q) = s;
}
}  // namespace

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::size_coeffs(int entries) {
  if ((int)rcoef.extent(0) == entries) return;
  rcoef = Kokkos::View<lub::ResistanceCoeffs*, Mem>(
      Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::R_rcoef"), entries);
  scoef = Kokkos::View<lub::StrainCoeffs*, Mem>(
      Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::R_scoef"), entries);
}

template <class Exec, int DIM>
bool ResistanceOperator<Exec, DIM>::index_pairs(const Particles<Mem>& p, const PairTable<Mem>& table) {
  const int np = table.npairs, m = (int)radius_values_.extent(0);
  if (m == 0) return false;
  auto p0 = table.p0, p1 = table.p1;
  auto rad = p.radius;
  auto val = radius_values_;
  auto CI = coef_index;
  int missing = 0;
  Kokkos::parallel_reduce(
      "lfdem::R_coef_index", Kokkos::RangePolicy<Exec>(0, np),
      KOKKOS_LAMBDA(const int k, int& miss) {
        const double a0 = rad(p0(k)), a1 = rad(p1(k));
        int c0 = -1, c1 = -1;
        for (int q = 0; q < m; ++q) {
          if (val(q) == a0) c0 = q;
          if (val(q) == a1) c1 = q;
        }
        if (c0 < 0 || c1 < 0) ++miss;
        CI(k) = c0 < 0 || c1 < 0 ? 0 : c0 * m + c1;
      },
      missing);
  return missing == 0;
}

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::refresh_coeffs(const Particles<Mem>& p, const PairTable<Mem>& table) {
  const int np = table.npairs;
  if (table.generation != 0 && table.generation == coef_generation_) return;  // one number, one table
  coef_generation_ = table.generation;
  if ((int)coef_index.extent(0) != np)
    coef_index = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::R_coef_index"), np);
  if (np == 0) return;
  // the radii of the last table: each pair's entry found among them on the device (no host
  // copy per table); any radius not among them: the distinct radii again, on the host
  if (index_pairs(p, table)) return;
  const int n = p.n;
  int m = max_radius_classes_ + 1;  // polydisperse before, as many particles: per pair again
  if (!(per_pair_n_ == n && n > 0)) {
    auto rh = Kokkos::create_mirror_view(p.radius);
    Kokkos::deep_copy(rh, p.radius);
    std::vector<double> u(rh.data(), rh.data() + n);
    std::sort(u.begin(), u.end());
    u.erase(std::unique(u.begin(), u.end()), u.end());
    m = (int)u.size();
    if (m <= max_radius_classes_) {
      // few radii: one entry per ordered pair of them, (index of p0's) m + (index of p1's)
      radius_values_ = View1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::R_radius_values"), m);
      auto vh = Kokkos::create_mirror_view(radius_values_);
      for (int q = 0; q < m; ++q) vh(q) = u[q];
      Kokkos::deep_copy(radius_values_, vh);
      size_coeffs(m * m);
      auto val = radius_values_;
      auto RC = rcoef;
      auto SC = scoef;
      Kokkos::parallel_for(
          "lfdem::R_pair_coeffs", Kokkos::RangePolicy<Exec>(0, m * m), KOKKOS_LAMBDA(const int q) {
            store_coeffs(RC, SC, q, val(q / m), val(q % m));
          });
      per_pair_n_ = -1;
      index_pairs(p, table);  // every radius is among them now
      return;
    }
  }
  // polydisperse: one entry per pair
  radius_values_ = View1D<Mem>();
  per_pair_n_ = n;
  size_coeffs(np);
  auto p0 = table.p0, p1 = table.p1;
  auto rad = p.radius;
  auto RC = rcoef;
  auto SC = scoef;
  auto CI = coef_index;
  Kokkos::parallel_for(
      "lfdem::R_pair_coeffs", Kokkos::RangePolicy<Exec>(0, np), KOKKOS_LAMBDA(const int k) {
        store_coeffs(RC, SC, k, rad(p0(k)), rad(p1(k)));
        CI(k) = k;
      });
}

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::build(const Particles<Mem>& p, const PairTable<Mem>& table,
                                          const IView1D<Mem>& contact_state,
                                          const HydroSettings& hs) {
  hs_ = hs;
  pt = table;
  parts = p;
  const int n = p.n;
  const int np = table.npairs;
  if ((int)diag.extent(0) != n) {
    diag = BlockView("lfdem::R_diag", n);
    dinv = BlockView("lfdem::R_dinv", n);
  }
  if ((int)kind.extent(0) != np) {
    kind = IView1D<Mem>("lfdem::R_kind", np);
    sx = View1D<Mem>("lfdem::R_sx", np);
    sy = View1D<Mem>("lfdem::R_sy", np);
    d0 = BlockView("lfdem::R_d0", np);
    d1 = BlockView("lfdem::R_d1", np);
    off = BlockView("lfdem::R_off", np);
  }
  n_ = n;
  npairs_ = np;
  n_active_ = n_lub_ = n_dash_ = 0;
  if ((int)rowoff.extent(0) != n + 1) rowoff = IView1D<Mem>("lfdem::R_rowoff", n + 1);
  refresh_coeffs(p, table);
  // the two phases; on a host of several threads (set_team) as one host team (seven Kokkos
  // regions per step were one each: perf/README.md "Session 19"), the row copy grown between
  // them only where it does not fit (then the second phase after the team). Integer sums
  // only: the same blocks either way.
  int cnt[4] = {0, 0, 0, 0}, bad = 0;  // active, lubricated, dashpot pairs, row entries
  bool pairs_done = false, diag_done = false;
  if constexpr (RowChunk<Exec>::host) {
    if (opens_host_team<Exec>(team_)) {
      const int cap = (int)rowblk.extent(0);
      run_host_team(Exec().concurrency(), [&]() {
        int c[4], b = 0;
        build_pairs(contact_state, c[0], c[1], c[2], c[3]);
        const bool fits = c[3] <= cap;
        if (fits) build_diag(b);
        if (host_team_rank() == 0) {
          for (int q = 0; q < 4; ++q) cnt[q] = c[q];
          bad = b;
          pairs_done = true;
          diag_done = fits;
        }
      });
    }
  }
  if (!pairs_done) build_pairs(contact_state, cnt[0], cnt[1], cnt[2], cnt[3]);
  n_active_ = cnt[0];
  n_lub_ = cnt[1];
  n_dash_ = cnt[2];
  if (!diag_done) {
    const int nrow_entries = cnt[3];
    if ((int)rowblk.extent(0) < nrow_entries) {
      const int cap = grown_capacity(nrow_entries, 2 * np);  // each pair sits in two rows
      rowblk = BlockView(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::R_rowblk"), cap);
      rownbr = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::R_rownbr"), cap);
    }
    build_diag(bad);
  }
  n_bad_diag_ = bad;
}

// build()'s first phase: each pair's kind, coefficients and blocks, the counts, and the
// offsets of the row copy (RO, a scan over the rows' active entries); loops of
// kernels/row_reduce.hpp only and no allocation, so that it runs in a host team
template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::build_pairs(const IView1D<Mem>& contact_state, int& na, int& nl, int& nd,
                                                int& nrow_entries) {
  na = nl = nd = nrow_entries = 0;
  const int np = npairs_, n = n_;
  auto RC = rcoef;
  auto CI = coef_index;
  auto p0 = pt.p0, p1 = pt.p1;
  auto nvec = pt.nvec;
  auto dist = pt.dist;
  auto xiv = pt.xi;
  auto rad = parts.radius;
  auto kd = kind;
  auto vx = sx, vy = sy;
  auto D0 = d0, D1 = d1, OF = off;
  const bool use_state = contact_state.extent(0) == (size_t)np && np > 0;
  auto st = contact_state;
  const int lub = hs_.lub_model;
  const double delta = hs_.delta, lmg = hs_.lub_max_gap, cn = hs_.dash_cn, ct = hs_.dash_ct;
  const bool dash = hs_.dashpots();

  if (np > 0) {
    for_rows<Exec>(
        "lfdem::R_pair_blocks", np, KOKKOS_LAMBDA(const int k) {
          const int i = p0(k), j = p1(k);
          const double a0 = rad(i), a1 = rad(j);
          const double xi = xiv(k);
          const bool contact = use_state ? (st(k) >= 1) : (xi <= 0);
          int kk = PairNone;
          double cx = 0, cy = 0;
          if (contact) {
            if (dash) {
              kk = PairDashpot;
              cx = cn;
              cy = ct;
            }
          } else if (lub > 0 && xi > 0 && dist(k) < lub::lubrication_range(a0, a1, lmg)) {
            kk = PairLub;
            lub::gap_functions(xi, delta, cx, cy);
            if (lub == 1) cy = 0;
          }
          kd(k) = kk;
          vx(k) = cx;
          vy(k) = cy;
          const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
          if (kk == PairNone) {
            for (int a = 0; a < ND; ++a)
              for (int b = 0; b < ND; ++b) {
                D0(k, a, b) = 0;
                D1(k, a, b) = 0;
                OF(k, a, b) = 0;
              }
            return;
          }
          const lub::ResistanceCoeffs& c = RC(CI(k));
          double XA[4], YA[4], YB[4], YC[4];
          for (int q = 0; q < 4; ++q) {
            XA[q] = c.XA[q] * cx;
            YA[q] = c.YA[q] * cy;
            YB[q] = c.YB[q] * cy;
            YC[q] = c.YC[q] * cy;
          }
          fill_pair_block<DIM>(D0, k, XA[0], YA[0], YB[0], YB[0], YC[0], n);
          fill_pair_block<DIM>(D1, k, XA[3], YA[3], YB[3], YB[3], YC[3], n);
          // block (row p1, column p0): A^21 = A^12, torque on p1 from U0: YB_21, force on p1
          // from W0: (B^12)^T -> YB_12; C^21 = C^12.
          fill_pair_block<DIM>(OF, k, XA[1], YA[1], YB[2], YB[1], YC[1], n);
        });
    count_rows<Exec>(
        "lfdem::R_count", np,
        KOKKOS_LAMBDA(const int k, int& a, int& l, int& d) {
          const int v = kd(k);
          a += v != PairNone ? 1 : 0;
          l += v == PairLub ? 1 : 0;
          d += v == PairDashpot ? 1 : 0;
        },
        na, nl, nd);
  }
  auto offs = pt.full_offsets;
  auto fp = pt.full_pairs;
  const bool have_pairs = np > 0 && offs.extent(0) > 0;
  // active entries per row -> scan -> offsets of the compacted row-ordered block copy
  auto RO = rowoff;
  if (have_pairs) {
    scan_rows<Exec>(
        "lfdem::R_row_scan", n,
        KOKKOS_LAMBDA(const int i, int& upd, const bool final) {
          int c = 0;
          for (int e = offs(i); e < offs(i + 1); ++e) c += kd(fp(e)) != PairNone ? 1 : 0;
          if (final) RO(i) = upd;
          upd += c;
          if (final && i == n - 1) RO(n) = upd;
        },
        nrow_entries);
  } else {
    for_rows<Exec>("lfdem::R_row_zero", n + 1, KOKKOS_LAMBDA(const int i) { RO(i) = 0; });
  }
}

// build()'s second phase: the diagonal blocks (drag + the pairs' diagonal blocks, gathered)
// and their inverses, and the row copy of the off-diagonal blocks (rowblk holds the entries
// the first phase counted); bad = the failed inversions
template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::build_diag(int& bad) {
  const int np = npairs_, n = n_;
  auto p0 = pt.p0, p1 = pt.p1;
  auto rad = parts.radius;
  auto kd = kind;
  auto D0 = d0, D1 = d1, OF = off;
  auto offs = pt.full_offsets;
  auto fp = pt.full_pairs;
  const bool have_pairs = np > 0 && offs.extent(0) > 0;
  auto DG = diag, DI = dinv;
  const double sd = hs_.sd;
  auto RO = rowoff;
  auto RB = rowblk;
  auto RN = rownbr;
  count_rows<Exec>(
      "lfdem::R_diag", n,
      KOKKOS_LAMBDA(const int i, int& nbad) {
        double A[ND][ND];
        for (int a = 0; a < ND; ++a)
          for (int b = 0; b < ND; ++b) A[a][b] = 0;
        const double ai = rad(i);
        const int ntr = DIM == 3 ? 3 : 2;
        for (int a = 0; a < ntr; ++a) A[a][a] = sd * ai;
        for (int a = ntr; a < ND; ++a) A[a][a] = sd * ai * ai * ai * (4.0 / 3);
        if (have_pairs) {
          int q = RO(i);  // next entry of the compacted row copy (active pairs, full-list order)
          for (int e = offs(i); e < offs(i + 1); ++e) {
            const int k = fp(e);
            if (kd(k) == PairNone) continue;
            const bool mine0 = p0(k) == i;
            RN(q) = mine0 ? p1(k) : p0(k);
            if (mine0) {
              for (int a = 0; a < ND; ++a)
                for (int b = 0; b < ND; ++b) {
                  A[a][b] += D0(k, a, b);
                  RB(q, a, b) = OF(k, b, a);  // block (p0, p1) = off^T
                }
            } else {
              for (int a = 0; a < ND; ++a)
                for (int b = 0; b < ND; ++b) {
                  A[a][b] += D1(k, a, b);
                  RB(q, a, b) = OF(k, a, b);  // block (p1, p0) = off
                }
            }
            ++q;
          }
        }
        double Ai[ND][ND];
        const bool ok = spd_inverse<ND>(A, Ai);
        if (!ok) {
          // not positive definite (sd = 0 and a free degree of freedom): Jacobi fallback
          ++nbad;
          for (int a = 0; a < ND; ++a)
            for (int b = 0; b < ND; ++b) Ai[a][b] = (a == b && A[a][a] > 0) ? 1.0 / A[a][a] : 0.0;
        }
        for (int a = 0; a < ND; ++a)
          for (int b = 0; b < ND; ++b) {
            DG(i, a, b) = A[a][b];
            DI(i, a, b) = Ai[a][b];
          }
      },
      bad);
}

template <class Exec, int DIM>
template <int NC>
void ResistanceOperator<Exec, DIM>::apply_dot_nc(const MultiVec<Mem>& x, const MultiVec<Mem>& y, double xy[2]) const {
  const int n = n_;
  xy[0] = xy[1] = 0;
  if (n == 0) return;
  auto offs = pt.full_offsets;
  auto RO = rowoff;
  auto RN = rownbr;
  auto RB = rowblk;
  auto DG = diag;
  auto X = x, Y = y;
  const bool pairs = n_active_ > 0 && offs.extent(0) > 0;
  constexpr int nc = NC;  // compile-time column count: the inner loops unroll
  double d0 = 0, d1 = 0;
  reduce_rows<Exec>(
      "lfdem::R_apply", n, KOKKOS_LAMBDA(const int i, double& s0, double& s1) {
        // acc[a][c]: row dof a, column c -- the columns innermost, as x and y store them, so
        // that each block entry multiplies a contiguous pair (one SIMD lane per column)
        double acc[ND][NC];
        const int ri = i * ND;
        for (int a = 0; a < ND; ++a) {
          double s[NC];
          for (int c = 0; c < nc; ++c) s[c] = 0;
          for (int b = 0; b < ND; ++b) {
            const double m = DG(i, a, b);
            for (int c = 0; c < nc; ++c) s[c] += m * X(ri + b, c);
          }
          for (int c = 0; c < nc; ++c) acc[a][c] = s[c];
        }
        if (pairs) {
          // row-ordered copy of the active blocks: contiguous reads
          for (int e = RO(i); e < RO(i + 1); ++e) {
            const int rj = RN(e) * ND;
            double xj[ND][NC];
            for (int b = 0; b < ND; ++b)
              for (int c = 0; c < nc; ++c) xj[b][c] = X(rj + b, c);
            for (int a = 0; a < ND; ++a) {
              double s[NC];
              for (int c = 0; c < nc; ++c) s[c] = 0;
              for (int b = 0; b < ND; ++b) {
                const double m = RB(e, a, b);
                for (int c = 0; c < nc; ++c) s[c] += m * xj[b][c];
              }
              for (int c = 0; c < nc; ++c) acc[a][c] += s[c];
            }
          }
        }
        for (int a = 0; a < ND; ++a)
          for (int c = 0; c < nc; ++c) Y(ri + a, c) = acc[a][c];
        for (int a = 0; a < ND; ++a) s0 += X(ri + a, 0) * acc[a][0];
        if constexpr (NC > 1)
          for (int a = 0; a < ND; ++a) s1 += X(ri + a, 1) * acc[a][1];
      },
      d0, d1);
  xy[0] = d0;
  xy[1] = d1;
}

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::apply_dot(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int ncols,
                                              double xy[2]) const {
  if (ncols < 1 || ncols > 2) throw std::invalid_argument("ResistanceOperator::apply: 1 or 2 columns");
  if (ncols == 2) apply_dot_nc<2>(x, y, xy);
  else apply_dot_nc<1>(x, y, xy);
}

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::apply(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int ncols) const {
  double xy[2];
  apply_dot(x, y, ncols, xy);  // the dot products ride along with the gather at no extra traffic
}

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::precondition_dot(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols,
                                                     double rz[2]) const {
  const int n = n_;
  rz[0] = rz[1] = 0;
  if (n == 0) return;
  auto DI = dinv;
  auto R = r, Z = z;
  const int nc = ncols;
  double d0 = 0, d1 = 0;
  reduce_rows<Exec>(
      "lfdem::R_precondition", n, KOKKOS_LAMBDA(const int i, double& s0, double& s1) {
        const int ri = i * ND;
        for (int c = 0; c < nc; ++c) {
          double v[ND];
          for (int b = 0; b < ND; ++b) v[b] = R(ri + b, c);
          double d = 0;
          for (int a = 0; a < ND; ++a) {
            double s = 0;
            for (int b = 0; b < ND; ++b) s += DI(i, a, b) * v[b];
            Z(ri + a, c) = s;
            d += v[a] * s;
          }
          if (c == 0) s0 += d;
          else s1 += d;
        }
      },
      d0, d1);
  rz[0] = d0;
  rz[1] = d1;
}

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::precondition(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const {
  double rz[2];
  precondition_dot(r, z, ncols, rz);
}

template <class Exec, int DIM>
void ResistanceOperator<Exec, DIM>::hydro_rhs(const MultiVec<Mem>& b, int col,
                                              bool accumulate, unsigned which) const {
  const int n = n_;
  if (n == 0) return;
  auto offs = pt.full_offsets;
  auto fp = pt.full_pairs;
  auto p0 = pt.p0;
  auto p1 = pt.p1;
  auto nvec = pt.nvec;
  auto dist = pt.dist;
  auto rad = parts.radius;
  auto kd = kind;
  auto vx = sx, vy = sy;
  auto D0 = d0, D1 = d1, OF = off;
  auto SC = scoef;
  auto CI = coef_index;
  auto B = b;
  const bool pairs = n_active_ > 0 && offs.extent(0) > 0;
  const bool tang = hs_.lub_model == 2;
  const bool approx = hs_.approx_dashpot_torque;
  const bool dash_t = hs_.dash_ct > 0;
  const int cc = col;
  const bool acc_in = accumulate;
  const bool want_lub = (which & RhsLubrication) != 0, want_dash = (which & RhsDashpot) != 0;
  Kokkos::parallel_for(
      "lfdem::R_hydro_rhs", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int i) {
        double F[3] = {0, 0, 0}, T[3] = {0, 0, 0};
        double out[ND];
        for (int a = 0; a < ND; ++a) out[a] = 0;
        if (pairs) {
          for (int e = offs(i); e < offs(i + 1); ++e) {
            const int k = fp(e);
            const int kk = kd(k);
            if (kk == PairNone) continue;
            if (kk == PairLub ? !want_lub : !want_dash) continue;
            const bool first = p0(k) == i;
            const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
            if (kk == PairLub) {
              const lub::StrainCoeffs& s = SC(CI(k));
              const double cX = vx(k), cY = vy(k);
              // p0 uses [0]+[2], p1 uses [1]+[3] (sum over beta of F_{beta alpha})
              const int q0 = first ? 0 : 1, q1 = first ? 2 : 3;
              const double XG = (s.XG[q0] + s.XG[q1]) * cX;
              const double YG = tang ? (s.YG[q0] + s.YG[q1]) * cY : 0.0;
              const double YH = tang ? (s.YH[q0] + s.YH[q1]) * cY : 0.0;
              // E^ = simple shear: E_xz = E_zx = 1/2
              const double En[3] = {0.5 * n[2], 0.0, 0.5 * n[0]};
              const double nEn = n[0] * n[2];
              const double cg = (XG - 2 * YG) * nEn;
              for (int a = 0; a < 3; ++a) F[a] += cg * n[a] + 2 * YG * En[a];
              if (tang) {
                const double nxE[3] = {n[1] * En[2] - n[2] * En[1], n[2] * En[0] - n[0] * En[2],
                                       n[0] * En[1] - n[1] * En[0]};
                for (int a = 0; a < 3; ++a) T[a] += 2 * YH * nxE[a];
              }
            } else {
              // dashpot: -R_pair . U^inf. Up to a rigid motion of the pair (in the null space of
              // the pair block) the affine field is (U, W) = (0, W^) at p0 and
              // (dz x^, W^) at p1's image, dz = (r1' - r0)_z.
              double u0[ND], u1[ND];
              {
                const double z0[3] = {0, 0, 0}, w[3] = {0, 0.5, 0};
                const double z1[3] = {dist(k) * n[2], 0, 0};
                pack_ft<DIM>(z0, w, u0);
                pack_ft<DIM>(z1, w, u1);
              }
              double r[ND];
              if (!approx || first) {
                for (int a = 0; a < ND; ++a) {
                  double sacc = 0;
                  if (first) {
                    for (int c2 = 0; c2 < ND; ++c2) sacc += D0(k, a, c2) * u0[c2] + OF(k, c2, a) * u1[c2];
                  } else {
                    for (int c2 = 0; c2 < ND; ++c2) sacc += OF(k, a, c2) * u0[c2] + D1(k, a, c2) * u1[c2];
                  }
                  r[a] = -sacc;
                }
              }
              if (approx) {
                // LF_DEM: exact force F0 on p0, F1 = -F0; T0 = a0 n x F0, T1 = (a1/a0) T0
                double f0[3], t0[3];
                if (!first) {
                  for (int a = 0; a < ND; ++a) {
                    double sacc = 0;
                    for (int c2 = 0; c2 < ND; ++c2) sacc += D0(k, a, c2) * u0[c2] + OF(k, c2, a) * u1[c2];
                    r[a] = -sacc;
                  }
                }
                unpack_ft<DIM>(r, f0, t0);
                double tq[3] = {0, 0, 0};
                if (dash_t) {
                  const double a0 = rad(p0(k));
                  tq[0] = a0 * (n[1] * f0[2] - n[2] * f0[1]);
                  tq[1] = a0 * (n[2] * f0[0] - n[0] * f0[2]);
                  tq[2] = a0 * (n[0] * f0[1] - n[1] * f0[0]);
                }
                if (first) {
                  for (int a = 0; a < 3; ++a) { F[a] += f0[a]; T[a] += tq[a]; }
                } else {
                  const double ratio = rad(p1(k)) / rad(p0(k));
                  for (int a = 0; a < 3; ++a) { F[a] -= f0[a]; T[a] += ratio * tq[a]; }
                }
              } else {
                for (int a = 0; a < ND; ++a) out[a] += r[a];
              }
            }
          }
        }
        double ft[ND];
        pack_ft<DIM>(F, T, ft);
        const int ri = i * ND;
        for (int a = 0; a < ND; ++a) {
          const double v = out[a] + ft[a];
          if (acc_in) B(ri + a, cc) += v;
          else B(ri + a, cc) = v;
        }
      });
}

template <class Exec, int DIM>
typename ResistanceOperator<Exec, DIM>::Crs ResistanceOperator<Exec, DIM>::assemble() const {
  const int n = n_;
  const int nrows = n * ND;
  auto offs = pt.full_offsets;
  auto fp = pt.full_pairs;
  auto p0 = pt.p0;
  auto p1 = pt.p1;
  auto kd = kind;
  auto DG = diag, OF = off;
  const bool pairs = n_active_ > 0 && offs.extent(0) > 0;
  IView1D<Mem> nblk("lfdem::crs_nblk", n);
  Kokkos::parallel_for(
      "lfdem::crs_count", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int i) {
        int c = 1;
        if (pairs)
          for (int e = offs(i); e < offs(i + 1); ++e) c += kd(fp(e)) != PairNone ? 1 : 0;
        nblk(i) = c;
      });
  IView1D<Mem> boff("lfdem::crs_boff", n + 1);
  int total_blocks = 0;
  Kokkos::parallel_scan(
      "lfdem::crs_scan", Kokkos::RangePolicy<Exec>(0, n),
      KOKKOS_LAMBDA(const int i, int& upd, const bool fin) {
        upd += nblk(i);
        if (fin) boff(i + 1) = upd;
      },
      total_blocks);
  const int nnz = total_blocks * ND * ND;
  Kokkos::View<int*, Mem> row_map("lfdem::crs_rowmap", nrows + 1);
  Kokkos::View<int*, Mem> cols("lfdem::crs_cols", nnz);
  Kokkos::View<double*, Kokkos::LayoutRight, Mem> vals("lfdem::crs_vals", nnz);
  Kokkos::parallel_for(
      "lfdem::crs_fill", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int i) {
        const int nb = nblk(i);
        const int base = boff(i) * ND * ND;
        for (int a = 0; a < ND; ++a) {
          const int row = i * ND + a;
          int pos = base + a * nb * ND;
          row_map(row) = pos;
          if (i == n - 1 && a == ND - 1) row_map(row + 1) = base + ND * nb * ND;
          for (int b = 0; b < ND; ++b) {
            cols(pos) = i * ND + b;
            vals(pos) = DG(i, a, b);
            ++pos;
          }
          if (pairs)
            for (int e = offs(i); e < offs(i + 1); ++e) {
              const int k = fp(e);
              if (kd(k) == PairNone) continue;
              if (p1(k) == i) {
                const int j = p0(k);
                for (int b = 0; b < ND; ++b) {
                  cols(pos) = j * ND + b;
                  vals(pos) = OF(k, a, b);
                  ++pos;
                }
              } else {
                const int j = p1(k);
                for (int b = 0; b < ND; ++b) {
                  cols(pos) = j * ND + b;
                  vals(pos) = OF(k, b, a);
                  ++pos;
                }
              }
            }
        }
      });
  if (n == 0) Kokkos::deep_copy(row_map, 0);
  return Crs("lfdem::R_assembled", nrows, nrows, nnz, vals, row_map, cols);
}

LFDEM_INSTANTIATE(LFDEM_RESISTANCE_SIGNATURES, )

}  // namespace lfdem
