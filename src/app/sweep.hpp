#pragma once
// `lfdem sweep`: a grid of state points run from one base scene, locally (a pool of `lfdem run`
// processes) or as a Slurm job array, resumable, and tabulated with the state-diagram lines.
//
// The sweep file (TOML):
//   base = "scene.toml"            # the base scene, relative to the sweep file; or instead an
//                                  # inline table [base.system], [base.control], ... (scene keys)
//   dir = "my-sweep"               # sweep folder (relative to the sweep file); -d overrides;
//                                  # default: the sweep file's name without .toml, beside it
//   replicas = 3                   # optional: seeds base, base+1, ... as the last axis
//   [set]                          # optional fixed overrides of the base scene
//   "conventions.lfdem_compat" = true
//   [axes]                         # the grid: every combination, first axis outermost
//   "system.phi" = [0.72, 0.73]
//   "control.value" = [10.0, 100.0]
//   [run]
//   strain = 4.0                   # every point runs to this strain (required)
//   [analysis]
//   from_strain = 2.0              # steady-state window start (default 2, as the paper)
//   [slurm]                        # defaults of --slurm (command-line options win)
//   partition = "" ; account = "" ; time = "24:00:00" ; max_running = 0 ; threads = 1
//   modules = ["hdf5"] ; extra = ["#SBATCH --qos=long"]
//
// The sweep folder:
//   sweep.toml           copy of the sweep file of the last invocation
//   base_scene.toml      the resolved base scene ([set] applied): the sweep's identity; an
//                        invocation whose base scene resolves differently is refused (all keys
//                        but [solver] ic0_chunk and [run] serial_below, which like the thread
//                        count only decide how the work is split)
//   manifest.toml        what was asked (axes, strain, window) and, per point, its state, strain,
//                        wall time and s/strain (regenerated from the points' status files)
//   points/NAME/         scene.toml, traj.h5, traj.ckpt.h5, analysis.h5, log.txt (the run's and
//                        the analysis's stderr), analysis.txt, progress.toml (the run's
//                        --status-file), status.toml (the point's outcome), .lock (held while
//                        a process runs the point)
//   slurm/sweep.sbatch   the job-array script of --slurm; slurm/*.out its task logs
//   sweep.csv, sweep.h5, sweep_lines.csv   from `lfdem sweep collect`
//
// Point states: pending, running, interrupted (a checkpoint to continue from), done,
// jammed (stress control stopped at gammadot <= 0; kept and recorded with its strain),
// diverged, failed. Done and jammed points are skipped by later invocations, unless [run].strain
// grew: a done point is then continued from its checkpoint. Interrupted, running-but-dead and
// failed points are (re)run; a point with a checkpoint continues from it, bitwise as if never
// stopped (`lfdem run --restart`).
#include <string>

namespace lfdem {

// `lfdem sweep ...` (argv[0] = "sweep"). Never initialises Kokkos: runs are child processes.
int sweep_main(int argc, char** argv);
std::string sweep_help();

}  // namespace lfdem
