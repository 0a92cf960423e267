#pragma once
// The run loop behind `lfdem run`: scene -> Simulation, observables / frames / checkpoints at
// their strain cadences, SIGINT/SIGTERM handling, progress and the final summary.
//
// Output schedule: observables at every multiple of data_every, frames at every multiple of
// frame_every, checkpoints at every multiple of checkpoint_every and at the end; the step
// before each of these strains is shortened (Simulation::set_next_stop_strain) to land on it.
// The first observable row and frame are the state at the start (strain 0 for a new run).
// All schedule state lives in integer counters saved in the checkpoint, so a restarted run
// makes exactly the same calls as an uninterrupted one.
#include <string>
#include <vector>

#include "src/params.hpp"

namespace lfdem {

struct RunOptions {
  std::string scene_path;       // "" = the embedded default scene
  std::string output_path;      // "" = <scene name>.h5 (or the checkpoint's trajectory)
  std::string restart_path;     // continue from this checkpoint
  std::string checkpoint_path;  // "" = <output without .h5>.ckpt.h5
  std::string backend;          // "" = the scene's [run].backend
  std::string preconditioner;   // "" = the scene's [solver].preconditioner
  double strain_override = -1;  // > 0 replaces [run].strain; 0: evaluate the start only
  std::vector<std::string> overrides;  // --set section.key=value (not with --restart)
  // --status-file: a small TOML file rewritten (atomically) every few seconds and at the end:
  // state (running | done | interrupted | diverged | jammed | output_error), strain, strain_begin,
  // strain_end, step, wall_s, message. What `lfdem sweep` reads to follow its runs.
  std::string status_file;
  bool quiet = false;
  bool force = false;
  int tty = -1;                 // progress: -1 detect, 0 plain lines, 1 terminal
};

// Exit statuses of run().
// kRunOutputError: an output could not be written (full disk, I/O error); every frame written
// completely before stays readable, the state is in the checkpoint when that could be written.
enum RunStatus { kRunOk = 0, kRunInputError = 2, kRunDiverged = 3, kRunOutputError = 4,
                 kRunInterrupted = 130 };

// Runs (Kokkos must be initialised). Returns 0, or 128 + signal number after SIGINT/SIGTERM
// (final checkpoint written), or kRunDiverged, or kRunOutputError. Throws InputError for bad
// input (paths, scene, checkpoint, a locked output, a trajectory of another run).
int run(const RunOptions& opt);

// `lfdem run ...` (argv[0] = "run"): parses the options, calls run(), reports errors.
int run_main(int argc, char** argv);
std::string run_help();

// Default file names.
std::string default_output_for_scene(const std::string& scene_path);
std::string default_checkpoint_for_output(const std::string& output_path);

}  // namespace lfdem
