#pragma once
// (3,3) pebble game on a 2D frictional contact multigraph (generic body-bar / (3,3) counting),
// with rigid-component detection and over-constrained (circuit) edges.
//
// Each particle is a node with 3 pebbles (2 translations + 1 rotation). A contact with
// `ncons = 2` (non-sliding) adds two parallel edge copies, `ncons = 1` (sliding) one copy,
// `ncons = 0` none (e.g. a frictionless contact). An edge copy is independent if 4 pebbles can
// be gathered on its ends.
//
// Algorithm (host, single core):
//  * Phase 1 -- online pebble game on CONTRACTED tight sets. For l = k = 3 the rigid components
//    (maximal (3,3)-tight vertex sets) are vertex-disjoint, and contracting a tight set into
//    one body with 3 pebbles is exact for (k,k) count matroids. Bodies live in a union-find;
//    a copy whose ends are in one body is redundant in O(1). After each accepted copy, if
//    {u,v} hold exactly 3 pebbles and their out-reach finds no other free pebble, that reach is
//    the minimal tight set through u,v and is contracted at once (incremental marking with
//    per-search stamps). Body out-degree is <= 3, so searches stay short; no reverse scans of
//    big cluster boundaries. A final pass over accepted copies whose ends are still in
//    different bodies contracts the minimal tight set through them when only 3 pebbles can
//    be gathered; afterwards every body is a maximal rigid component.
//  * Phase 2 -- over-constrained contacts. A redundant copy's fundamental circuit is e plus all
//    basis edges induced by the minimal tight set T(e) containing its ends, and T(e) is exactly
//    the set reached by the failed 4th-pebble search. Phase 2 replays the copies internal to
//    rigid clusters (circuits live inside them) in the same order, contracting each T(e)
//    (tight sets that meet have a tight union whose induced basis is the union of theirs);
//    copies inside an already over-constrained region cost O(1). Copies becoming internal are
//    reported through incidence lists merged small-to-large.
// Measured (perf/bench_analysis, one core): N = 10^4 perturbed-lattice networks at Z = 3..4 in
// ~0.04 s, N = 10^6 at Z = 3.5 in ~3 s (phase 2 included).
#include <vector>

namespace lfdem::analysis {

struct PebbleResult {
  int N = 0, M = 0;
  long long rank = 0;        // accepted edge copies (independent constraints)
  long long redundant = 0;   // 2*n_nonsliding + n_sliding - rank
  long long dof = 0;         // 3N - rank (trivial motions included)
  int n_conn = 0;            // connected pieces of the graph of contacts with ncons>0 (isolated particles count)
  long long floppy_internal = 0;  // dof - 3*n_conn
  int n_clusters = 0;
  std::vector<int> cluster_size;      // per cluster id; ids numbered by increasing smallest member
  std::vector<int> particle_label;    // N: cluster id or -1
  std::vector<int> contact_label;     // M: cluster id if both ends in the same cluster, else -1
  std::vector<char> contact_overcon;  // M: 1 if the contact lies in some circuit
  std::vector<int> contact_accepted;  // M: number of accepted copies of the contact (0..ncons)
  long long n_overcon_contacts = 0;
};

// ci, cj: contact ends (0..N-1, ci != cj); ncons: 0, 1 or 2 constraints per contact.
// overcon = false skips phase 2 (contact_overcon then all 0).
PebbleResult pebble_game_33(int N, const std::vector<int>& ci, const std::vector<int>& cj,
                            const std::vector<int>& ncons, bool overcon = true);

}  // namespace lfdem::analysis
