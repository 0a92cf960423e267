#pragma once
// Checkpoints: one HDF5 file holding lfdem::RestartState (every named array as a dataset), the
// resolved scene TOML and the run loop's own counters. Written atomically: a temporary file in
// the same directory, fsync, then rename over the previous checkpoint.
//
// Layout: /checkpoint attrs format = "lfdem-checkpoint", format_version, program_version,
//   scene_toml, trajectory, strain, step; /state/reals/<name> (double [n]),
//   /state/ints/<name> (int64 [n]); /run/reals/<name>, /run/ints/<name> (run-loop state).
//   /config/{pos, radius, species} with attrs dim, lx, ly, lz, shear_disp, strain.
//   Names are escaped ('/' -> "%2F", '%' -> "%25").
#include <map>
#include <string>

#include "src/simulation.hpp"

namespace lfdem {

struct Checkpoint {
  RestartState state;              // Simulation::export_state
  std::string scene_toml;          // the resolved scene of the run
  std::string program_version;
  std::string trajectory;          // the trajectory file the run was writing ("" = none)
  double strain = 0;
  long step = 0;
  std::map<std::string, double> run_reals;     // run-loop state (output counters, sums)
  std::map<std::string, long long> run_ints;
  // The configuration at the checkpoint (positions, radii, species, box, strain): what the
  // Simulation is constructed from before import_state() restores the rest exactly.
  InitialConfig config;
};

void write_checkpoint(const std::string& path, const Checkpoint& c);
// InputError naming the file and what is wrong for anything that is not such a checkpoint.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace lfdem
