// (3,3) pebble game with contracted rigid components; see pebble_game.hpp for the algorithm.
#include "analysis/pebble_game.hpp"

#include <algorithm>
#include <numeric>
#include <stdexcept>
#include <string>
#include <utility>

namespace lfdem::analysis {
namespace {

// Pebble game on a graph whose nodes are "bodies" (union-find classes of vertices). Each body
// holds 3 pebbles: free (pf) or covering one of its <= 3 out-edges (out slots).
struct Engine {
  int n = 0;
  const std::vector<int>* eu = nullptr;  // edge copy ends (original vertices)
  const std::vector<int>* ev = nullptr;
  std::vector<int> tail;                 // original vertex covering the copy, -1 if not placed
  std::vector<int> parent, usize, pf, out;
  std::vector<std::vector<int>> inc;     // placed copies incident to a body (lazy: may hold internal ones)
  std::vector<int> mark, pred, memb;
  bool track = false;  // keep incidence lists (phase 2 reports copies that become internal)
  int stamp = 0, cstamp = 0;
  std::vector<int> stack, list;

  Engine(int n_, const std::vector<int>& u, const std::vector<int>& v)
      : n(n_), eu(&u), ev(&v), tail(u.size(), -1), parent(n_), usize(n_, 1), pf(n_, 3),
        out(3 * (size_t)n_, -1), inc(n_), mark(n_, 0), pred(n_, -1), memb(n_, 0) {
    std::iota(parent.begin(), parent.end(), 0);
  }
  int find(int v) {
    while (parent[v] != v) { parent[v] = parent[parent[v]]; v = parent[v]; }
    return v;
  }
  int headv(int e) const { return tail[e] == (*eu)[e] ? (*ev)[e] : (*eu)[e]; }
  void add_out(int b, int e) {
    for (int k = 0; k < 3; ++k)
      if (out[3 * (size_t)b + k] < 0) { out[3 * (size_t)b + k] = e; return; }
    throw std::logic_error("pebble game: out-slot overflow");
  }
  void remove_out(int b, int e) {
    for (int k = 0; k < 3; ++k)
      if (out[3 * (size_t)b + k] == e) { out[3 * (size_t)b + k] = -1; return; }
    throw std::logic_error("pebble game: out-slot missing");
  }
  // DFS from body X over out-edges (Y pinned) for a free pebble; on success move it to X.
  bool find_pebble(int X, int Y) {
    ++stamp;
    mark[X] = stamp;
    mark[Y] = stamp;
    stack.clear();
    stack.push_back(X);
    while (!stack.empty()) {
      int B = stack.back();
      stack.pop_back();
      for (int k = 0; k < 3; ++k) {
        int e = out[3 * (size_t)B + k];
        if (e < 0) continue;
        int H = find(headv(e));
        if (mark[H] == stamp) continue;
        mark[H] = stamp;
        pred[H] = e;
        if (pf[H] > 0) {
          --pf[H];
          int cur = H;
          while (cur != X) {
            int pe = pred[cur];
            int from = find(tail[pe]);
            remove_out(from, pe);
            tail[pe] = headv(pe);
            add_out(cur, pe);
            cur = from;
          }
          ++pf[X];
          return true;
        }
        stack.push_back(H);
      }
    }
    return false;
  }
  // Gather up to `need` pebbles on {U,V} (each body holds at most 3). Returns pf[U]+pf[V] >= need.
  bool gather(int U, int V, int need) {
    while (pf[U] + pf[V] < need) {
      bool got = false;
      if (pf[U] < 3) got = find_pebble(U, V);
      if (!got && pf[V] < 3) got = find_pebble(V, U);
      if (!got) return false;
    }
    return true;
  }
  void place(int e, int tv) {
    tail[e] = tv;
    int T = find(tv), H = find(headv(e));
    --pf[T];
    add_out(T, e);
    if (track) {
      inc[T].push_back(e);
      inc[H].push_back(e);
    }
  }
  // Bodies reachable from U and V along out-edges; false if one (other than U,V) has a free pebble.
  bool reach_closed(int U, int V, std::vector<int>& R) {
    ++stamp;
    R.clear();
    mark[U] = stamp;
    mark[V] = stamp;
    R.push_back(U);
    R.push_back(V);
    for (size_t q = 0; q < R.size(); ++q) {
      int B = R[q];
      for (int k = 0; k < 3; ++k) {
        int e = out[3 * (size_t)B + k];
        if (e < 0) continue;
        int H = find(headv(e));
        if (mark[H] == stamp) continue;
        if (pf[H] > 0) return false;
        mark[H] = stamp;
        R.push_back(H);
      }
    }
    return true;
  }
  // Contract bodies (distinct reps, a closed tight set) into one body with 3 free pebbles and no
  // out-edges (all out-edges of a closed set are internal). With incidence tracking,
  // `on_internal` is called once for every placed copy that becomes internal; lists are merged
  // small-to-large and the largest list is never scanned (its stale internal entries are
  // skipped whenever it is scanned later as a smaller side).
  template <class F>
  int merge(const std::vector<int>& bodies, F&& on_internal) {
    int r = bodies[0];
    for (int b : bodies)
      if ((track ? inc[b].size() : (size_t)usize[b]) > (track ? inc[r].size() : (size_t)usize[r])) r = b;
    ++cstamp;
    for (int b : bodies) memb[b] = cstamp;
    std::vector<int> moved;
    if (track) {
      for (int b : bodies) {
        if (b == r) continue;
        for (int e : inc[b]) {
          int a = find((*eu)[e]), c = find((*ev)[e]);
          if (a == c) continue;  // stale: internal since an earlier merge
          int o = a == b ? c : a;
          if (memb[o] == cstamp) {
            if (o == r || b < o) on_internal(e);  // copies between two non-r members appear twice
          } else {
            moved.push_back(e);
          }
        }
        std::vector<int>().swap(inc[b]);
      }
    }
    for (int b : bodies) {
      if (b == r) continue;
      parent[b] = r;
      usize[r] += usize[b];
    }
    if (track) inc[r].insert(inc[r].end(), moved.begin(), moved.end());
    pf[r] = 3;
    for (int k = 0; k < 3; ++k) out[3 * (size_t)r + k] = -1;
    return r;
  }
};

}  // namespace

PebbleResult pebble_game_33(int N, const std::vector<int>& ci, const std::vector<int>& cj,
                            const std::vector<int>& ncons, bool overcon) {
  const size_t M = ci.size();
  if (cj.size() != M || ncons.size() != M)
    throw std::invalid_argument("pebble_game_33: ci, cj, ncons sizes differ");
  PebbleResult res;
  res.N = N;
  res.M = (int)M;
  std::vector<int> eu, ev, ec;
  long long ncopies = 0;
  for (size_t c = 0; c < M; ++c) {
    if (ci[c] < 0 || ci[c] >= N || cj[c] < 0 || cj[c] >= N || ci[c] == cj[c])
      throw std::invalid_argument("pebble_game_33: bad contact " + std::to_string(c) + " (" +
                                  std::to_string(ci[c]) + "," + std::to_string(cj[c]) + ")");
    if (ncons[c] < 0 || ncons[c] > 2)
      throw std::invalid_argument("pebble_game_33: ncons must be 0, 1 or 2");
    for (int k = 0; k < ncons[c]; ++k) { eu.push_back(ci[c]); ev.push_back(cj[c]); ec.push_back((int)c); }
    ncopies += ncons[c];
  }
  const size_t E = eu.size();
  std::vector<char> accepted(E, 0);
  Engine g(N, eu, ev);
  std::vector<int> R;
  auto nop = [](int) {};
  for (size_t e = 0; e < E; ++e) {
    int U = g.find(eu[e]), V = g.find(ev[e]);
    if (U == V) continue;  // inside a known tight set: redundant
    if (!g.gather(U, V, 4)) {
      // redundant; the failed search reached the minimal tight set containing u,v: contract it
      if (g.reach_closed(U, V, R)) g.merge(R, nop);
      continue;
    }
    g.place((int)e, g.pf[U] > 0 ? eu[e] : ev[e]);
    accepted[e] = 1;
    ++res.rank;
    // a new tight set through u,v: exactly 3 pebbles on {u,v} and a closed out-reach
    if (g.pf[U] + g.pf[V] == 3 && g.reach_closed(U, V, R)) g.merge(R, nop);
  }
  // Make the contracted tight sets maximal: a copy whose ends lie in a common tight set can
  // gather only 3 pebbles; its failed search is the minimal tight set through its ends. One
  // pass suffices: afterwards every copy inside a maximal component has both ends in one body,
  // and components are connected.
  for (size_t e = 0; e < E; ++e) {
    if (!accepted[e]) continue;
    int U = g.find(eu[e]), V = g.find(ev[e]);
    if (U == V) continue;
    if (g.gather(U, V, 4)) continue;
    if (g.reach_closed(U, V, R)) g.merge(R, nop);
  }
  res.redundant = ncopies - res.rank;
  res.dof = 3LL * N - res.rank;
  // connected pieces
  {
    std::vector<int> p(N);
    std::iota(p.begin(), p.end(), 0);
    auto f = [&](int v) { while (p[v] != v) { p[v] = p[p[v]]; v = p[v]; } return v; };
    int comps = N;
    for (size_t c = 0; c < M; ++c) {
      if (ncons[c] <= 0) continue;
      int a = f(ci[c]), b = f(cj[c]);
      if (a != b) { p[a] = b; --comps; }
    }
    res.n_conn = comps;
  }
  res.floppy_internal = res.dof - 3LL * res.n_conn;
  // clusters: bodies with >= 2 vertices, ids by increasing smallest member
  res.particle_label.assign(N, -1);
  {
    std::vector<int> id_of(N, -1);
    for (int v = 0; v < N; ++v) {
      int r = g.find(v);
      if (g.usize[r] < 2) continue;
      if (id_of[r] < 0) { id_of[r] = res.n_clusters++; res.cluster_size.push_back(0); }
      res.particle_label[v] = id_of[r];
      ++res.cluster_size[id_of[r]];
    }
  }
  res.contact_label.assign(M, -1);
  res.contact_accepted.assign(M, 0);
  for (size_t c = 0; c < M; ++c) {
    int a = res.particle_label[ci[c]];
    if (a >= 0 && a == res.particle_label[cj[c]] && ncons[c] > 0) res.contact_label[c] = a;
  }
  for (size_t e = 0; e < E; ++e) res.contact_accepted[ec[e]] += accepted[e];
  res.contact_overcon.assign(M, 0);
  if (overcon && res.redundant > 0) {
    // Phase 2: replay copies internal to clusters; contract every fundamental-circuit vertex set.
    Engine h(N, eu, ev);
    h.track = true;
    for (size_t e = 0; e < E; ++e) {
      int c = ec[e];
      if (res.contact_label[c] < 0) continue;
      int U = h.find(eu[e]), V = h.find(ev[e]);
      if (accepted[e]) {
        if (U == V || !h.gather(U, V, 4))
          throw std::logic_error("pebble game phase 2: basis copy became dependent");
        h.place((int)e, h.pf[U] > 0 ? eu[e] : ev[e]);
        continue;
      }
      res.contact_overcon[c] = 1;
      if (U == V) continue;  // circuit inside an already over-constrained region
      if (h.gather(U, V, 4)) throw std::logic_error("pebble game phase 2: redundant copy became independent");
      if (!h.reach_closed(U, V, R)) throw std::logic_error("pebble game phase 2: failed search not closed");
      h.merge(R, [&](int f) { res.contact_overcon[ec[f]] = 1; });
    }
  }
  for (size_t c = 0; c < M; ++c) res.n_overcon_contacts += res.contact_overcon[c];
  return res;
}

}  // namespace lfdem::analysis
