#pragma once
// The simulation driver: owns the device state and advances it. Type-erased over the
// execution space (default device or Serial) and the dimension (template kernels inside).
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/core/frame.hpp"
#include "src/core/restart_state.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"

namespace lfdem {

// The configuration a restart state holds, in input order: positions, radii, species, box,
// shear offset and strain. InputError for a state that lacks them or sizes them wrongly.
InitialConfig restart_configuration(const RestartState& s);

class SimulationBase;

class Simulation {
 public:
  // A new run from configuration c (evaluated once: observables() are those of t = 0).
  Simulation(const SimParams& p, const InitialConfig& c);
  // A continued run from a restart state (export_state of a run with the same parameters):
  // nothing is evaluated, observables() are the stored ones, and steps continue bit-identically.
  Simulation(const SimParams& p, const RestartState& s);
  ~Simulation();
  Simulation(Simulation&&) noexcept;
  Simulation& operator=(Simulation&&) noexcept;

  // One full time step. Throws DivergenceError (state of the last good step kept).
  void step();
  // Shorten the next dt so that the strain lands exactly on `strain` (output times).
  void set_next_stop_strain(double strain);

  double strain() const;
  double time() const;
  long steps() const;
  // Of the current state. Once a stop strain is set (set_next_stop_strain), a step that does
  // not land on it sums only the xz stresses: the viscosities, the shear rate and the xz
  // stress components are exact, N1, N2, the pressures and the other stress components NaN
  // (output_observables() completes them). Without a stop strain every step sums them all.
  const Observables& observables() const;
  // The same, complete, with the stress groups as [output] stress_parts books them: for
  // "per_force" (the default) the lubrication stresslet of the velocity each force alone
  // induces moves from hydro to that force's group (extra solves of the current operator, once
  // per step however often it is called). The total and every non-group observable are
  // observables()'s.
  Observables output_observables();
  void snapshot(HostFrame& f) const;       // copy the state to the host
  void export_state(RestartState& s) const;
  // Replace the whole state by s (same N, dim and control mode), as the restart constructor does.
  void import_state(const RestartState& s);
  // Go on from this state on another backend ("serial" or "default") with host_task_threads
  // (SimParams'), as a restart would: export_state, then the restart constructor, so on the
  // same backend the steps are bit-identical to never having rebuilt, and on another they
  // take its rounding. Phase times carry over. lfdem run's [run] adapt_threads
  // (src/contention.hpp). The new simulation is built beside the old one, which is kept if it
  // throws (the exception is passed on); where two would not fit in the memory available, the
  // old one is freed first and rebuilt from the same state if the new one throws.
  // free_first: 0 = as memory allows (the default), 1 = always free the old one first, -1 = never
  void rebuild_on(const std::string& backend, int host_task_threads, int free_first = 0);
  std::string active_terms() const;        // human-readable list for the log
  const SimParams& params() const;
  // wall time per phase of step() (and CG / IC(0) counters) since construction or reset
  const PhaseTimes& phase_times() const;
  void reset_phase_times();

 private:
  std::unique_ptr<SimulationBase> impl_;
  bool inline_ = false;        // calls in a one-thread OpenMP region (src/simulation.cpp)
  PhaseTimes carried_;         // of the simulations this one was rebuilt from (rebuild_on)
  mutable PhaseTimes merged_;  // carried_ + impl_'s, what phase_times() returns
};

}  // namespace lfdem
