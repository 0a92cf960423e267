#pragma once
// The simulation driver: owns the device state and advances it. Type-erased over the
// execution space (default device or Serial) and the dimension (template kernels inside).
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "src/frame.hpp"
#include "src/initial_config.hpp"
#include "src/params.hpp"

namespace lfdem {

// Everything needed to continue a run bit-identically, as named arrays; I/O writes each
// entry as one HDF5 dataset.
struct RestartState {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<long long>> ints;
};

class SimulationBase;

class Simulation {
 public:
  Simulation(const SimParams& p, const InitialConfig& c);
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
  const Observables& observables() const;  // of the current state
  // The same with the stress groups as [output] stress_parts books them: for "per_force" (the
  // default) the lubrication stresslet of the velocity each force alone induces moves from
  // hydro to that force's group (extra solves of the current operator, once per step however
  // often it is called). The total and every non-group observable are observables()'s.
  Observables output_observables();
  void snapshot(HostFrame& f) const;       // copy the state to the host
  void export_state(RestartState& s) const;
  void import_state(const RestartState& s);
  std::string active_terms() const;        // human-readable list for the log
  const SimParams& params() const;
  // wall time per phase of step() (and CG / IC(0) counters) since construction or reset
  const PhaseTimes& phase_times() const;
  void reset_phase_times();

 private:
  std::unique_ptr<SimulationBase> impl_;
};

}  // namespace lfdem
