#pragma once
// Checkpoints: one HDF5 file holding lfdem::RestartState (every named array as a dataset), the
// resolved scene TOML and the run loop's own counters. Written atomically: a temporary file in
// the same directory, fsync, then rename over the previous checkpoint.
//
// Layout: /checkpoint attrs format = "lfdem-checkpoint", format_version, program_version,
//   scene_toml, trajectory, strain, step; /state/reals/<name> (double [n]),
//   /state/ints/<name> (int64 [n]); /run/reals/<name>, /run/ints/<name> (run-loop state).
//   Names are escaped ('/' -> "%2F", '%' -> "%25").
//   Since format_version 2 also /checkpoint attrs run_id, scene_hash (16 hex digits each: the
//   run identity shared with the trajectory's /parameters) and checksum: FNV-1a 64 (hex) of
//   checkpoint_digest(), i.e. of every value above as read back; read_checkpoint() verifies it.
//   Since format_version 3 the configuration is stored once, in /state (pos, radius, species,
//   perm, box, clock); versions 1 and 2 also held a copy in input order, /config/{pos, radius,
//   species} with attrs dim, lx, ly, lz, shear_disp, strain, which is read (and checksummed)
//   where present: such checkpoints still restart.
//
// read_checkpoint() verifies the checksum (a mismatch is an InputError); a checkpoint without
// one (written before format_version 2) is accepted with has_checksum = false (the caller
// warns). validate_checkpoint() then checks the values before a Simulation sees them.
#include <cstdint>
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
  // The configuration at the checkpoint in input order (positions, radii, species, box,
  // strain), filled by read_checkpoint from the state (restart_configuration) or, in a version
  // 1-2 file, from its /config; write_checkpoint does not use it. The run restarts from state.
  InitialConfig config;
  int format_version = 3;  // of the file read; written files are version 3
  // Run identity (format_version >= 2; "" in older checkpoints).
  std::string run_id, scene_hash;
  bool has_checksum = false;  // set by read_checkpoint
};

// InputError "<path>: invalid checkpoint: <entry> ..." unless c can start a Simulation: the
// configuration passes validate_config(); finite positions, velocities, box, clock, contact
// history and solver vectors; box lengths > 0 and the shear offset in [0, lx]; positions
// within the box (z in [0, lz], x and y within a few box lengths); sizes 3N; N and dim
// agreeing with /config; contact pairs of distinct particles in [0, N), states 0..3; perm a
// permutation; run counters >= 0, strain and step >= 0.
void validate_checkpoint(const Checkpoint& c, const std::string& path);

// The FNV-1a 64 digest of every value of c except has_checksum (deterministic order).
std::uint64_t checkpoint_digest(const Checkpoint& c);

void write_checkpoint(const std::string& path, const Checkpoint& c);
// InputError naming the file and what is wrong for anything that is not such a checkpoint.
Checkpoint read_checkpoint(const std::string& path);

}  // namespace lfdem
