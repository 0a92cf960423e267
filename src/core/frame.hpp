#pragma once
// Host-side snapshots: what I/O writes and analysis reads. Plain std::vector data.
#include <algorithm>
#include <string>
#include <vector>
#include "src/core/stress_groups.hpp"

namespace lfdem {

// Observables of one velocity evaluation (docs/physics.md §8.2). Viscosities are relative (eta_r);
// stresses in sigma0; shear rate in gammadot0.
struct Observables {
  double strain = 0, time = 0, dt = 0;
  double shear_rate = 0;
  // eta_r and its groups (docs/interfaces.md, "Stress groups"; [output] stress_parts):
  // contact = springs + dashpots (x.F, and the stresslet of the velocity the springs induce),
  // hydro = flow-driven (solvent, R_SE:E and the stresslet of the velocity R_FE:E induces),
  // repulsive (x.F + the stresslet of its velocity), dashpot = the stresslet of the velocity the
  // dashpots' affine force -R_dash.U^inf induces (0 with stress_parts = "total_velocity")
  double viscosity = 0, viscosity_contact = 0, viscosity_hydro = 0, viscosity_repulsive = 0;
  double viscosity_dashpot = 0;
  double N1 = 0, N2 = 0;
  double Z = 0;            // 2 N_frictional / N (= frictional_contact_number; kept for old readers)
  double contact_number = 0;             // 2 N_contacts / N, every contact (state >= 1)
  double frictional_contact_number = 0;  // 2 N_frictional / N, non-sliding + sliding (state >= 2)
  int n_interactions = 0;  // pairs in contact or within the lubrication range (LF_DEM's interactions)
  double min_gap = 0;      // minimum reduced gap xi over pairs
  double max_overlap = 0;  // max(-xi) over contacts, 0 if none
  double max_velocity = 0;          // max |U - U^inf| over particles (non-affine), in a gammadot0
  double max_angular_velocity = 0;  // max |W - W^inf| over particles, in gammadot0
  double max_tangential_displacement = 0;  // max |u_t| (tangential spring stretch) over contacts
  // LF_DEM's "energy" (its getPotentialEnergy, in its internal units: F_R a under stress
  // control, F_H a under rate control): contact springs kn abar^2 xi^2/2 (+ kt abar |u_t|^2/2,
  // kr abar |u_r|^2/2 for state >= 2) + per interacting pair with repulsion
  // G lambda exp(-h/lambda) (h > 0) or G lambda (1 - h), G = a0 a1/(a0+a1) (no amplitude)
  double energy = 0;
  // particle pressure -tr(sigma)/3 of the total stress and of the contact group, in sigma0
  double pressure = 0, pressure_contact = 0;
  // stress tensors in sigma0, components xx, xy, xz, yz, yy, zz (LF_DEM's order), of the total
  // and of each group: [0] total, [1] contact, [2] hydro, [3] repulsive, [4] dashpot (as above)
  static constexpr int kStressGroups = kNumStressGroups + 1;  // total, then src/core/stress_groups.hpp
  double stress[kStressGroups][6] = {};
  int cg_iterations = 0;   // total over the right-hand sides of this evaluation
  double cg_residual = 0;
  double cg_tol = 0;       // the CG tolerance of this evaluation ([solver] cg_rate_error's rule or cg_tol)
  int n_contacts = 0;
  long step = 0;
};

// Wall-clock seconds spent in each phase of Simulation::step() since construction or the
// last reset (each phase ends with a Kokkos::fence, so GPU work is charged where it runs).
struct PhaseTimes {
  double neighbor = 0;    // neighbour-list update/rebuild, history re-attach, pair geometry, Coulomb update
  double forces = 0;      // tangential increments, springs, repulsion, gathers, packing
  double resistance = 0;  // pair blocks, block-Jacobi inverses, hydrodynamic right-hand side
  double precond = 0;     // block IC(0) factorisation
  double solve = 0;       // PCG (operator applies, preconditioner sweeps, BLAS-1)
  double stress = 0;      // stress sums
  double update = 0;      // velocities, contact statistics, moves, step backup
  long steps = 0, evaluations = 0;
  long cg_iterations = 0;  // summed over right-hand sides
  long cg_iterations_rp = 0;   // ... of which the rate-proportional column's (stress control)
  long cg_step_solves = 0;     // evaluations of steps (not the starting configuration's), and
  double cg_log_tol_sum = 0;   // ... the sum of log10 of their CG tolerances ([solver] cg_rate_error)
  double cg_tol_min = 0, cg_tol_max = 0;  // ... their range (0 before the first)
  long ic0_shifted = 0;    // IC(0) factorisations that needed a diagonal shift
  long ic0_failed = 0;     // ... that failed even shifted (block Jacobi used instead)
  long cg_apart_solves = 0;   // solves with the two columns side by side ([solver] columns_apart)
  long cg_seq_solves = 0;     // ... one after the other ([solver] columns_apart elsewhere)
  long cg_team_solves = 0;     // step solves on a host team ([solver] cg_team), and its threads
  int cg_team_threads = 0;
  long cg_guesses = 0;        // solves started from the last solutions' combination ([solver] cg_guess_history)
  long ic0_local_pivots = 0;  // pivot blocks replaced by their A_ii ([solver] ic0_local_pivots)
  long ic0_factors = 0;    // IC(0) factorisations, and their domains and separator particles summed
  long ic0_domains_sum = 0, ic0_separator_sum = 0, ic0_particles_sum = 0;
  long rejected_steps = 0; // dt_rule local_error: steps taken again with a smaller dt
  double local_error_sum = 0, local_error_max = 0;  // ... the kept steps' error estimates (a_s)
  // outside step(): the per-force stress groups of written rows (Simulation::output_observables,
  // [output] stress_parts = "per_force"): seconds, rows, CG iterations
  double stress_parts = 0;
  long stress_parts_rows = 0, stress_parts_cg_iterations = 0;
  double total() const { return neighbor + forces + resistance + precond + solve + stress + update; }
  // o's phases and counts added to these (a run continued on another backend:
  // Simulation::rebuild_on); ranges and maxima merged
  void add(const PhaseTimes& o) {
    if (o.cg_step_solves > 0) {
      cg_tol_min = cg_step_solves > 0 ? std::min(cg_tol_min, o.cg_tol_min) : o.cg_tol_min;
      cg_tol_max = cg_step_solves > 0 ? std::max(cg_tol_max, o.cg_tol_max) : o.cg_tol_max;
    }
    neighbor += o.neighbor; forces += o.forces; resistance += o.resistance; precond += o.precond;
    solve += o.solve; stress += o.stress; update += o.update;
    steps += o.steps; evaluations += o.evaluations;
    cg_iterations += o.cg_iterations; cg_iterations_rp += o.cg_iterations_rp;
    cg_step_solves += o.cg_step_solves; cg_log_tol_sum += o.cg_log_tol_sum;
    ic0_shifted += o.ic0_shifted; ic0_failed += o.ic0_failed;
    cg_apart_solves += o.cg_apart_solves; cg_seq_solves += o.cg_seq_solves;
    cg_team_solves += o.cg_team_solves; cg_team_threads = std::max(cg_team_threads, o.cg_team_threads);
    cg_guesses += o.cg_guesses; ic0_local_pivots += o.ic0_local_pivots; ic0_factors += o.ic0_factors;
    ic0_domains_sum += o.ic0_domains_sum; ic0_separator_sum += o.ic0_separator_sum;
    ic0_particles_sum += o.ic0_particles_sum;
    rejected_steps += o.rejected_steps; local_error_sum += o.local_error_sum;
    local_error_max = std::max(local_error_max, o.local_error_max);
    stress_parts += o.stress_parts; stress_parts_rows += o.stress_parts_rows;
    stress_parts_cg_iterations += o.stress_parts_cg_iterations;
  }
};

struct HostFrame {
  int dim = 2, N = 0;
  double lx = 0, ly = 0, lz = 0, shear_disp = 0;
  double strain = 0, time = 0, shear_rate = 0;
  long step = 0;
  std::vector<double> pos, vel, omega;  // 3N each; box frame, z in [0,lz), lab-frame velocities
  std::vector<double> radius;           // N
  std::vector<int> species;             // N
  // contact network: every pair with state >= 1
  std::vector<int> c_p0, c_p1, c_state;   // M each
  std::vector<double> c_fn;               // M, normal force (>0 repulsive), spring+dashpot
  std::vector<double> c_ft;               // 3M, tangential force on p0
  std::vector<int> c_image;               // 3M, (nx, ny, nz) image of p1, see Box::min_image
  Observables obs;
};

}  // namespace lfdem
