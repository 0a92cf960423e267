#pragma once
// Exponential electrostatic-like repulsion (docs/physics.md §6).
//
// PUBLIC API (stable). Mem = typename Exec::memory_space.
//   RepulsionParams rp (src/term_params.hpp: repulsion_params(SimParams))  amplitude, length, lub_max_gap, prefactor
//   double repulsion_prefactor(a0, a1, lfdem)                 G_ij: seed D* = 2 a0 a1/(a_s (a0+a1))
//                                                             (a_s = 1), or LF_DEM a0 a1/(a0+a1)
//   double repulsive_force_magnitude(h, a0, a1, rp)           A G exp(-h/lambda) (h > 0), A G (h <= 0)
//   bool repulsive_pair_forces<Exec, DIM>(pt, particles, rp, f0, accumulate)
//       per listed pair with dist < r_c (pair_in_range): f0 (force on p0) (+)= -F n, else
//       (+)= 0. h = dist - a0 - a1 (dimensional gap). Returns false and launches NOTHING when
//       rp.amplitude == 0 (f0 untouched). Sum per particle with gather_pair_forces (contact.hpp)
//       passing empty torque views; no torque.
#include "kernels/neighbor_list.hpp"
#include "kernels/types.hpp"
#include "kernels/instantiate.hpp"

namespace lfdem {

struct RepulsionParams {
  double amplitude = 1.0;
  double length = 0.05;  // lambda_D
  double lub_max_gap = 0.5;  // sets the cut-off r_c
  bool lfdem_prefactor = false;
  bool active() const { return amplitude != 0.0; }
};

KOKKOS_INLINE_FUNCTION double repulsion_prefactor(double a0, double a1, bool lfdem) {
  const double g = a0 * a1 / (a0 + a1);
  return lfdem ? g : 2.0 * g;  // a_s = 1
}

KOKKOS_INLINE_FUNCTION double repulsive_force_magnitude(double h, double a0, double a1,
                                                        double amplitude, double length,
                                                        bool lfdem) {
  const double f = amplitude * repulsion_prefactor(a0, a1, lfdem);
  return h > 0 ? f * kx::exp(-h / length) : f;
}

template <class Exec, int DIM>
bool repulsive_pair_forces(const PairTable<typename Exec::memory_space>& pt,
                           const Particles<typename Exec::memory_space>& p,
                           const RepulsionParams& rp,
                           const Vec3View<typename Exec::memory_space>& f0, bool accumulate) {
  if (!rp.active()) return false;
  if (pt.npairs == 0) return true;
  auto p0 = pt.p0, p1 = pt.p1;
  auto nvec = pt.nvec;
  auto dist = pt.dist;
  auto rad = p.radius;
  auto out = f0;
  const double A = rp.amplitude, lam = rp.length, lmg = rp.lub_max_gap;
  const bool lf = rp.lfdem_prefactor;
  Kokkos::parallel_for(
      "lfdem::repulsive_pair_forces", Kokkos::RangePolicy<Exec>(0, pt.npairs),
      KOKKOS_LAMBDA(const int k) {
        const double a0 = rad(p0(k)), a1 = rad(p1(k));
        const double r = dist(k);
        double F = 0;
        if (pair_in_range(r, a0, a1, lmg)) F = repulsive_force_magnitude(r - a0 - a1, a0, a1, A, lam, lf);
        double f[3] = {-F * nvec(k, 0), -F * nvec(k, 1), -F * nvec(k, 2)};
        if (DIM == 2) f[1] = 0;
        if (accumulate) {
          for (int c = 0; c < 3; ++c) out(k, c) += f[c];
        } else {
          for (int c = 0; c < 3; ++c) out(k, c) = f[c];
        }
      });
  return true;
}

// Explicit instantiations (kernels/instantiate.hpp): declared here, defined in repulsion.cpp.
#define LFDEM_REP_SIGNATURES(X, E, D)                                                        \
  X template bool repulsive_pair_forces<E, D>(const PairTable<E::memory_space>&,           \
                                              const Particles<E::memory_space>&,           \
                                              const RepulsionParams&,                      \
                                              const Vec3View<E::memory_space>&, bool);
LFDEM_INSTANTIATE(LFDEM_REP_SIGNATURES, extern)

}  // namespace lfdem
