#include "analysis/network.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <stdexcept>

namespace lfdem::analysis {

Lattice Lattice::box2d(double Lx, double Ly, double delta) {
  Lattice l;
  l.dim = 2;
  l.A[0][0] = Lx;
  l.A[1][0] = delta;
  l.A[1][1] = Ly;
  l.L[0] = Lx;
  l.L[1] = Ly;
  return l;
}

Lattice Lattice::box3d(double lx, double ly, double lz, double D) {
  Lattice l;
  l.dim = 3;
  l.A[0][0] = lx;
  l.A[1][1] = ly;
  l.A[2][0] = D;
  l.A[2][2] = lz;
  l.L[0] = lx;
  l.L[1] = ly;
  l.L[2] = lz;
  return l;
}

void case_shifts(Network& net) {
  const int M = net.M();
  net.shift.assign(2 * (size_t)M, 0);
  const double Lx = net.lattice.A[0][0], Ly = net.lattice.A[1][1], delta = net.lattice.A[1][0];
  for (int m = 0; m < M; ++m) {
    int i = net.ci[m], j = net.cj[m];
    double dx = net.pos[2 * j] - net.pos[2 * i], dy = net.pos[2 * j + 1] - net.pos[2 * i + 1];
    long ny = std::lround(dy / Ly);
    long nx = std::lround((dx - ny * delta) / Lx);
    net.shift[2 * m] = (int)-nx;
    net.shift[2 * m + 1] = (int)-ny;
  }
}

WindingResult cluster_windings(const Network& net, const std::vector<int>& label, int ncl,
                               const std::vector<char>& use) {
  const int N = net.N, M = net.M(), dim = net.dim();
  WindingResult res;
  res.clusters.assign(ncl, ClusterWinding{});
  res.offset.assign(N, IVec{0, 0, 0});
  // adjacency (contact order) restricted to intra-cluster contacts
  std::vector<int> off(N + 1, 0), adj;
  auto ok = [&](int m) {
    int a = label[net.ci[m]];
    return a >= 0 && a == label[net.cj[m]] && (use.empty() || use[m]);
  };
  for (int m = 0; m < M; ++m)
    if (ok(m)) { ++off[net.ci[m] + 1]; ++off[net.cj[m] + 1]; }
  for (int i = 0; i < N; ++i) off[i + 1] += off[i];
  adj.resize(off[N]);
  {
    std::vector<int> fill(off.begin(), off.end() - 1);
    for (int m = 0; m < M; ++m)
      if (ok(m)) { adj[fill[net.ci[m]]++] = m; adj[fill[net.cj[m]]++] = m; }
  }
  std::vector<char> seen(N, 0), used(M, 0);
  std::vector<std::vector<IVec>> gens(ncl);
  std::vector<int> queue;
  std::vector<double> lo(ncl * 3, std::numeric_limits<double>::infinity()),
      hi(ncl * 3, -std::numeric_limits<double>::infinity());
  for (int root = 0; root < N; ++root) {
    int c = label[root];
    if (c < 0 || seen[root]) continue;
    seen[root] = 1;
    queue.clear();
    queue.push_back(root);
    for (size_t q = 0; q < queue.size(); ++q) {
      int i = queue[q];
      for (int p = off[i]; p < off[i + 1]; ++p) {
        int m = adj[p];
        if (used[m]) continue;
        used[m] = 1;
        int j = net.ci[m] == i ? net.cj[m] : net.ci[m];
        int sg = net.ci[m] == i ? 1 : -1;  // shift from i's side
        IVec mj = res.offset[i];
        for (int d = 0; d < dim; ++d) mj[d] += sg * net.shift[dim * (size_t)m + d];
        if (!seen[j]) {
          seen[j] = 1;
          res.offset[j] = mj;
          queue.push_back(j);
        } else {
          IVec w{0, 0, 0};
          bool nz = false;
          for (int d = 0; d < dim; ++d) { w[d] = mj[d] - res.offset[j][d]; nz |= w[d] != 0; }
          if (nz) {
            gens[c].push_back(w);
            // the image of j reached through this cycle also belongs to the unwrapped cluster
            for (int d = 0; d < dim; ++d) {
              double u = net.pos[dim * (size_t)j + d];
              for (int a = 0; a < dim; ++a) u += mj[a] * net.lattice.A[a][d];
              lo[3 * c + d] = std::min(lo[3 * c + d], u);
              hi[3 * c + d] = std::max(hi[3 * c + d], u);
            }
          }
        }
      }
    }
  }
  for (int i = 0; i < N; ++i) {
    int c = label[i];
    if (c < 0) continue;
    for (int d = 0; d < dim; ++d) {
      double u = net.pos[dim * (size_t)i + d];
      for (int a = 0; a < dim; ++a) u += res.offset[i][a] * net.lattice.A[a][d];
      lo[3 * c + d] = std::min(lo[3 * c + d], u);
      hi[3 * c + d] = std::max(hi[3 * c + d], u);
    }
  }
  for (int c = 0; c < ncl; ++c) {
    auto& cw = res.clusters[c];
    cw.basis = hermite_normal_form(gens[c], dim);
    cw.rank = (int)cw.basis.size();
    for (const auto& row : cw.basis)
      for (int d = 0; d < dim; ++d) cw.wraps_dir[d] = cw.wraps_dir[d] || row[d] != 0;
    for (int d = 0; d < dim; ++d)
      if (hi[3 * c + d] - lo[3 * c + d] >= net.lattice.L[d] * (1 - 1e-12)) cw.extent_spanning = true;
  }
  return res;
}

RigidityAnalysis analyze_rigidity(const Network& net, bool overcon) {
  RigidityAnalysis ra;
  if (net.dim() != 2)
    throw std::invalid_argument("rigid clusters: the (3,3) pebble game applies to 2D networks only (use k-neighbour clusters in 3D)");
  ra.pg = pebble_game_33(net.N, net.ci, net.cj, net.ncons, overcon);
  const auto& pg = ra.pg;
  const int N = net.N, M = net.M();
  ra.particle_interior.assign(N, 0);
  ra.particle_allnbr_rigid.assign(N, 0);
  ra.cluster_isolated.assign(pg.n_clusters, 1);
  std::vector<char> interior(N, 1), allnbr(N, 1);
  for (int m = 0; m < M; ++m) {
    if (net.ncons[m] <= 0) continue;
    int i = net.ci[m], j = net.cj[m];
    int a = pg.particle_label[i], b = pg.particle_label[j];
    if (a != b || a < 0) { interior[i] = 0; interior[j] = 0; }
    if (b < 0) allnbr[i] = 0;
    if (a < 0) allnbr[j] = 0;
    if (a != b) {
      if (a >= 0) ra.cluster_isolated[a] = 0;
      if (b >= 0) ra.cluster_isolated[b] = 0;
    }
  }
  for (int i = 0; i < N; ++i) {
    int c = pg.particle_label[i];
    if (c < 0) continue;
    ++ra.n_member;
    ra.particle_interior[i] = interior[i];
    ra.particle_allnbr_rigid[i] = allnbr[i];
    ra.n_interior += interior[i];
    ra.n_allnbr_rigid += allnbr[i];
    ra.n_isolated_member += ra.cluster_isolated[c];
  }
  for (int s : pg.cluster_size) ra.largest_cluster = std::max(ra.largest_cluster, s);
  if (net.has_geometry) {
    ra.has_wrap = true;
    std::vector<char> use(M);
    for (int m = 0; m < M; ++m) use[m] = net.ncons[m] > 0;
    ra.winding = cluster_windings(net, pg.particle_label, pg.n_clusters, use);
    ra.cluster_wrap_rank.resize(pg.n_clusters);
    for (int c = 0; c < pg.n_clusters; ++c) ra.cluster_wrap_rank[c] = ra.winding.clusters[c].rank;
  }
  return ra;
}

KClusters k_neighbour_clusters(const Network& net, int k, bool count_all) {
  KClusters kc;
  kc.k = k;
  const int N = net.N, M = net.M();
  kc.deg.assign(N, 0);
  std::vector<char> use(M, 0);
  for (int m = 0; m < M; ++m) {
    if (!count_all && net.ncons[m] <= 0) continue;
    ++kc.deg[net.ci[m]];
    ++kc.deg[net.cj[m]];
  }
  std::vector<int> p(N);
  std::iota(p.begin(), p.end(), 0);
  auto f = [&](int v) { while (p[v] != v) { p[v] = p[p[v]]; v = p[v]; } return v; };
  for (int m = 0; m < M; ++m) {
    if (!count_all && net.ncons[m] <= 0) continue;
    int i = net.ci[m], j = net.cj[m];
    if (kc.deg[i] < k || kc.deg[j] < k) continue;
    use[m] = 1;
    int a = f(i), b = f(j);
    if (a != b) p[std::max(a, b)] = std::min(a, b);
  }
  kc.label.assign(N, -1);
  std::vector<int> id(N, -1);
  for (int i = 0; i < N; ++i) {
    if (kc.deg[i] < k) continue;
    ++kc.n_kparticles;
    int r = f(i);
    if (id[r] < 0) { id[r] = kc.n_kclusters++; kc.sizes.push_back(0); }
    kc.label[i] = id[r];
    ++kc.sizes[id[r]];
  }
  for (int s : kc.sizes) kc.largest = std::max(kc.largest, s);
  if (net.has_geometry) {
    kc.has_wrap = true;
    auto w = cluster_windings(net, kc.label, kc.n_kclusters, use);
    kc.winding = std::move(w.clusters);
    for (int c = 0; c < kc.n_kclusters; ++c) {
      const auto& cw = kc.winding[c];
      if (cw.rank > 0) {
        kc.percolating = true;
        kc.largest_wrapping = std::max(kc.largest_wrapping, kc.sizes[c]);
      }
      for (int d = 0; d < 3; ++d) kc.percolating_dir[d] = kc.percolating_dir[d] || cw.wraps_dir[d];
      kc.extent_spanning = kc.extent_spanning || cw.extent_spanning;
    }
  }
  return kc;
}

}  // namespace lfdem::analysis
