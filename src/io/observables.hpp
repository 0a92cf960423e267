#pragma once
// The one table of observables: every quantity a run reports per evaluation, with its name,
// unit, meaning and LF_DEM data_ column. Everything that lists observables reads it: the
// trajectory writer and reader (/observables/<name>, with `description` and `reduced_unit`
// attributes), checkpoints (stored and restored by name), `lfdem convert TRAJ.h5 data_X.dat`
// (LF_DEM's columns) and `lfdem scene --observables`. A new output field is one entry here and
// its member in Observables (src/frame.hpp).
#include <functional>
#include <string>
#include <vector>

#include "src/core/frame.hpp"

namespace lfdem {

struct ObservableDef {
  std::string name;         // /observables/<name>; checkpoint entry obs.<name>
  std::string unit;         // reduced unit, e.g. "sigma0", "eta0", "a_s gammadot0", "1"
  std::string description;  // one line
  std::string lfdem;        // LF_DEM data_ column it fills ("" = none)
  bool output = true;       // written to trajectories (false: checkpoint-only state)
  std::function<double(const Observables&)> get;
  std::function<void(Observables&, double)> set;
};

// In output order (the order of docs/interfaces.md); checkpoint-only entries last.
const std::vector<ObservableDef>& observable_registry();
// The entry of a name, or nullptr.
const ObservableDef* find_observable(const std::string& name);
// `lfdem scene --observables`: one block per observable (name, unit, LF_DEM column, meaning).
std::string observables_listing();

}  // namespace lfdem
