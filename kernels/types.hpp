#pragma once
// Core device data shared by every kernel: the Lees-Edwards box, particle state Views,
// the pair table and contact history. Conventions (docs/physics.md §2): x flow, z gradient, y vorticity;
// lengths in small radii a_s = 1; resistances in units of 6*pi*eta0.
// In 2D (monolayer) centres lie in the x-z plane (y = 0), ly = 0, and the solve has 3 unknowns
// per particle (U_x, U_z, Omega_y); in 3D it has 6 (U_x, U_y, U_z, Omega_x, Omega_y, Omega_z).
#include <atomic>

#include "kernels/compat.hpp"
#include "src/core/le_box.hpp"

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
// Lees-Edwards box (docs/physics.md §2). The image lattice: a_x = (lx,0,0), a_y = (0,ly,0),
// a_z = (D_x, 0, lz). Periodic in x (and y in 3D), sheared images in z.
// The Lees-Edwards box of src/core/le_box.hpp (one geometry for kernels, analysis and I/O).
using Box = LEBox;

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

// The one way to make device particles from host arrays: n particles with positions `pos`
// (3 per particle, x y z; y = 0 in 2D), radii `radius` and, where `species` is not null, species
// (else all 0), uploaded; velocities and angular velocities zero.
template <class Mem>
Particles<Mem> upload_particles(int n, const double* pos, const double* radius, const int* species = nullptr) {
  Particles<Mem> p;
  p.n = n;
  p.pos = Vec3View<Mem>("lfdem::pos", n);
  p.vel = Vec3View<Mem>("lfdem::vel", n);
  p.omega = Vec3View<Mem>("lfdem::omega", n);
  p.radius = View1D<Mem>("lfdem::radius", n);
  p.species = IView1D<Mem>("lfdem::species", n);
  auto hp = Kokkos::create_mirror_view(p.pos);
  auto hr = Kokkos::create_mirror_view(p.radius);
  auto hs = Kokkos::create_mirror_view(p.species);
  for (int i = 0; i < n; ++i) {
    for (int a = 0; a < 3; ++a) hp(i, a) = pos[3 * i + a];
    hr(i) = radius[i];
    hs(i) = species ? species[i] : 0;
  }
  Kokkos::deep_copy(p.pos, hp);
  Kokkos::deep_copy(p.radius, hr);
  Kokkos::deep_copy(p.species, hs);
  return p;
}

// Pair table: half list i < j (by index), sorted by (i, j), of every pair with
// r < r_c = interaction range (docs/physics.md §3), plus this step's geometry computed once and shared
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
  // Which list this is: NeighborList::build numbers every table it makes with a number no
  // other table of the process has (next_pair_generation), so that data computed once per list
  // and pair (ResistanceOperator's size-ratio coefficients) is kept until the next rebuild.
  // 0: a table made by hand (tests); such caches recompute at every use.
  long long generation = 0;
};

// A process-wide counter for PairTable::generation (from 1).
inline long long next_pair_generation() {
  static std::atomic<long long> g{0};
  return ++g;
}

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
