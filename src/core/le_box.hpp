#pragma once
// The Lees-Edwards box: the one geometry of the sheared periodic cell, for the kernels (device
// code), the analyses and the I/O (host code). No Kokkos: usable from every layer.
// Conventions (docs/physics.md, "Box and Lees-Edwards images"): x flow, z gradient, y
// vorticity; positions in the box frame, x in [0, lx), z in [0, lz); the image above the cell
// is shifted by +shear_disp in x (D_x in [0, lx)); 2D monolayers use (x, z), y = 0, ly = 0.
#include <cmath>

#if defined(__CUDACC__) || defined(__HIPCC__)
#define LFDEM_HD __host__ __device__ inline
#else
#define LFDEM_HD inline
#endif

namespace lfdem {

namespace le_detail {
// x - x is 0 for finite x and NaN for +-Inf/NaN (valid without -ffast-math; no library call,
// so the same in device code)
LFDEM_HD bool finite(double x) { return (x - x) == 0.0; }
}  // namespace le_detail

struct LEBox {
  double lx = 0, ly = 0, lz = 0;
  double shear_disp = 0;  // D_x in [0, lx)
  bool twod = true;

  // Minimum-image separation d = r1 - r0 (in/out). Returns the image offsets (nx, ny, nz) of
  // p1 relative to p0 such that d_min = r1 + nx*a_x + ny*a_y + nz*a_z - r0. nz is LF_DEM's
  // z_offset: the velocity of p1's image is v1 + nz * (shear_rate * lz) x_hat.
  LFDEM_HD void min_image(double& dx, double& dy, double& dz, int& nx, int& ny,
                                        int& nz) const {
    nz = 0;
    if (dz > 0.5 * lz) { dz -= lz; dx -= shear_disp; nz = -1; }
    else if (dz < -0.5 * lz) { dz += lz; dx += shear_disp; nz = 1; }
    nx = 0;
    // x wrap into [-lx/2, lx/2]; may need more than one lx after the D_x shift. The loops are
    // bounded: a far or non-finite separation (corrupt input) must not spin a kernel forever.
    for (int k = 0; dx > 0.5 * lx && k < 4; ++k) { dx -= lx; --nx; }
    for (int k = 0; dx < -0.5 * lx && k < 4; ++k) { dx += lx; ++nx; }
    if (dx > 0.5 * lx || dx < -0.5 * lx) far_image(dx, lx, nx);
    ny = 0;
    if (!twod) {
      for (int k = 0; dy > 0.5 * ly && k < 4; ++k) { dy -= ly; --ny; }
      for (int k = 0; dy < -0.5 * ly && k < 4; ++k) { dy += ly; ++ny; }
      if (dy > 0.5 * ly || dy < -0.5 * ly) far_image(dy, ly, ny);
    }
  }
  // The same without the image offsets (analysis); in 2D dy is set to 0.
  LFDEM_HD void min_image(double& dx, double& dy, double& dz) const {
    int nx, ny, nz;
    min_image(dx, dy, dz, nx, ny, nz);
    if (twod) dy = 0;
  }
  // Slow path of min_image for |d| > 4.5 L: one rounding step (never taken in a valid run).
  LFDEM_HD static void far_image(double& d, double L, int& n) {
    if (!le_detail::finite(d) || !(L > 0) || !le_detail::finite(d / L) || ::fabs(d / L) > 1e6) return;
    const double m = ::round(d / L);
    d -= m * L;
    n -= (int)m;
  }
  // Slow path of wrap: q into [0, L) by one floor step; non-finite values are left as they are
  // (the caller's finiteness checks report them).
  LFDEM_HD static double far_wrap(double q, double L, double& k) {
    k = 0;
    if (!le_detail::finite(q) || !(L > 0) || !le_detail::finite(q / L) || ::fabs(q / L) > 1e6) return q;
    k = ::floor(q / L);
    q -= k * L;
    if (q >= L || q < 0) q = 0;
    return q;
  }

  // Wrap a position into the primary cell. Returns the number of times the particle crossed
  // the z boundary upward (+1: it left through the top, z -= lz, x -= D_x; -1: bottom), so
  // the caller can apply the velocity jump v_x -= crossing * shear_rate * lz.
  LFDEM_HD int wrap(double& x, double& y, double& z) const {
    int cross = 0;
    // bounded loops (at most one crossing per step in a valid run), then a slow path
    for (int k = 0; z >= lz && k < 4; ++k) { z -= lz; x -= shear_disp; ++cross; }
    for (int k = 0; z < 0 && k < 4; ++k) { z += lz; x += shear_disp; --cross; }
    if (z > lz || z < 0) {  // (z == lz after rounding is left as before)
      double m;
      z = far_wrap(z, lz, m);
      x -= m * shear_disp;
      cross += (int)m;
    }
    for (int k = 0; x >= lx && k < 4; ++k) x -= lx;
    for (int k = 0; x < 0 && k < 4; ++k) x += lx;
    if (x >= lx || x < 0) { double m; x = far_wrap(x, lx, m); }
    if (x >= lx) x = 0;  // guard against -tiny + lx rounding to lx
    if (!twod) {
      for (int k = 0; y >= ly && k < 4; ++k) y -= ly;
      for (int k = 0; y < 0 && k < 4; ++k) y += ly;
      if (y >= ly || y < 0) { double m; y = far_wrap(y, ly, m); }
      if (y >= ly) y = 0;
    }
    return cross;
  }

  // Advance the Lees-Edwards offset by a strain increment (D_x += dgamma * lz, folded into [0,lx)).
  void advance_shear(double dgamma) {
    shear_disp += dgamma * lz;
    shear_disp = std::fmod(shear_disp, lx);
    if (shear_disp < 0) shear_disp += lx;
  }
  double area_or_volume() const { return twod ? lx * lz : lx * ly * lz; }
};

}  // namespace lfdem
