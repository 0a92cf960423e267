#pragma once
// Core device data shared by every kernel: the Lees-Edwards box, particle state Views,
// the pair table and contact history. Conventions (spec §2): x flow, z gradient, y vorticity;
// lengths in small radii a_s = 1; resistances in units of 6*pi*eta0.
// In 2D (monolayer) centres lie in the x-z plane (y = 0), ly = 0, and the solve has 3 unknowns
// per particle (U_x, U_z, Omega_y); in 3D it has 6 (U_x, U_y, U_z, Omega_x, Omega_y, Omega_z).
#include "kernels/compat.hpp"

// Kernels are instantiated for the default execution space and, where it is a different one,
// for Kokkos::Serial (the "serial" backend and the Serial-vs-default tests): the one switch.
#if defined(KOKKOS_ENABLE_SERIAL) && !defined(KOKKOS_ENABLE_DEFAULT_DEVICE_TYPE_SERIAL)
#define LFDEM_SERIAL_DIFFERENT 1
#endif

namespace lfdem {

template <int DIM> struct DimTraits;
template <> struct DimTraits<2> { static constexpr int ndof = 3; };  // Ux, Uz, Oy
template <> struct DimTraits<3> { static constexpr int ndof = 6; };  // Ux, Uy, Uz, Ox, Oy, Oz

// ---------------------------------------------------------------------------------------------
// Lees-Edwards box (spec §2.3). The image lattice: a_x = (lx,0,0), a_y = (0,ly,0),
// a_z = (D_x, 0, lz). Periodic in x (and y in 3D), sheared images in z.
struct Box {
  double lx = 0, ly = 0, lz = 0;
  double shear_disp = 0;  // D_x in [0, lx)
  bool twod = true;

  // Minimum-image separation d = r1 - r0 (in/out). Returns the image offsets (nx, ny, nz) of
  // p1 relative to p0 such that d_min = r1 + nx*a_x + ny*a_y + nz*a_z - r0. nz is LF_DEM's
  // z_offset: the velocity of p1's image is v1 + nz * (shear_rate * lz) x_hat.
  KOKKOS_INLINE_FUNCTION void min_image(double& dx, double& dy, double& dz, int& nx, int& ny,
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
  // Slow path of min_image for |d| > 4.5 L: one rounding step (never taken in a valid run).
  KOKKOS_INLINE_FUNCTION static void far_image(double& d, double L, int& n) {
    if (!kx::isfinite(d) || !(L > 0) || !kx::isfinite(d / L) || kx::fabs(d / L) > 1e6) return;
    const double m = kx::round(d / L);
    d -= m * L;
    n -= (int)m;
  }
  // Slow path of wrap: q into [0, L) by one floor step; non-finite values are left as they are
  // (the caller's finiteness checks report them).
  KOKKOS_INLINE_FUNCTION static double far_wrap(double q, double L, double& k) {
    k = 0;
    if (!kx::isfinite(q) || !(L > 0) || !kx::isfinite(q / L) || kx::fabs(q / L) > 1e6) return q;
    k = kx::floor(q / L);
    q -= k * L;
    if (q >= L || q < 0) q = 0;
    return q;
  }

  // Wrap a position into the primary cell. Returns the number of times the particle crossed
  // the z boundary upward (+1: it left through the top, z -= lz, x -= D_x; -1: bottom), so
  // the caller can apply the velocity jump v_x -= crossing * shear_rate * lz.
  KOKKOS_INLINE_FUNCTION int wrap(double& x, double& y, double& z) const {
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

// Capacity for a per-step array that must hold `needed` entries and never more than `bound`:
// 25 % headroom, so that a count creeping up from step to step (contacts forming) does not
// reallocate -- and first-touch tens of MB of fresh pages -- at every step.
inline int grown_capacity(int needed, int bound) {
  const long c = (long)needed + needed / 4 + 16;
  const long capped = c < bound ? c : bound;
  return (int)(capped > needed ? capped : needed);
}

template <class Mem> using View1D = Kokkos::View<double*, Mem>;
template <class Mem> using IView1D = Kokkos::View<int*, Mem>;
template <class Mem> using Vec3View = Kokkos::View<double* [3], Kokkos::LayoutRight, Mem>;
template <class Mem> using IVec3View = Kokkos::View<int* [3], Kokkos::LayoutRight, Mem>;
// Solve vectors: row p*ndof + k, columns = right-hand sides (2 under stress control). The
// columns are interleaved (LayoutRight): the operator apply and the preconditioner sweeps
// gather a neighbour's dofs of both right-hand sides from one contiguous run (one cache line
// in 2D instead of two), and the two-column vector updates stream one array instead of two.
template <class Mem> using MultiVec = Kokkos::View<double**, Kokkos::LayoutRight, Mem>;

// Particle state. Positions always have 3 components (y = 0 in 2D). Velocities are lab-frame.
template <class Mem>
struct Particles {
  int n = 0;
  Vec3View<Mem> pos, vel, omega;
  View1D<Mem> radius;
  IView1D<Mem> species;  // 0 small, 1 large
};

// Pair table: half list i < j (by index), sorted by (i, j), of every pair with
// r < r_c = interaction range (spec §2.3), plus this step's geometry computed once and shared
// by every term, and a full CSR (each particle's pairs) for deterministic gathers.
template <class Mem>
struct PairTable {
  int npairs = 0;
  IView1D<Mem> p0, p1;      // p0 < p1
  Vec3View<Mem> nvec;       // unit normal p0 -> p1 (minimum image)
  View1D<Mem> dist;         // |r1 - r0| (minimum image)
  View1D<Mem> xi;           // reduced gap 2r/(a0+a1) - 2
  IVec3View<Mem> image;     // (nx, ny, nz) of p1's image, see Box::min_image; nz = z_offset
  IView1D<Mem> full_offsets;  // N+1
  IView1D<Mem> full_pairs;    // pair index of each entry of particle p's row
};

// Contact history, aligned with the pair table rows (re-attached by pair key after rebuilds).
// state: 0 none, 1 frictionless contact, 2 non-sliding frictional, 3 sliding (LF_DEM).
template <class Mem>
struct ContactHistory {
  Vec3View<Mem> ut;      // tangential displacement (dimensional)
  Vec3View<Mem> ur;      // rolling displacement (only when rolling resistance is on)
  IView1D<Mem> state;
};

inline long long pair_key(int i, int j, int n) { return (long long)i * n + j; }

}  // namespace lfdem
