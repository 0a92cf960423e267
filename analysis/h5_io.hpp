#pragma once
// The analysis results file (ANALYSIS.h5), written on the one HDF5 layer of src/io/h5md.hpp,
// and the run's steady-state window. Trajectories are read with lfdem::TrajectoryReader
// (src/io/h5md.hpp), the one reader of the engine, the analyses and the converter. Host only.
#include <string>

#include "analysis/frame_analysis.hpp"
#include "src/io/h5md.hpp"
#include "src/core/frame.hpp"

namespace lfdem::analysis {

// The steady-state window start of the run that wrote TRAJ.h5: [run].sample_from of its
// /parameters@scene_toml; `fallback` when the file has no scene (e.g. converted LF_DEM output).
double trajectory_window_start(const std::string& traj, double fallback);

// Writes ANALYSIS.h5:
//  /            attrs source, creator, from_strain
//  /frames/     one entry per analysed frame: strain, step, shear_rate, Z, Z_net,
//               sliding_fraction, n_frictional, omega_std, omega_kurtosis; 2D also rank,
//               redundant, dof, n_clusters, largest_cluster, n_overcon_contacts,
//               n_wrapping_clusters, m_rig_{member,interior,allnbr_rigid,isolated};
//               k<k>/{n_kparticles, n_kclusters, largest, percolating (winding), extent_spanning,
//               percolating_x, [percolating_y,] percolating_z}  (k = 3 in 2D; 4, 5 in 3D)
//  /summary     attrs: n_frames, N, dim, Z, Z_net, sliding_fraction; 2D m_rig_<reading>, m_rig and
//               chi_rig of the default reading m_rig_reading (kDefaultReading: member),
//               m_rig_std_<reading>, chi_rig_<reading>,
//               N_C, largest_cluster; f_perc_k<k>, f_extent_k<k>, f_perc_{x,[y,]z}_k<k>;
//               r0_vx, r0_vz, C_omega_near, omega_std, omega_kurtosis, omega_prime_std
//  /clusters/   (2D) size, count (cluster-size distribution over all frames); Omega_nonaffine,
//               Omega_lab, Omega_cluster_size, Omega_frame, Omega_wrap_rank (one per cluster)
//  /correlations/ r (bin centres), C_vx, C_vz, [C_vy,] C_omega, pair_count; attrs a_s, r0_*;
//               omega_r_theta/{all, inside_inside, inside_outside}[_count] as [n_r, n_theta],
//               r_edges, theta_edges (theta = atan2(dz, dx) in [-pi, pi); both orderings of
//               every pair are binned, so the map is centrally symmetric)
//  /pdf/        omega_prime (bin centres), all, all_err, inside_<pop>, inside_<pop>_err,
//               outside_<pop>, outside_<pop>_err (pop = rigid_member in 2D, k4 and k5 in 3D):
//               *_err binomial per bin; all_err_frames, inside_/outside_<pop>_err_frames the
//               standard error of the mean over snapshots (correlated samples).
void write_analysis_h5(const std::string& path, const TrajectoryAnalysis& ta, const std::string& source);

}  // namespace lfdem::analysis
