#pragma once
// Per-frame and trajectory-averaged analysis of HostFrame snapshots (paper observables, docs/physics.md §10).
#include <array>
#include <map>
#include <string>
#include <vector>

#include "analysis/motion.hpp"
#include "analysis/network.hpp"
#include "src/core/frame.hpp"

namespace lfdem::analysis {

// Which particles count as "rigid" for m_rig (FORMAT.md readings).
enum class RigidReading { member, interior, allnbr, isolated };
const char* reading_name(RigidReading r);
// The one default reading, used by /summary@m_rig, /summary@chi_rig, `lfdem analyze`'s summary,
// the plots and the inside/outside populations: `member` (every particle of a rigid cluster).
// The paper's text defines n_i through "a rigid cluster whose contacts are all internal", but its
// numbers count members: at phi = 0.740 it quotes m_rig = 0.19 as ~380 particles in ~75 clusters,
// ~5 per cluster, and clusters that small have almost no particle without an outside contact
// (on our N = 2000 runs the interior reading is 4-7x smaller than member).
constexpr RigidReading kDefaultReading = RigidReading::member;

struct AnalysisOptions {
  double from_strain = 2.0;   // frames with strain < from_strain are skipped by TrajectoryAnalysis
  double dr = 0.1;            // C(r) bin width, units of a_s (smallest radius)
  double rmax = -1;           // C(r) range (a_s); <= 0: half the smallest box side
  double near_gap = 0.1;      // near-contact pairs: r < a_i + a_j + near_gap * a_s
  double rt_dr = 0.5, rt_rmax = 10.0;  // C_omega(r, theta) bins (a_s)
  int rt_ntheta = 36;
  double pdf_max = 5.0;       // P(omega') on [-pdf_max, pdf_max]
  int pdf_bins = 100;
  RigidReading inside = kDefaultReading;  // 2D inside/outside populations
  std::vector<int> ks_2d{3}, ks_3d{4, 5};
  bool correlations = true;
};

// Network of a frame: frictional contacts (state 2: 2 constraints, state 3: 1), frictionless
// (state 1) kept with 0 constraints; geometry (x,z) in 2D, (x,y,z) in 3D; shift = stored image.
Network frame_network(const HostFrame& f);

struct KFrame {
  int k = 0, n_kparticles = 0, n_kclusters = 0, largest = 0, largest_wrapping = 0;
  bool percolating = false, extent_spanning = false;
  std::array<bool, 3> perc_dir{{false, false, false}};  // per lattice direction (x, [y,] z)
};

struct FrameResult {
  double strain = 0, shear_rate = 0;
  long step = 0;
  int N = 0, dim = 2;
  int n_frictional = 0, n_sliding = 0, n_net = 0;
  double Z = 0, Z_net = 0, sliding_fraction = 0;
  // 2D rigidity
  bool rigidity = false;
  long long rank = 0, redundant = 0, dof = 0;
  int n_clusters = 0, largest_cluster = 0, n_member = 0, n_interior = 0, n_allnbr = 0,
      n_isolated_member = 0, n_overcon_contacts = 0, n_wrapping_clusters = 0;
  std::vector<int> cluster_sizes;
  std::vector<int> rigid_label;  // per particle: rigid cluster id, -1 none (2D)
  double m_rig[4] = {0, 0, 0, 0};  // by RigidReading
  std::vector<double> Omega_nonaffine, Omega_lab;  // per rigid cluster (cluster id order)
  std::vector<int> Omega_size, Omega_wrap;
  std::vector<KFrame> kres;
  double omega_std = 0, omega_kurtosis = 0;  // of omega~ = omega_y - gammadot/2 in this frame
};

// Everything about one frame; `acc` (optional) accumulates correlations/PDFs.
struct MotionAccumulator;
FrameResult analyze_frame(const HostFrame& f, const AnalysisOptions& opt, MotionAccumulator* acc = nullptr);

struct MotionAccumulator {
  bool init = false;
  int dim = 2;
  double a_s = 1;
  RadialCorrelation Cvx, Cvy, Cvz, Cw;
  double near_sum = 0, near_count = 0, near_var = 0, near_var_n = 0;
  // C_omega(r, theta), unnormalised <omega'_i omega'_j>, populations: 0 all, 1 in-in, 2 in-out
  int nr = 0, nt = 0;
  double rt_dr = 0.5;
  std::vector<double> rt_sum[3], rt_cnt[3];
  Moments w_tilde, w_prime;  // pooled omega~ and omega'
  Histogram pdf_all;
  std::vector<std::string> pop_names;          // e.g. "rigid" (2D), "k4", "k5" (3D)
  std::vector<Histogram> pdf_in, pdf_out;
  std::vector<Moments> mom_in, mom_out;
};

struct TrajectorySummary {
  int n_frames = 0, N = 0, dim = 2;
  double Z = 0, Z_net = 0, sliding_fraction = 0;
  bool rigidity = false;
  double m_rig[4] = {0, 0, 0, 0}, m_rig_std[4] = {0, 0, 0, 0}, chi_rig[4] = {0, 0, 0, 0};
  double N_C = 0, largest_cluster = 0;
  std::map<int, long long> cluster_size_hist;  // size -> number of clusters (all frames)
  std::vector<int> ks;
  std::vector<double> f_perc, f_extent;        // per k
  std::vector<std::array<double, 3>> f_perc_dir;
  double r0_vx = NAN, r0_vz = NAN, C_omega_near = NAN;
  double omega_std = NAN, omega_kurtosis = NAN, omega_prime_std = NAN;
  std::vector<double> Omega_nonaffine, Omega_lab;  // pooled over frames
};

class TrajectoryAnalysis {
 public:
  explicit TrajectoryAnalysis(AnalysisOptions o = {}) : opt_(std::move(o)) {}
  // Returns false (and ignores the frame) when its strain < from_strain.
  bool add(const HostFrame& f);
  const std::vector<FrameResult>& frames() const { return frames_; }
  const MotionAccumulator& motion() const { return acc_; }
  TrajectorySummary summary() const;
  const AnalysisOptions& options() const { return opt_; }

 private:
  AnalysisOptions opt_;
  std::vector<FrameResult> frames_;
  MotionAccumulator acc_;
};

}  // namespace lfdem::analysis
