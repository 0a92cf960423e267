#pragma once
// The validated parameters of a run: filled by the scene parser (src/scene.*), consumed by
// the Simulation. Plain data; nothing downstream re-parses. Defaults = the seed's 2D system.
// Force/stress units follow LF_DEM's "r" convention (docs/physics.md §1): forces in F_R (repulsion
// amplitude), stresses in sigma0 = F_R/(6 pi a_s^2), rates in gamma0_dot.
#include <cstdint>
#include <map>
#include <string>

#include "kernels/friction_model.hpp"  // FrictionModel (plain enum)

namespace lfdem {

enum class Control { Stress, Rate };
enum class LubModel { None, Normal, Tangential };
enum class Integrator { Euler, PredictorCorrector };
// How dt is chosen (docs/physics.md §9.2): DispMax = the largest non-affine displacement per step
// is disp_max; LocalError = the Euler step's local position error estimate is local_error_tol
// (disp_max still caps the displacement per step).
enum class DtRule { DispMax, LocalError };
// CG preconditioner: Auto = block IC(0) on host backends (OpenMP, Serial), block Jacobi on GPUs
enum class Preconditioner { Auto, BlockJacobi, IC0 };

// How the stress is split into groups (docs/interfaces.md, "Stress groups"). PerForce (LF_DEM's
// booking, the default): each force's group holds its x.F part and the lubrication stresslet of
// the velocity that force alone induces; "hydro" only the flow-driven part. TotalVelocity: the
// stresslet of the total velocity is hydro (no dashpot group). The total is the same.
enum class StressParts { PerForce, TotalVelocity };
// lfdem run on a multi-threaded host: one thread while other processes hold the cores
// (src/contention.hpp); Auto: only where the thread count was not chosen
enum class AdaptThreads { Auto, Always, Off };

struct SimParams {
  // system
  int dim = 2;
  int N = 2000;
  double size_ratio = 1.4;   // a_large / a_small
  double large_share = 0.5;  // large particles' share of phi
  double phi = 0.76;         // area (2D) or volume (3D) fraction
  std::uint64_t seed = 1;
  std::string init_file;     // optional: our HDF5 or an LF_DEM configuration (.dat)

  // control
  Control control = Control::Stress;
  double control_value = 100.0;  // sigma/sigma0 (stress) or gammadot/gammadot0 (rate)
  // Stress control: gamma_dot <= 0 is integrated as is (the flow stops or reverses, as a
  // dense suspension can transiently); the run stops as "shear jammed" once gamma_dot has
  // stayed <= 0 for jam_steps consecutive steps. 0 = stop at the first gamma_dot <= 0.
  int jam_steps = 1000;

  // hydrodynamics
  LubModel lubrication = LubModel::Tangential;
  double lub_delta = 1e-3;    // gap regularisation delta (lub_reduce_parameter)
  double lub_max_gap = 0.5;   // outer cut-off xi_max
  double sd_coeff = 1.0;      // Stokes drag coefficient

  // contacts
  FrictionModel friction = FrictionModel::Coulomb;
  double mu = 100.0;          // static friction coefficient mu_s
  double mu_dynamic = -1.0;   // mu_d; < 0 means = mu
  double kn = 1e4;            // normal stiffness (F_R / a_s)
  double kt = 5e3;            // tangential stiffness
  double kr = 0.0;            // rolling stiffness (0 = rolling resistance off)
  double mu_rolling = 0.0;
  double contact_relaxation_time = 1e-3;      // t_n; <= 0 means c_n = 1/delta
  double contact_relaxation_time_tan = 0.0;   // t_t; <= 0 with lubrication: c_t = ln(1/delta)

  // the sections of the registered force terms (kernels/terms/term_list.hpp, e.g. [repulsion]
  // amplitude and length): "section.key" -> value; a key not set takes the term's default.
  // Read and set them with term_value / set_term_value (src/terms.hpp).
  std::map<std::string, double> term_values;

  // LF_DEM conventions (docs/physics.md §11). true (the default since session 12, because the
  // paper's data follow them: results/README.md): every one of the switches below takes
  // LF_DEM's value. false: the seed's formulas, each switch then settable one by one (a scene
  // that sets lfdem_compat = false and no switch gets the seed's value of every switch).
  bool lfdem_compat = true;
  bool repulsion_prefactor_lfdem = true;   // a_i a_j/(a_i+a_j) instead of the seed's D*
  bool ym_in_su = true;                    // Y^M instead of Y^H in R_SU (stresslet)
  bool approx_dashpot_torque = true;       // LF_DEM's approximate -R_dash U_inf torque
  bool einstein_term = false;              // 5 phi/(6 pi) E in Sigma_RP (seed formula)

  // integration
  Integrator integrator = Integrator::Euler;
  double disp_max = 1e-3;
  DtRule dt_rule = DtRule::DispMax;
  // disp_max rule with the sliding speed of the previous evaluation, as LF_DEM's adaptTimeStep
  // (its max_sliding_velocity is updated while the previous step moved); `lfdem convert` sets it
  bool dt_slide_lag = false;
  double local_error_tol = 1e-5;  // a_s, DtRule::LocalError only
  double dt_min = 0.0;   // 0 = no clamp
  double dt_max = 0.0;   // 0 = no clamp
  double max_overlap_abort = 0.5;  // |xi| beyond this (max reduced overlap) stops the run

  // solver
  double cg_tol = 1e-4;       // relative residual (perf/bias/README.md: no bias against 1e-10)
  double cg_tol_start = 1e-10;  // ... of the starting configuration's evaluation (no warm start; its strain-0 row)
  // Stress control: the shear rate's error budget. Each solve's tolerance is
  // clamp(cg_rate_error / (1 + A), cg_tol, cg_tol_max), A = |sigma_RI| / (sigma - sigma_RI) the
  // amplification of the rate-independent column's xz stress into gamma_dot in the previous
  // evaluation (docs/physics.md §7). 0, or cg_tol_max <= cg_tol: every solve at cg_tol.
  double cg_rate_error = 5e-3;
  double cg_tol_max = 1e-3;
  int cg_max_iter = 2000;
  // the initial guess of the rate-independent column (rate control: the one column) and of the
  // per-force stress groups' solves: the least-squares combination of the last
  // cg_guess_history solutions (kernels/cg_guess.hpp); 0 or 1: the last solution alone (the
  // per-force solves: zero)
  int cg_guess_history = 3;
  Preconditioner preconditioner = Preconditioner::Auto;
  // at least this many particles per IC(0) domain (kernels/ic0.hpp; more than one thread);
  // 0 (auto): min(1000, N/2), so that a step on two or more threads has two domains or more
  int ic0_chunk = 0;
  // IC(0): a pivot block that is not SPD is replaced by the row's own diagonal block (one
  // factorisation, kernels/ic0.hpp) instead of refactoring everything with a diagonal shift
  bool ic0_local_pivots = true;
  // Stress control with the step on one thread (Kokkos Serial, e.g. below serial_below) and
  // host_task_threads >= 2: the two columns' CG solves run side by side, one host thread each
  // (kernels/host_tasks.hpp), bitwise the arithmetic of solving them together on one thread
  bool columns_apart = true;
  // Host backends with two or more threads: every CG solve in one OpenMP region, its row loops
  // shared by the threads with a spin barrier after each and Kokkos Serial's reduction
  // arithmetic (kernels/host_team.hpp; the iterates do not depend on the thread count);
  // false: each row loop a Kokkos parallel region
  bool cg_team = true;
  // not a scene key: the host threads the run may use beside a one-thread step (lfdem run sets
  // the OpenMP count it was given where serial_below made the step Serial); 1 = none
  int host_task_threads = 1;

  // run and output (strain units)
  double strain_end = 2.0;
  // Start of the steady-state window (strain): the run summary's averages and, by default,
  // `lfdem analyze` and `lfdem sweep collect` sample strain >= sample_from. 2 as the paper;
  // a run that ends before it reports "no sampled window" (not an error).
  double sample_from = 2.0;
  double data_every = 0.01;       // observables cadence
  double frame_every = 0.05;      // particle frames + contacts cadence
  double checkpoint_every = 0.5;  // periodic checkpoints
  StressParts stress_parts = StressParts::PerForce;  // stress groups of the written rows
  // CG tolerance of the per-force groups' solves; 0: the row's own evaluation's (Observables::
  // cg_tol). Until session 21 they were solved to cg_tol on every row, up to 10x tighter than
  // the step's own solve under cg_rate_error (perf/README.md "Session 21").
  double stress_parts_tol = 0;
  std::string backend = "default";  // "default" (OpenMP/CUDA) or "serial"
  // lfdem run: "default" on a multi-threaded host build runs N < this on one thread (Serial);
  // 1000 before session 16's one-region CG (perf/README.md "Session 16": 2 threads lose at
  // N = 150, gain at 300 and 500)
  int serial_below = 300;
  // lfdem run, a multi-threaded host step: on one thread (Kokkos Serial) while other processes
  // hold the cores, on all threads again once they are free (src/contention.hpp). Auto: where
  // the thread count was not chosen (no OMP_NUM_THREADS / KOKKOS_NUM_THREADS / --kokkos-*),
  // Always: also where it was, Off: never (the threads of the start throughout)
  AdaptThreads adapt_threads = AdaptThreads::Auto;

  void apply_lfdem_compat() {
    if (!lfdem_compat) return;
    repulsion_prefactor_lfdem = true;
    ym_in_su = true;
    approx_dashpot_torque = true;
    einstein_term = false;
  }
  // The seed's formulas for every convention switch (what lfdem_compat = false starts from).
  void apply_seed_conventions() {
    lfdem_compat = false;
    repulsion_prefactor_lfdem = false;
    ym_in_su = false;
    approx_dashpot_torque = false;
    einstein_term = true;
  }
};

}  // namespace lfdem
