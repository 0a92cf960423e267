#pragma once
// Exponential electrostatic-like repulsion (docs/physics.md §6): the force term, its kernel and
// its scene section [repulsion].
//
// PUBLIC API (stable). Mem = typename Exec::memory_space.
//   RepulsionParams rp                                        amplitude, length, lub_max_gap, prefactor
//   double repulsion_prefactor(a0, a1, lfdem)                 G_ij: seed D* = 2 a0 a1/(a_s (a0+a1))
//                                                             (a_s = 1), or LF_DEM a0 a1/(a0+a1)
//   double repulsive_force_magnitude(h, a0, a1, rp)           A G exp(-h/lambda) (h > 0), A G (h <= 0)
//   bool repulsive_pair_forces<Exec, DIM>(pt, particles, rp, f0, accumulate)
//       per listed pair with dist < r_c (pair_in_range): f0 (force on p0) (+)= -F n, else
//       (+)= 0. h = dist - a0 - a1 (dimensional gap). Returns false and launches NOTHING when
//       rp.amplitude == 0 (f0 untouched). Sum per particle with gather_pair_forces (contact.hpp)
//       passing empty torque views; no torque.
//   RepulsionInfo::section()                                  [repulsion] amplitude, length
//   RepulsionTerm<Exec, DIM>(values, context)                 the term (kernels/terms/pair_term.hpp):
//       group "repulsive", x.F split 1/2 : 1/2, inactive when the amplitude is 0
#include <cstdio>
#include <limits>

#include "kernels/neighbor_list.hpp"
#include "kernels/types.hpp"
#include "kernels/instantiate.hpp"
#include "kernels/terms/pair_term.hpp"
#include "kernels/terms/term_section.hpp"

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
  for_rows<Exec>(
      "lfdem::repulsive_pair_forces", pt.npairs,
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

struct RepulsionInfo {
  static TermSection section() {
    constexpr double inf = std::numeric_limits<double>::infinity();
    TermSection s;
    s.section = "repulsion";
    s.keys.push_back({"amplitude", 1.0, 0, inf, false, true, true,
                      "repulsion amplitude in F_R units (1 in \"r\" units), >= 0; 0 = off"});
    s.keys.push_back({"length", 0.05, 0, inf, true, true, false,
                      "Debye length lambda_D in a_s (LF_DEM repulsive_length), > 0"});
    return s;
  }
  static RepulsionParams make_params(const TermValues& v, const TermContext& c) {
    RepulsionParams r;
    r.amplitude = term_get(v, "amplitude");
    r.length = term_get(v, "length");
    r.lub_max_gap = c.lub_max_gap;
    r.lfdem_prefactor = c.repulsion_prefactor_lfdem;
    return r;
  }
};

template <class Exec, int DIM>
class RepulsionTerm final : public PairForceTerm<Exec, DIM>, public RepulsionInfo {
 public:
  using Mem = typename Exec::memory_space;
  // v: the [repulsion] values in internal units (amplitude in the internal force unit)
  RepulsionTerm(const TermValues& v, const TermContext& c, const TermValues& input_units)
      : rp_(make_params(v, c)), shown_(make_params(input_units, c)) {}
  const char* name() const override { return "repulsion"; }
  StressGroup group() const override { return GroupRepulsive; }
  bool share_by_radius() const override { return false; }
  bool active() const override { return rp_.active(); }
  std::string describe() const override {
    char b[160];
    std::snprintf(b, sizeof b, "repulsion(amp=%.6g, lambda=%.6g, prefactor=%s)", shown_.amplitude,
                  shown_.length, rp_.lfdem_prefactor ? "lfdem a0a1/(a0+a1)" : "seed D*");
    return b;
  }
  void resize(int npairs) override { size_pair_term_forces(f_, npairs, false); }
  void compute(const PairTable<Mem>& pt, const Particles<Mem>& p) override {
    resize(pt.npairs);
    repulsive_pair_forces<Exec, DIM>(pt, p, rp_, f_.f0, false);
  }
  const PairTermForces<Mem>& forces() const override { return f_; }
  const RepulsionParams& params() const { return rp_; }

 private:
  RepulsionParams rp_, shown_;
  PairTermForces<Mem> f_;
};

}  // namespace lfdem
