#pragma once
// Host-side snapshots: what I/O writes and analysis reads. Plain std::vector data.
#include <string>
#include <vector>

namespace lfdem {

// Observables of one velocity evaluation (spec §7.3). Viscosities are relative (eta_r);
// stresses in sigma0; shear rate in gammadot0.
struct Observables {
  double strain = 0, time = 0, dt = 0;
  double shear_rate = 0;
  double viscosity = 0, viscosity_contact = 0, viscosity_hydro = 0, viscosity_repulsive = 0;
  double N1 = 0, N2 = 0;
  double Z = 0;            // 2 N_frictional / N
  double min_gap = 0;      // minimum reduced gap xi over pairs
  double max_overlap = 0;  // max(-xi) over contacts, 0 if none
  int cg_iterations = 0;   // total over the right-hand sides of this evaluation
  double cg_residual = 0;
  int n_contacts = 0;
  long step = 0;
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
