// Lubrication coefficients (docs/physics.md §4.3-4.5) and the truncated functions vs the exact two-sphere
// resistance functions (docs/physics.md §12).
#include <catch2/catch_approx.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>

#include "kernels/lubrication.hpp"

using Catch::Approx;
using namespace lfdem::lub;

TEST_CASE("equal-sphere coefficients c[11..22] in units of 6 pi eta0", "[hydro][coeffs]") {
  ResistanceCoeffs r;
  StrainCoeffs s;
  resistance_coeffs(1.0, 1.0, r);
  strain_coeffs(1.0, 1.0, s);
  CHECK(r.XA[0] == Approx(0.25));
  CHECK(r.XA[1] == Approx(-0.25));
  CHECK(r.XA[3] == Approx(0.25));
  CHECK(r.YA[0] == Approx(1.0 / 6));
  CHECK(r.YB[0] == Approx(-1.0 / 6));
  CHECK(r.YC[0] == Approx(4.0 / 15));
  CHECK(r.YC[1] == Approx(1.0 / 15));
  CHECK(s.XG[0] == Approx(0.25));
  CHECK(s.XG[2] == Approx(0.25));
  CHECK(s.YG[0] == Approx(1.0 / 12));
  CHECK(s.YH[0] == Approx(1.0 / 30));
  CHECK(s.YH[1] == Approx(2.0 / 15));
  CHECK(s.XM[0] == Approx(1.0 / 6));
  CHECK(s.XM[1] == Approx(1.0 / 6));
  CHECK(s.YM[0] == Approx(2.0 / 15));
  CHECK(s.YM[1] == Approx(1.0 / 30));
  // X^A identity c[22] = c[11] = -c[12] for any lambda (docs/physics.md §4.5)
  resistance_coeffs(1.0, 1.4, r);
  CHECK(r.XA[3] == Approx(r.XA[0]).epsilon(1e-14));
  CHECK(r.XA[1] == Approx(-r.XA[0]).epsilon(1e-14));
}

TEST_CASE("unequal spheres: hand values and the index-swap symmetries", "[hydro][coeffs]") {
  // lambda = a1/a0 = 1.4 (p0 small): XA11 = a0 2 l^2/(1+l)^3 = 2*1.96/13.824
  ResistanceCoeffs r, q;
  StrainCoeffs s, t;
  resistance_coeffs(1.0, 1.4, r);
  strain_coeffs(1.0, 1.4, s);
  CHECK(r.XA[0] == Approx(2 * 1.96 / 13.824).epsilon(1e-14));
  // YA11 = a0 (4/15) l (2 + l + 2 l^2)/(1+l)^3
  CHECK(r.YA[0] == Approx((4.0 / 15) * 1.4 * (2 + 1.4 + 2 * 1.96) / 13.824).epsilon(1e-14));
  // YA22 = a1 g2_YA(1/l)
  {
    const double l = 1 / 1.4, p = 1 + l;
    CHECK(r.YA[3] == Approx(1.4 * (4.0 / 15) * l * (2 + l + 2 * l * l) / (p * p * p)).epsilon(1e-14));
  }
  // YC12 = (rho^3/6) (4/5) l^2/(1+l)^4, rho = 2.4
  CHECK(r.YC[1] == Approx(2.4 * 2.4 * 2.4 / 6 * 0.8 * 1.96 / std::pow(2.4, 4)).epsilon(1e-14));
  // Swapping the particle order (lambda -> 1/lambda) maps 11 <-> 22 and 12 <-> 21 with the
  // JO84 parities: X^A, Y^A, Y^C, X^M, Y^M even; Y^B, X^G, Y^G odd; Y^H even with 12 <-> 21.
  for (double l : {1.4, 1 / 1.4, 3.0}) {
    resistance_coeffs(1.0, l, r);
    resistance_coeffs(l, 1.0, q);
    strain_coeffs(1.0, l, s);
    strain_coeffs(l, 1.0, t);
    INFO("lambda " << l);
    CHECK(r.XA[0] == Approx(q.XA[3]).epsilon(1e-13));
    CHECK(r.XA[1] == Approx(q.XA[1]).epsilon(1e-13));
    CHECK(r.YA[0] == Approx(q.YA[3]).epsilon(1e-13));
    CHECK(r.YA[1] == Approx(q.YA[1]).epsilon(1e-13));
    CHECK(r.YC[0] == Approx(q.YC[3]).epsilon(1e-13));
    CHECK(r.YC[1] == Approx(q.YC[1]).epsilon(1e-13));
    CHECK(r.YB[0] == Approx(-q.YB[3]).epsilon(1e-13));
    CHECK(r.YB[1] == Approx(-q.YB[2]).epsilon(1e-13));
    CHECK(s.XG[0] == Approx(-t.XG[3]).epsilon(1e-13));
    CHECK(s.XG[1] == Approx(-t.XG[2]).epsilon(1e-13));
    CHECK(s.YG[0] == Approx(-t.YG[3]).epsilon(1e-13));
    CHECK(s.YG[1] == Approx(-t.YG[2]).epsilon(1e-13));
    CHECK(s.YH[0] == Approx(t.YH[3]).epsilon(1e-13));
    CHECK(s.YH[1] == Approx(t.YH[2]).epsilon(1e-13));
    CHECK(s.XM[0] == Approx(t.XM[3]).epsilon(1e-13));
    CHECK(s.XM[1] == Approx(t.XM[1]).epsilon(1e-13));
    CHECK(s.YM[0] == Approx(t.YM[3]).epsilon(1e-13));
  }
}

TEST_CASE("truncated lubrication functions vs the exact two-sphere values", "[hydro][coeffs]") {
  // docs/physics.md §12: equal spheres, a1-normalised (A / 6 pi a, B and G / 4 pi a^2, C and H / 8 pi a^3),
  // delta = 0. Our coefficients are in 6 pi units: B, G x 3/2, C, H x 3/4 to convert.
  ResistanceCoeffs r;
  StrainCoeffs s;
  resistance_coeffs(1.0, 1.0, r);
  strain_coeffs(1.0, 1.0, s);
  struct Row { double xi, XA11, YA11, YB11, XG11, YH12, YC12; };
  const Row rows[] = {{0.01, 27.0328, 1.76585, -0.91813, 38.5947, 0.43383, 0.20565},
                      {0.10, 4.03210, 1.39301, -0.39451, 4.14245, 0.21802, 0.10174}};
  for (const Row& w : rows) {
    double cX, cY;
    gap_functions(w.xi, 0.0, cX, cY);
    INFO("xi " << w.xi);
    const double L = std::log(1 / w.xi);
    CHECK(cY == Approx(L).epsilon(1e-14));
    const double xa = r.XA[0] * cX, ya = r.YA[0] * cY, yb = 1.5 * r.YB[0] * cY, xg = 1.5 * s.XG[0] * cX,
                 yh12 = 0.75 * s.YH[1] * cY, yc12 = 0.75 * r.YC[1] * cY;
    CHECK(xa == Approx(0.25 / w.xi).epsilon(1e-14));
    // X^A: exact - 1 (one-body) - truncated = the omitted (9/40) ln(1/xi) (+ O(1) remainder)
    CHECK(std::fabs((w.XA11 - 1 - xa) - 0.225 * L) < 0.02);
    // Y^A: exact - 1 is (1/6) ln(1/xi) + O(1) with a small O(1)
    CHECK(std::fabs((w.YA11 - 1) - ya) < 0.02);
    // Y^B: sign and the size of the omitted O(1) term (exact -0.918 vs -1.151 at 0.01)
    CHECK(yb < 0);
    CHECK(w.YB11 < 0);
    CHECK(std::fabs(w.YB11 - yb) < 0.25);
    // X^G: (3/8)/xi; the difference is the omitted log term, positive and < 1.5
    CHECK(xg == Approx(0.375 / w.xi).epsilon(1e-14));
    CHECK(w.XG11 - xg > 0);
    CHECK(w.XG11 - xg < 1.5);
    // Y^H_12 = (1/10) ln(1/xi): 0.461 vs 0.434 at 0.01
    CHECK(yh12 == Approx(0.1 * L).epsilon(1e-14));
    CHECK(std::fabs(w.YH12 - yh12) < 0.05);
    CHECK(std::fabs(w.YC12 - yc12) < 0.05);
  }
}

TEST_CASE("gap regularisation and lubrication range", "[hydro][coeffs]") {
  double cX, cY;
  gap_functions(0.0, 1e-3, cX, cY);
  CHECK(cX == Approx(1000.0));
  CHECK(cY == Approx(std::log(1000.0)));
  gap_functions(2.0, 1e-3, cX, cY);  // c_X < 1: no log term
  CHECK(cY == 0.0);
  CHECK(lubrication_range(1.0, 1.4, 0.5) == Approx(2.5 * 1.2));
  CHECK(lubrication_range(1.0, 3.0, 0.5) == Approx(4.5));  // ratio >= 2: a0 + a1 + xi_max min(a)
}
