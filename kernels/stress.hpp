#pragma once
// Particle stresslets and the box stress (docs/physics.md §4.8, §8.2).
//
// PUBLIC API. Mem = typename Exec::memory_space.
//   StressSums s = stress_sums<Exec, DIM>(R, U, ncols, cols, forces[, xz_only])
//     Sum over particles of the per-particle stresslets, per solve column and stress group
//     (src/core/stress_groups.hpp):
//       each entry of forces (the pair force terms, cols[c].forces): xF in the entry's group,
//                          split a0/(a0+a1), a1/(a0+a1) (by_radius) or 1/2, 1/2
//       contact  : xF of dashpots (total velocity), split a0/(a0+a1), a1/(a0+a1)
//       hydro    : lubrication GU (-R_SU . U~) + ME (R_SE : E^, cols[c].affine),
//                  active lubrication pairs only
//     U holds NON-AFFINE velocities (U - U^inf, W - W^inf) of each column. cols[c].affine = 1
//     means the column's total velocity is U~ + U^inf at UNIT rate (stress-control RP column,
//     or the rate-controlled solve in internal units where the rate is 1). Sums are NOT divided
//     by the volume and hold no solvent term (the caller adds 2 eta0 E and the Einstein term).
//     Components: xx, xy, xz, yy, yz, zz. forces: per-pair forces on p0 (an entry whose
//     view is not sized to the pair table is skipped). Deterministic: a reduction over the
//     particles of their pairs with p0 = the particle, each pair's terms formed for both
//     particles at once (its coefficients added over the two); within a pair the entries are
//     added in list order.
//   R_SU uses Y^H (default) or Y^M (HydroSettings::ym_in_su, LF_DEM) in the rotation part.
//   xz_only: only the xz components (what the shear rate under stress control needs), the
//     others NaN; the xz sums are bitwise those of the full tensor (the same expressions in
//     the same order), at about half the cost (perf/README.md).
#include <cmath>
#include <stdexcept>

#include "kernels/resistance.hpp"
#include "kernels/instantiate.hpp"
#include "src/core/stress_groups.hpp"

namespace lfdem {

struct StressColumn {
  int affine = 0;  // column includes U^inf(E^) (and so ME and the dashpot affine part)
  int forces = 0;  // column includes the spring and repulsion xF terms
};

struct StressSums {
  double v[2][kNumStressGroups][6];  // [column][group][component]
  double get(int c, int g, int k) const { return v[c][g][k]; }
};

// The pair forces whose x.F the sums book (the pair force terms, kernels/terms/pair_term.hpp):
// per entry the per-pair force on p0, its stress group and how x.F is split.
template <class Mem>
struct StressForces {
  static constexpr int kMax = 4;
  int n = 0;
  Vec3View<Mem> f0[kMax];
  int group[kMax] = {};
  int by_radius[kMax] = {};
  void add(const Vec3View<Mem>& f, int g, bool radius) {
    if (n == kMax) throw std::logic_error("stress_sums: more than StressForces::kMax pair force terms");
    f0[n] = f;
    group[n] = g;
    by_radius[n] = radius ? 1 : 0;
    ++n;
  }
};

namespace stress_detail {
constexpr int kColStride = kNumStressGroups * 6;  // accumulator entries per column
struct Acc {
  double v[2 * kColStride];
};
KOKKOS_INLINE_FUNCTION void add_sym(double* s, double w, const double a[3], const double b[3]) {
  // w * sym(a (x) b)
  s[0] += w * a[0] * b[0];
  s[1] += w * 0.5 * (a[0] * b[1] + a[1] * b[0]);
  s[2] += w * 0.5 * (a[0] * b[2] + a[2] * b[0]);
  s[3] += w * a[1] * b[1];
  s[4] += w * 0.5 * (a[1] * b[2] + a[2] * b[1]);
  s[5] += w * a[2] * b[2];
}
// add_sym, or only its xz component (stress_sums with xz_only): the same expression, so the
// xz sums are bitwise those of the full tensor
template <bool XZ>
KOKKOS_INLINE_FUNCTION void add_t(double* s, double w, const double a[3], const double b[3]) {
  if (XZ) s[2] += w * 0.5 * (a[0] * b[2] + a[2] * b[0]);
  else add_sym(s, w, a, b);
}
KOKKOS_INLINE_FUNCTION double dot3(const double a[3], const double b[3]) {
  return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}
KOKKOS_INLINE_FUNCTION void cross3(const double a[3], const double b[3], double c[3]) {
  c[0] = a[1] * b[2] - a[2] * b[1];
  c[1] = a[2] * b[0] - a[0] * b[2];
  c[2] = a[0] * b[1] - a[1] * b[0];
}

}  // namespace stress_detail

// The dashpot force and torque on p0 of dashpot pair k, F0 = -(D0 x0 + OF^T x1), for the
// non-affine velocities u, w of its two particles plus the affine part of the pair's relative
// motion: dw added to both w_y (the vorticity, rate/2) and du1x to p1's u_x (rate times the
// z separation). The one formula of the stresslet sums and of the contact forces of snapshots.
template <int DIM, class BlockView>
KOKKOS_INLINE_FUNCTION void dashpot_force_p0(const BlockView& D0, const BlockView& OF, const int k,
                                             double u0[3], double w0[3], double u1[3], double w1[3],
                                             const bool affine, const double dw, const double du1x,
                                             double f0[3], double t0[3]) {
  constexpr int ND = DimTraits<DIM>::ndof;
  if (affine) {
    w0[1] += dw;
    w1[1] += dw;
    u1[0] += du1x;
  }
  double x0[ND], x1[ND];
  pack_ft<DIM>(u0, w0, x0);
  pack_ft<DIM>(u1, w1, x1);
  double rr[ND];
  for (int a = 0; a < ND; ++a) {
    double s = 0;
    for (int b = 0; b < ND; ++b) s += D0(k, a, b) * x0[b] + OF(k, b, a) * x1[b];
    rr[a] = -s;
  }
  unpack_ft<DIM>(rr, f0, t0);
}

namespace stress_detail {
template <class Exec, int DIM, bool XZ>
struct StressFunctor {
  using Mem = typename Exec::memory_space;
  using value_type = Acc;
  static constexpr int ND = DimTraits<DIM>::ndof;
  using BlockView = typename ResistanceOperator<Exec, DIM>::BlockView;
  IView1D<Mem> offs, fp, p0, p1, kd;
  Vec3View<Mem> nvec;
  View1D<Mem> dist, rad, vx, vy;
  BlockView D0, D1, OF;
  Kokkos::View<lub::StrainCoeffs*, Mem> SC;  // ResistanceOperator::scoef, entry CI(k) for pair k
  IView1D<Mem> CI;
  MultiVec<Mem> U;
  Vec3View<Mem> tf[StressForces<Mem>::kMax];
  int tg[StressForces<Mem>::kMax] = {}, tr[StressForces<Mem>::kMax] = {};
  int nf = 0;
  int ncols = 1;
  int aff[2] = {0, 0}, frc[2] = {0, 0};
  bool tang = true, ym = false, pairs = false;

  KOKKOS_INLINE_FUNCTION void init(value_type& a) const {
    for (int q = 0; q < 2 * kColStride; ++q) a.v[q] = 0;
  }
  KOKKOS_INLINE_FUNCTION void join(value_type& d, const value_type& s) const {
    for (int q = 0; q < 2 * kColStride; ++q) d.v[q] += s.v[q];
  }
  LFDEM_VOLATILE_JOIN(value_type, for (int q = 0; q < 2 * kColStride; ++q) dst.v[q] += src.v[q];)

  // One pair k: both particles' stresslets of the pair. The sums over particles of the
  // per-particle stresslets are sums over pairs, and both particles of a pair book terms of the
  // same tensors (n n, n u, n (w x n), dr F), so the pair's terms are formed once with their
  // coefficients added over the two particles: half the arithmetic and the per-pair data read
  // once, in pair order (perf/README.md "Session 18": 0.33-0.60 ms per call at N = 2000 before,
  // visiting every pair from both of its rows). Each pair is taken in the row of its p0, so
  // the reduction runs over the particles as before: its partition among threads does not
  // depend on how many pairs the list holds beyond the interaction ranges (whose terms are
  // zero), and a restart, whose list differs in those, sums bitwise as the run it continues.
  KOKKOS_INLINE_FUNCTION void operator()(const int i, value_type& acc) const {
    if (!pairs) return;
    for (int e = offs(i); e < offs(i + 1); ++e) {
      const int k = fp(e);
      if (p0(k) == i) pair(k, acc);
    }
  }

  KOKKOS_INLINE_FUNCTION void pair(const int k, value_type& acc) const {
    const int kk = kd(k);
    if (kk == PairNone && nf == 0) return;
    const int j0 = p0(k), j1 = p1(k);
    const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
    const double r = dist(k);
    const double dr[3] = {r * n[0], r * n[1], r * n[2]};
    const double a0 = rad(j0), a1 = rad(j1);
    const double wr = a0 / (a0 + a1) + a1 / (a0 + a1);  // the two particles' radius shares
    for (int c = 0; c < ncols; ++c) {
      double* sc = acc.v + c * kColStride;  // group g at sc + 6 g
      if (frc[c]) {
        for (int t = 0; t < nf; ++t) {
          const double f[3] = {tf[t](k, 0), tf[t](k, 1), tf[t](k, 2)};
          add_t<XZ>(sc + 6 * tg[t], tr[t] ? wr : 1.0, dr, f);
        }
      }
      if (kk == PairNone) continue;
      double u0[3], w0[3], u1[3], w1[3];
      load_uw<DIM>(U, j0, c, u0, w0);
      load_uw<DIM>(U, j1, c, u1, w1);
      if (kk == PairDashpot) {
        double f0[3], t0[3];
        dashpot_force_p0<DIM>(D0, OF, k, u0, w0, u1, w1, aff[c] != 0, 0.5, dr[2], f0, t0);
        add_t<XZ>(sc + 6 * GroupContact, wr, dr, f0);
        continue;
      }
      // lubrication: particle alpha's stresslet reads the entries (alpha,1), (alpha,2) of the
      // strain coefficients (alpha = 1: [0], [1]; alpha = 2: [2], [3]); over both particles,
      // particle 0's velocity enters with [0] + [2] and particle 1's with [1] + [3]
      const lub::StrainCoeffs& s = SC(CI(k));
      const double cX = vx(k), cY = tang ? vy(k) : 0.0;
      double sh[6] = {0, 0, 0, 0, 0, 0};  // the pair's terms, then added to the group's sum
      const double nu0 = dot3(n, u0), nu1 = dot3(n, u1);
      add_t<XZ>(sh, -((s.XG[0] + s.XG[2]) * nu0 + (s.XG[1] + s.XG[3]) * nu1) * cX, n, n);
      if (tang) {
        const double g0 = -2 * (s.YG[0] + s.YG[2]) * cY, g1 = -2 * (s.YG[1] + s.YG[3]) * cY;
        double nw[3];  // n u0 g0 + n u1 g1 as one n (x) v, and its n n part
        for (int q = 0; q < 3; ++q) nw[q] = g0 * u0[q] + g1 * u1[q];
        add_t<XZ>(sh, 1.0, n, nw);
        add_t<XZ>(sh, -(g0 * nu0 + g1 * nu1), n, n);
        const double* cr = ym ? s.YM : s.YH;
        const double h0 = -2 * (cr[0] + cr[2]) * cY, h1 = -2 * (cr[1] + cr[3]) * cY;
        double wn0[3], wn1[3], wn[3];
        cross3(w0, n, wn0);
        cross3(w1, n, wn1);
        for (int q = 0; q < 3; ++q) wn[q] = h0 * wn0[q] + h1 * wn1[q];
        add_t<XZ>(sh, 1.0, n, wn);
      }
      if (aff[c]) {
        const double En[3] = {0.5 * n[2], 0.0, 0.5 * n[0]};
        const double nEn = n[0] * n[2];
        add_t<XZ>(sh, 1.5 * nEn * ((s.XM[0] + s.XM[1]) + (s.XM[2] + s.XM[3])) * cX, n, n);
        if (tang) {
          const double ym2 = 2 * ((s.YM[0] + s.YM[1]) + (s.YM[2] + s.YM[3])) * cY;
          add_t<XZ>(sh, ym2, n, En);
          add_t<XZ>(sh, -ym2 * nEn, n, n);
        }
      }
      double* gh = sc + 6 * GroupHydro;
      if (XZ) gh[2] += sh[2];
      else
        for (int q = 0; q < 6; ++q) gh[q] += sh[q];
    }
  }
};

template <class Exec, int DIM, bool XZ>
StressSums stress_sums_impl(const ResistanceOperator<Exec, DIM>& R,
                            const MultiVec<typename Exec::memory_space>& U, int ncols,
                            const StressColumn cols[2],
                            const StressForces<typename Exec::memory_space>& forces) {
  stress_detail::StressFunctor<Exec, DIM, XZ> f;
  const auto& pt = R.pt;
  f.offs = pt.full_offsets;
  f.fp = pt.full_pairs;
  f.p0 = pt.p0;
  f.p1 = pt.p1;
  f.kd = R.kind;
  f.nvec = pt.nvec;
  f.dist = pt.dist;
  f.rad = R.parts.radius;
  f.vx = R.sx;
  f.vy = R.sy;
  f.D0 = R.d0;
  f.D1 = R.d1;
  f.OF = R.off;
  f.SC = R.scoef;
  f.CI = R.coef_index;
  f.U = U;
  f.ncols = ncols;
  for (int c = 0; c < 2; ++c) {
    f.aff[c] = c < ncols ? cols[c].affine : 0;
    f.frc[c] = c < ncols ? cols[c].forces : 0;
  }
  for (int t = 0; t < forces.n; ++t) {
    if (pt.npairs == 0 || forces.f0[t].extent(0) != (size_t)pt.npairs) continue;
    f.tf[f.nf] = forces.f0[t];
    f.tg[f.nf] = forces.group[t];
    f.tr[f.nf] = forces.by_radius[t];
    ++f.nf;
  }
  f.tang = R.settings().lub_model == 2;
  f.ym = R.settings().ym_in_su;
  f.pairs = pt.npairs > 0 && pt.full_offsets.extent(0) > 0;
  stress_detail::Acc a;
  for (int q = 0; q < 2 * stress_detail::kColStride; ++q) a.v[q] = 0;
  if (R.n() > 0) Kokkos::parallel_reduce("lfdem::stress_sums", Kokkos::RangePolicy<Exec>(0, R.n()), f, a);
  StressSums out;
  for (int c = 0; c < 2; ++c)
    for (int g = 0; g < kNumStressGroups; ++g)
      for (int k = 0; k < 6; ++k) out.v[c][g][k] = XZ && k != 2 ? NAN : a.v[c * stress_detail::kColStride + g * 6 + k];
  return out;
}
}  // namespace stress_detail

template <class Exec, int DIM>
StressSums stress_sums(const ResistanceOperator<Exec, DIM>& R,
                       const MultiVec<typename Exec::memory_space>& U, int ncols,
                       const StressColumn cols[2],
                       const StressForces<typename Exec::memory_space>& forces, bool xz_only = false) {
  if (xz_only) return stress_detail::stress_sums_impl<Exec, DIM, true>(R, U, ncols, cols, forces);
  return stress_detail::stress_sums_impl<Exec, DIM, false>(R, U, ncols, cols, forces);
}


// Explicit instantiations (kernels/instantiate.hpp): declared here, defined in stress.cpp.
#define LFDEM_STRESS_SIGNATURES(X, E, D)                                                     \
  X template StressSums stress_sums<E, D>(                                                   \
      const ResistanceOperator<E, D>&, const MultiVec<E::memory_space>&, int,                \
      const StressColumn[2], const StressForces<E::memory_space>&, bool);
LFDEM_INSTANTIATE(LFDEM_STRESS_SIGNATURES, extern)

}  // namespace lfdem
