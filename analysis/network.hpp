#pragma once
// Contact-network analyses on plain arrays: rigid-cluster readings, k-neighbour clusters,
// winding (percolation) on the periodic / Lees-Edwards image lattice, unwrapping.
//
// Geometry convention. Positions are `dim` components per particle (2D: (x, y) of the case
// format == (x, z) of our trajectories; 3D: (x, y, z)). The image lattice has `dim` vectors
// A[a] (2D: a1 = (Lx, 0), a2 = (delta, Ly); 3D: (lx,0,0), (0,ly,0), (D,0,lz)). A contact
// (i, j) carries an integer shift s (dim components) with contact vector
//     d_ij = r_j - r_i + sum_a s_a A_a .
// (Trajectory contacts: s = stored image (nx,nz) in 2D / (nx,ny,nz) in 3D, see Box::min_image;
//  case files: s = -(nx, ny) of FORMAT.md.)
#include <array>
#include <vector>

#include "analysis/lattice.hpp"
#include "analysis/pebble_game.hpp"

namespace lfdem::analysis {

struct Lattice {
  int dim = 2;
  double A[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};  // rows: lattice vectors (first dim comps)
  double L[3] = {0, 0, 0};                             // box side along each coordinate
  static Lattice box2d(double Lx, double Ly, double delta);
  static Lattice box3d(double lx, double ly, double lz, double D);
};

// A contact list with optional geometry.
struct Network {
  int N = 0;
  std::vector<int> ci, cj;
  std::vector<int> ncons;     // constraints per contact: 2 non-sliding, 1 sliding, 0 not frictional
  bool has_geometry = false;  // pos, radius, lattice, shift valid
  Lattice lattice;
  std::vector<double> pos;    // dim*N
  std::vector<double> radius; // N
  std::vector<int> shift;     // dim*M
  int dim() const { return lattice.dim; }
  int M() const { return (int)ci.size(); }
};

// Minimum-image shift for the case format (FORMAT.md): ny = round(dy/Ly), nx = round((dx - ny
// delta)/Lx), s = -(nx, ny).
void case_shifts(Network& net);

// Winding of connected clusters. For every cluster c (label[i] == c) a BFS from its smallest
// member through contacts with both ends in c and use[m] != 0 assigns integer image offsets
// m_i (u_i = r_i + sum m_i,a A_a is the unwrapped position); every non-tree contact closes a
// cycle with winding m_i + s_ij - m_j; the winding lattice is their span (HNF basis).
struct ClusterWinding {
  int rank = 0;                  // 0 none, 1 wraps along one lattice direction, 2 (3) more
  std::vector<IVec> basis;       // HNF rows
  std::array<bool, 3> wraps_dir{{false, false, false}};  // some winding has a nonzero component a
  bool extent_spanning = false;  // unwrapped centre extent >= box side along some coordinate
};
struct WindingResult {
  std::vector<ClusterWinding> clusters;
  std::vector<IVec> offset;  // per particle image offset (0 for particles not in a cluster)
};
WindingResult cluster_windings(const Network& net, const std::vector<int>& label, int ncl,
                               const std::vector<char>& use);

// Rigid-cluster readings derived from the pebble game. Particle contacts considered: contacts
// with ncons > 0 (the frictional network).
struct RigidityAnalysis {
  PebbleResult pg;
  std::vector<char> particle_interior;     // in cluster C and every contact of i is in C
  std::vector<char> particle_allnbr_rigid; // in a cluster and every partner is in some cluster
  std::vector<char> cluster_isolated;      // per cluster: no contact leaves it
  int n_member = 0, n_interior = 0, n_allnbr_rigid = 0, n_isolated_member = 0;
  int largest_cluster = 0;
  bool has_wrap = false;
  std::vector<int> cluster_wrap_rank;      // with geometry
  WindingResult winding;                   // with geometry (offsets used for unwrapping)
};
RigidityAnalysis analyze_rigidity(const Network& net, bool overcon = true);

// k-neighbour clusters: deg(i) = number of contacts of i with ncons > 0 (or all contacts if
// count_all); k-particles have deg >= k; k-clusters = connected components of the graph
// induced on k-particles, ids by increasing smallest member (singletons included).
struct KClusters {
  int k = 0;
  int n_kparticles = 0, n_kclusters = 0, largest = 0;
  std::vector<int> deg, label, sizes;
  bool has_wrap = false;
  std::vector<ClusterWinding> winding;  // with geometry
  bool percolating = false;             // some cluster has wrap rank > 0
  std::array<bool, 3> percolating_dir{{false, false, false}};
  bool extent_spanning = false;         // some cluster is extent-spanning
  int largest_wrapping = 0;             // size of the largest wrapping cluster
};
KClusters k_neighbour_clusters(const Network& net, int k, bool count_all = false);

}  // namespace lfdem::analysis
