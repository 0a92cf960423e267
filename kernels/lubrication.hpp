#pragma once
// Pairwise lubrication: the leading singular terms of the two-sphere resistance functions
// (docs/physics.md §4.3-4.5), their gap regularisation (§4.4) and the contact-dashpot coefficients (§5.2).
// Everything here is a plain inline function usable on host and device; the per-step pair
// blocks built from these live in kernels/resistance.hpp.
//
// Index convention: in every pair p0 < p1 by index, a0 = radius(p0), a1 = radius(p1),
// lambda = a1/a0 (so lambda can be 1.4 or 1/1.4 for the same species pair). Each function F
// has four entries F[k], k = 0..3 for the 11, 12, 21, 22 blocks; alpha = 1 is p0. Values are
// in units of 6 pi eta0 (the c[] coefficients of docs/physics.md §4.5, to be multiplied by c_X or c_Y).
#include "kernels/compat.hpp"
#include "kernels/pair_range.hpp"

namespace lfdem {
namespace lub {

// ---- the g(lambda) coefficients of docs/physics.md §4.3 -------------------------------------------------
KOKKOS_INLINE_FUNCTION double g1_XA(double l) { const double p = 1 + l; return 2 * l * l / (p * p * p); }
KOKKOS_INLINE_FUNCTION double g2_YA(double l) {
  const double p = 1 + l; return (4.0 / 15) * l * (2 + l + 2 * l * l) / (p * p * p);
}
KOKKOS_INLINE_FUNCTION double g2_YB(double l) { const double p = 1 + l; return -(1.0 / 5) * l * (4 + l) / (p * p); }
KOKKOS_INLINE_FUNCTION double g2_YC(double l) { return (2.0 / 5) * l / (1 + l); }
KOKKOS_INLINE_FUNCTION double g4_YC(double l) { const double p = 1 + l; return (4.0 / 5) * l * l / (p * p * p * p); }
KOKKOS_INLINE_FUNCTION double g1_XG(double l) { const double p = 1 + l; return 3 * l * l / (p * p * p); }
KOKKOS_INLINE_FUNCTION double g2_YG(double l) {
  const double p = 1 + l; return (1.0 / 10) * l * (4 - l + 7 * l * l) / (p * p * p);
}
KOKKOS_INLINE_FUNCTION double g2_YH(double l) { const double p = 1 + l; return (1.0 / 10) * l * (2 - l) / (p * p); }
KOKKOS_INLINE_FUNCTION double g5_YH(double l) { const double p = 1 + l; return (1.0 / 20) * l * l * (1 + 7 * l) / (p * p); }
KOKKOS_INLINE_FUNCTION double g1_XM(double l) { const double p = 1 + l; return (6.0 / 5) * l * l / (p * p * p); }
KOKKOS_INLINE_FUNCTION double g4_XM(double l) { const double p = 1 + l; return (6.0 / 5) * l * l * l / (p * p * p); }
KOKKOS_INLINE_FUNCTION double g2_YM(double l) {
  const double p = 1 + l; return (6.0 / 25) * l * (1 - l + 4 * l * l) / (p * p * p);
}
KOKKOS_INLINE_FUNCTION double g5_YM(double l) {
  const double p = 1 + l; return (3.0 / 50) * l * l * (7 - 10 * l + 7 * l * l) / (p * p * p);
}

// ---- dimensional coefficients c[11..22] (docs/physics.md §4.5) ------------------------------------------
// "R" holds the R_FU functions (A, B, C); the G/H/M functions are needed only for the
// right-hand side R_FE:E and the stresslets and are computed separately (cheaper kernels).
struct ResistanceCoeffs {
  double XA[4], YA[4], YB[4], YC[4];
};
struct StrainCoeffs {
  double XG[4], YG[4], YH[4], XM[4], YM[4];
};

KOKKOS_INLINE_FUNCTION void resistance_coeffs(double a0, double a1, ResistanceCoeffs& c) {
  const double l = a1 / a0, il = 1 / l, lp1 = 1 + l, ro = a0 + a1;
  const double gXA = g1_XA(l), giXA = g1_XA(il);
  c.XA[0] = a0 * gXA;
  c.XA[1] = 0.5 * ro * (-2 / lp1) * gXA;
  c.XA[2] = c.XA[1];
  c.XA[3] = a1 * giXA;
  const double gYA = g2_YA(l), giYA = g2_YA(il);
  c.YA[0] = a0 * gYA;
  c.YA[1] = 0.5 * ro * (-2 / lp1) * gYA;
  c.YA[2] = c.YA[1];
  c.YA[3] = a1 * giYA;
  const double gYB = g2_YB(l), giYB = g2_YB(il);
  c.YB[0] = (2.0 / 3) * a0 * a0 * gYB;
  c.YB[1] = (ro * ro / 6) * (-4 / (lp1 * lp1)) * gYB;
  c.YB[2] = (ro * ro / 6) * (4 * l * l / (lp1 * lp1)) * giYB;
  c.YB[3] = -(2.0 / 3) * a1 * a1 * giYB;
  const double gYC = g2_YC(l), giYC = g2_YC(il), g4 = g4_YC(l);
  c.YC[0] = (4.0 / 3) * a0 * a0 * a0 * gYC;
  c.YC[1] = (ro * ro * ro / 6) * g4;
  c.YC[2] = c.YC[1];
  c.YC[3] = (4.0 / 3) * a1 * a1 * a1 * giYC;
}

KOKKOS_INLINE_FUNCTION void strain_coeffs(double a0, double a1, StrainCoeffs& c) {
  const double l = a1 / a0, il = 1 / l, lp1 = 1 + l, ro = a0 + a1;
  const double ro2 = ro * ro, ro3 = ro2 * ro, lp1_2 = lp1 * lp1, lp1_3 = lp1_2 * lp1;
  const double gXG = g1_XG(l), giXG = g1_XG(il);
  c.XG[0] = (2.0 / 3) * a0 * a0 * gXG;
  c.XG[1] = (ro2 / 6) * (-4 / lp1_2) * gXG;
  c.XG[2] = (ro2 / 6) * (4 * l * l / lp1_2) * giXG;
  c.XG[3] = -(2.0 / 3) * a1 * a1 * giXG;
  const double gYG = g2_YG(l), giYG = g2_YG(il);
  c.YG[0] = (2.0 / 3) * a0 * a0 * gYG;
  c.YG[1] = (ro2 / 6) * (-4 / lp1_2) * gYG;
  c.YG[2] = (ro2 / 6) * (4 * l * l / lp1_2) * giYG;
  c.YG[3] = -(2.0 / 3) * a1 * a1 * giYG;
  const double gYH = g2_YH(l), giYH = g2_YH(il), g5 = g5_YH(l), gi5 = g5_YH(il);
  c.YH[0] = (4.0 / 3) * a0 * a0 * a0 * gYH;
  c.YH[1] = (ro3 / 6) * (8 / lp1_3) * g5;
  c.YH[2] = (ro3 / 6) * (8 * l * l * l / lp1_3) * gi5;
  c.YH[3] = (4.0 / 3) * a1 * a1 * a1 * giYH;
  const double gXM = g1_XM(l), giXM = g1_XM(il), g4M = g4_XM(l);
  c.XM[0] = (10.0 / 9) * a0 * a0 * a0 * gXM;
  c.XM[1] = (5 * ro3 / 36) * (8 / lp1_3) * g4M;
  c.XM[2] = c.XM[1];
  c.XM[3] = (10.0 / 9) * a1 * a1 * a1 * giXM;
  const double gYM = g2_YM(l), giYM = g2_YM(il), g5M = g5_YM(l);
  c.YM[0] = (10.0 / 9) * a0 * a0 * a0 * gYM;
  c.YM[1] = (5 * ro3 / 36) * (8 / lp1_3) * g5M;
  c.YM[2] = c.YM[1];
  c.YM[3] = (10.0 / 9) * a1 * a1 * a1 * giYM;
}

// ---- range and regularisation (docs/physics.md §4.4, §3) ---------------------------------------------
// Centre distance below which lubrication acts: the pair's interaction range.
KOKKOS_INLINE_FUNCTION double lubrication_range(double a0, double a1, double lub_max_gap) {
  return interaction_range(a0, a1, lub_max_gap);
}

// c_X = 1/(xi + delta), c_Y = ln c_X if c_X > 1 else 0. Valid for xi > 0.
KOKKOS_INLINE_FUNCTION void gap_functions(double xi, double delta, double& cX, double& cY) {
  cX = 1.0 / (xi + delta);
  cY = cX > 1.0 ? kx::log(cX) : 0.0;
}

}  // namespace lub
}  // namespace lfdem
