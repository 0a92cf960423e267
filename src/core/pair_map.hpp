#pragma once
// Pairs (i_k, j_k) renumbered through a particle map (new index of particle i = idx(i)),
// re-oriented so that p0 < p1 and sorted by (p0, p1). A re-oriented pair is seen from the other
// particle: quantities of p0 relative to p1 (tangential force or displacement, image) change
// sign, which `sign` carries. Used where pairs change numbering: snapshots (internal -> input
// order) and restarts (stored -> internal order). Kokkos-free.
#include <algorithm>
#include <vector>

namespace lfdem {

struct MappedPair {
  int p0, p1;
  long long k;  // index of the pair in the input list
  double sign;  // +1 kept, -1 re-oriented
};

template <class I, class J, class Idx>
std::vector<MappedPair> map_pairs(const std::vector<long long>& ks, I i_of, J j_of, Idx idx) {
  std::vector<MappedPair> out;
  out.reserve(ks.size());
  for (long long k : ks) {
    const int a = idx(i_of(k)), b = idx(j_of(k));
    out.push_back({std::min(a, b), std::max(a, b), k, a < b ? 1.0 : -1.0});
  }
  std::sort(out.begin(), out.end(), [](const MappedPair& x, const MappedPair& y) {
    return x.p0 != y.p0 ? x.p0 < y.p0 : (x.p1 != y.p1 ? x.p1 < y.p1 : x.k < y.k);
  });
  return out;
}

}  // namespace lfdem
