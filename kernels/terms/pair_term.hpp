#pragma once
// A pair force term: a rate-independent force between listed pairs (springs, repulsion, ...),
// with its parameters, its stress group and its description. The simulation holds the terms
// in a list (src/pair_terms.hpp) and, per evaluation, for every active term in list order:
//   compute()                  the per-pair force on p0 (p1 gets -f0) and, if it has any, the
//                              torques on p0 and p1, for the current pair table;
//   gather into the right-hand side of the rate-independent solve (the first term overwrites,
//   the others accumulate; gather_pair_forces, deterministic);
//   book x.F in group() (stress_sums), split between the two particles a0/(a0+a1) : a1/(a0+a1)
//   when share_by_radius(), else 1/2 : 1/2;
//   with [output] stress_parts = "per_force", the stresslet of the velocity the term alone
//   induces also moves from "hydro" to group() (LF_DEM's booking).
// A term may carry per-pair history from step to step (history_width() > 0: the contact
// springs' tangential stretch and contact state). It owns it; the driver calls its hooks:
//   pairs_rebuilt     after a pair-table rebuild: carry the history by pair key (new pairs empty)
//   geometry_updated  after the pair geometry moved (e.g. contact states from the new overlaps)
//   advance_history   over a step, from the history saved at its start (predictor-corrector)
//                     or in place (Euler), with the velocities of the particles
//   save_history / restore_history   the step backup (a diverged step is undone)
//   export_history / import_history  its checkpoint entries, keyed by pair
// Terms without history keep the defaults (nothing).
// compute(), geometry_updated() and advance_history() may run inside a host team (the driver's
// SimImpl::in_team, kernels/host_team.hpp): their row loops must be for_rows / fold_rows /
// count_rows (kernels/row_reduce.hpp), they must not throw, and compute() may allocate only
// in resize(), which the driver calls before (a resize to the current size allocates nothing).
// Adding a pair force: one file under kernels/terms/ (its kernel, this interface, and its scene
// section, kernels/terms/term_section.hpp) and its entry in kernels/terms/term_list.hpp.
#include <string>
#include <vector>

#include "kernels/contact.hpp"
#include "src/core/restart_state.hpp"
#include "src/core/stress_groups.hpp"

namespace lfdem {

// The per-pair output of a term: f0 the force on p0; t0, t1 the torques on p0 and p1 (empty
// views for a central force). Sized to the pair table by compute().
template <class Mem>
struct PairTermForces {
  Vec3View<Mem> f0, t0, t1;
  bool torques() const { return t0.extent(0) > 0; }
};

template <class Exec, int DIM>
class PairForceTerm {
 public:
  using Mem = typename Exec::memory_space;
  virtual ~PairForceTerm() = default;
  virtual const char* name() const = 0;
  virtual StressGroup group() const = 0;
  virtual bool share_by_radius() const = 0;
  // false: off for this run (never launched, contributes exactly nothing)
  virtual bool active() const = 0;
  // "name(param=value, ...)" for the run header (Simulation::active_terms)
  virtual std::string describe() const = 0;
  // size the per-pair buffers to npairs (after a pair-table rebuild or a restore)
  virtual void resize(int npairs) = 0;
  // forces of every pair of pt
  virtual void compute(const PairTable<Mem>& pt, const Particles<Mem>& p) = 0;
  virtual const PairTermForces<Mem>& forces() const = 0;

  // ---- per-pair history (see above) ----
  virtual int history_width() const { return 0; }  // values per pair
  virtual void pairs_rebuilt(const PairTable<Mem>& /*old_pt*/, const PairTable<Mem>& /*new_pt*/, int /*n*/) {}
  virtual void geometry_updated(const PairTable<Mem>& /*pt*/, const Particles<Mem>& /*p*/) {}
  virtual void advance_history(const PairTable<Mem>& /*pt*/, const Particles<Mem>& /*p*/, double /*dt*/,
                               double /*shear_rate*/, const Box& /*box*/, bool /*from_saved*/) {}
  virtual void save_history() {}
  virtual void restore_history() {}
  virtual void export_history(const PairTable<Mem>& /*pt*/, RestartState& /*s*/) const {}
  // map: stored particle index -> internal index; pt: the rebuilt pair table (sorted by key)
  virtual void import_history(const RestartState& /*s*/, const std::vector<int>& /*map*/,
                              const PairTable<Mem>& /*pt*/, int /*n*/) {}
};

// Size a term's per-pair buffers to npairs (kept when already that size; zeroed when new).
template <class Mem>
void size_pair_term_forces(PairTermForces<Mem>& f, int npairs, bool torques) {
  if ((int)f.f0.extent(0) != npairs) f.f0 = Vec3View<Mem>("lfdem::term_f0", npairs);
  if (torques && (int)f.t0.extent(0) != npairs) {
    f.t0 = Vec3View<Mem>("lfdem::term_t0", npairs);
    f.t1 = Vec3View<Mem>("lfdem::term_t1", npairs);
  }
}

}  // namespace lfdem
