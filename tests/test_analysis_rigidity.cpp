// Rigidity (pebble game) and k-neighbour analyses: every shared case file, plus randomized
// cross-checks against an independent brute-force (3,3) rank oracle.
#include <catch2/catch_test_macros.hpp>
#include <catch2/matchers/catch_matchers_string.hpp>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <numeric>
#include <random>
#include <string>
#include <vector>

#include "analysis/case_format.hpp"
#include "analysis/cli.hpp"
#include "analysis/lattice.hpp"
#include "analysis/network.hpp"
#include "analysis/pebble_game.hpp"
#include "tests/test_paths.hpp"

using namespace lfdem::analysis;
namespace fs = std::filesystem;

namespace {
std::string cases_dir() { return lfdem_test::shared_dir() + "/cases/rigidity"; }

// Independent reference: plain (3,3) pebble game without components or contraction;
// returns the rank of the edge-copy multiset.
long long plain_rank(int N, const std::vector<std::pair<int, int>>& E) {
  std::vector<int> pf(N, 3);
  std::vector<std::vector<int>> out(N);  // out-edges: indices into E
  std::vector<int> tail(E.size(), -1);
  auto other = [&](int e, int v) { return E[e].first == v ? E[e].second : E[e].first; };
  auto search = [&](int x, int y) {
    std::vector<int> pred(N, -2);
    pred[x] = -1;
    pred[y] = -1;
    std::vector<int> st{x};
    while (!st.empty()) {
      int b = st.back();
      st.pop_back();
      for (int e : out[b]) {
        int h = other(e, b);
        if (pred[h] != -2) continue;
        pred[h] = e;
        if (pf[h] > 0) {
          --pf[h];
          int cur = h;
          while (cur != x) {
            int pe = pred[cur];
            int from = other(pe, cur);
            out[from].erase(std::find(out[from].begin(), out[from].end(), pe));
            out[cur].push_back(pe);
            tail[pe] = cur;
            cur = from;
          }
          ++pf[x];
          return true;
        }
        st.push_back(h);
      }
    }
    return false;
  };
  long long rank = 0;
  for (size_t e = 0; e < E.size(); ++e) {
    int u = E[e].first, v = E[e].second;
    while (pf[u] + pf[v] < 4) {
      bool got = (pf[u] < 3 && search(u, v)) || (pf[v] < 3 && search(v, u));
      if (!got) break;
    }
    if (pf[u] + pf[v] < 4) continue;
    int t = pf[u] > 0 ? u : v;
    --pf[t];
    out[t].push_back((int)e);
    tail[e] = t;
    ++rank;
  }
  return rank;
}

std::vector<std::pair<int, int>> copies(const std::vector<int>& ci, const std::vector<int>& cj,
                                        const std::vector<int>& nc, int skip = -1) {
  std::vector<std::pair<int, int>> E;
  for (size_t m = 0; m < ci.size(); ++m)
    if ((int)m != skip)
      for (int k = 0; k < nc[m]; ++k) E.emplace_back(ci[m], cj[m]);
    else
      for (int k = 1; k < nc[m]; ++k) E.emplace_back(ci[m], cj[m]);  // drop ONE copy of contact `skip`
  return E;
}
}  // namespace

TEST_CASE("every shared rigidity case matches its expected values", "[analysis]") {
  const std::string dir = cases_dir();
  REQUIRE(fs::is_directory(dir));
  int n = 0, with_wrap = 0;
  std::vector<fs::path> files;
  for (const auto& e : fs::directory_iterator(dir))
    if (e.path().extension() == ".txt") files.push_back(e.path());
  std::sort(files.begin(), files.end());
  for (const auto& p : files) {
    INFO("case " << p.filename().string());
    RigidityCase c = read_rigidity_case(p.string());
    REQUIRE(!c.exp.empty());
    RigidityReport r = rigidity_report(c.net);
    auto bad = compare_with_expected(c, r);
    for (const auto& b : bad) UNSCOPED_INFO(b);
    CHECK(bad.empty());
    ++n;
    with_wrap += c.net.has_geometry;
    // the CLI path gives the same verdict
    std::string a0 = "rigidity", a1 = p.string(), a2 = "--check";
    char* argv[] = {a0.data(), a1.data(), a2.data()};
    std::ostringstream cap;
    auto* old = std::cout.rdbuf(cap.rdbuf());
    int rc = rigidity_main(3, argv);
    std::cout.rdbuf(old);
    CHECK(rc == 0);
    CHECK(cap.str().rfind("EXP rank ", 0) == 0);
  }
  CHECK(n >= 50);
  CHECK(with_wrap >= 15);
}

TEST_CASE("case comparison is a real check (partitions, lattices, values)", "[analysis]") {
  const std::string text =
      "N 5\nM 6\nC 0 1 2\nC 1 2 2\nC 0 2 2\nC 2 3 2\nC 3 4 2\nC 2 4 1\n"
      "EXP rank 11\nEXP particle_label 7 7 7 -1 -1\n";
  RigidityCase c = parse_rigidity_case(text);
  RigidityReport r = rigidity_report(c.net);
  // relabelled partition is accepted
  CHECK(compare_with_expected(c, r).empty());
  // a wrong partition and a wrong number are rejected
  c.exp[1].second = {"0", "0", "1", "-1", "-1"};
  CHECK(compare_with_expected(c, r).size() == 1);
  c.exp[0].second = {"12"};
  CHECK(compare_with_expected(c, r).size() == 2);
  // windings compare as lattices
  CHECK(same_lattice({{2, 0, 0}, {0, 2, 0}, {1, 1, 0}}, {{1, 1, 0}, {0, 2, 0}}, 2));
  CHECK(!same_lattice({{1, 0, 0}, {0, 2, 0}}, {{1, 0, 0}, {0, 1, 0}}, 2));
  auto h = hermite_normal_form({{2, 0, 0}, {0, 2, 0}, {1, 1, 0}}, 2);
  REQUIRE(h.size() == 2);
  CHECK(h[0] == IVec{1, 1, 0});
  CHECK(h[1] == IVec{0, 2, 0});
  auto h1 = hermite_normal_form({{-3, 6, 0}, {2, -4, 0}}, 2);
  REQUIRE(h1.size() == 1);
  CHECK(h1[0] == IVec{1, -2, 0});
}

TEST_CASE("malformed network files give clear errors", "[analysis]") {
  CHECK_THROWS_WITH(parse_rigidity_case("N 2\nC 0 5 2\n", "x.txt"), Catch::Matchers::ContainsSubstring("x.txt:2: contact particle index out of range"));
  CHECK_THROWS(parse_rigidity_case("C 0 1 2\n", "y.txt"));
  CHECK_THROWS(parse_rigidity_case("N 2\nM 2\nC 0 1 2\n", "z.txt"));
  CHECK_THROWS(parse_rigidity_case("N 2\nC 0 1 3\n", "w.txt"));
  CHECK_THROWS(read_rigidity_case("/nonexistent/file.txt"));
  std::string a0 = "rigidity", a1 = "/nonexistent/file.txt";
  char* argv[] = {a0.data(), a1.data()};
  CHECK(rigidity_main(2, argv) != 0);
}

TEST_CASE("JSON output of lfdem rigidity has the EXP keys and knb per k", "[analysis]") {
  RigidityCase c = read_rigidity_case(cases_dir() + "/perc_strip_wrap_x.txt");
  std::string js = report_json(rigidity_report(c.net));
  CHECK(js.find("{\"rank\":57,") == 0);
  CHECK(js.find("\"particle_label\":[0,0,0") != std::string::npos);
  CHECK(js.find("\"cluster_wrap_rank\":[1]") != std::string::npos);
  CHECK(js.find("\"knb\":{\"2\":{\"n_kparticles\":20,") != std::string::npos);
  CHECK(js.find("\"percolating\":1") != std::string::npos);
  CHECK(js.find("\"winding\":[{\"cluster\":0,\"basis\":[[1,0]]}]") != std::string::npos);
  CHECK(std::count(js.begin(), js.end(), '{') == std::count(js.begin(), js.end(), '}'));
}

TEST_CASE("pebble game agrees with a brute-force (3,3) oracle on random networks", "[analysis]") {
  std::mt19937 rng(12345);
  int with_clusters = 0, with_overcon = 0, with_floppy = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int N = 6 + trial % 14;
    std::vector<int> ci, cj, nc;
    std::uniform_int_distribution<int> pick(0, N - 1);
    std::uniform_real_distribution<double> U(0, 1);
    const double p = 0.25 + 0.5 * U(rng);
    for (int i = 0; i < N; ++i)
      for (int j = i + 1; j < N; ++j)
        if (U(rng) < p * 4.0 / N * 1.5) { ci.push_back(i); cj.push_back(j); nc.push_back(U(rng) < 0.2 ? 1 : 2); }
    std::vector<int> order(ci.size());
    std::iota(order.begin(), order.end(), 0);
    std::shuffle(order.begin(), order.end(), rng);
    std::vector<int> a, b, t;
    for (int o : order) { a.push_back(ci[o]); b.push_back(cj[o]); t.push_back(nc[o]); }
    PebbleResult r = pebble_game_33(N, a, b, t, true);
    const long long rank = plain_rank(N, copies(a, b, t));
    INFO("trial " << trial << " N " << N << " M " << a.size());
    REQUIRE(r.rank == rank);
    // rigid relation: u ~ v iff one extra (u,v) copy is dependent
    for (int u = 0; u < N; ++u)
      for (int v = u + 1; v < N; ++v) {
        auto E = copies(a, b, t);
        E.emplace_back(u, v);
        bool rigid = plain_rank(N, E) == rank;
        bool ours = r.particle_label[u] >= 0 && r.particle_label[u] == r.particle_label[v];
        REQUIRE(rigid == ours);
      }
    // over-constrained: a contact is in a circuit iff deleting one of its copies keeps the rank
    // (parallel copies are interchangeable)
    for (size_t m = 0; m < a.size(); ++m) {
      long long r2 = plain_rank(N, copies(a, b, t, (int)m));
      REQUIRE((bool)r.contact_overcon[m] == (r2 == rank));
    }
    with_clusters += r.n_clusters > 0;
    with_overcon += r.n_overcon_contacts > 0;
    with_floppy += r.floppy_internal > 0;
    // order independence of the results
    PebbleResult rr = pebble_game_33(N, ci, cj, nc, true);
    CHECK(rr.rank == r.rank);
    CHECK(rr.n_clusters == r.n_clusters);
  }
  // the random ensemble exercises every regime
  CHECK(with_clusters >= 10);
  CHECK(with_overcon >= 10);
  CHECK(with_floppy >= 10);
}

TEST_CASE("pebble game hand cases", "[analysis]") {
  // non-sliding triangle: rigid; non-sliding pair: floppy (4 dof); sliding triangle: floppy
  auto tri = pebble_game_33(3, {0, 1, 0}, {1, 2, 2}, {2, 2, 2});
  CHECK(tri.rank == 6);
  CHECK(tri.n_clusters == 1);
  CHECK(tri.dof == 3);
  auto pair = pebble_game_33(2, {0}, {1}, {2});
  CHECK(pair.n_clusters == 0);
  CHECK(pair.dof == 4);
  auto slid = pebble_game_33(3, {0, 1, 0}, {1, 2, 2}, {1, 2, 2});
  CHECK(slid.n_clusters == 0);
  CHECK(slid.floppy_internal == 1);
  // K4 of non-sliding contacts: 12 copies on 4 nodes, rank 9, everything over-constrained
  auto k4 = pebble_game_33(4, {0, 0, 0, 1, 1, 2}, {1, 2, 3, 2, 3, 3}, {2, 2, 2, 2, 2, 2});
  CHECK(k4.rank == 9);
  CHECK(k4.redundant == 3);
  CHECK(k4.n_overcon_contacts == 6);
  // frictionless contacts (0 constraints) are ignored
  auto f0 = pebble_game_33(3, {0, 1, 0}, {1, 2, 2}, {0, 0, 0});
  CHECK(f0.rank == 0);
  CHECK(f0.n_conn == 3);
  CHECK_THROWS(pebble_game_33(2, {0}, {0}, {2}));
}

TEST_CASE("k-neighbour percolation uses winding, not extent, with stored LE images", "[analysis]") {
  // chain of 10 disks along x closing through the periodic x boundary; k>=2 cluster wraps
  Network net;
  net.N = 10;
  net.lattice = Lattice::box2d(20, 14, 3.0);
  net.has_geometry = true;
  for (int i = 0; i < 10; ++i) {
    net.pos.push_back(1 + 2 * i);
    net.pos.push_back(7);
    net.radius.push_back(1);
  }
  for (int i = 0; i < 10; ++i) {
    net.ci.push_back(i);
    net.cj.push_back((i + 1) % 10);
    net.ncons.push_back(2);
    net.shift.push_back(i == 9 ? 1 : 0);  // d = r_0 - r_9 + a1 = (2, 0)
    net.shift.push_back(0);
  }
  auto k2 = k_neighbour_clusters(net, 2);
  REQUIRE(k2.n_kclusters == 1);
  CHECK(k2.percolating);
  CHECK(k2.percolating_dir[0]);
  CHECK(!k2.percolating_dir[1]);
  REQUIRE(k2.winding[0].basis.size() == 1);
  CHECK(k2.winding[0].basis[0] == IVec{1, 0, 0});
  // open the ring: no winding although the extent is 18 of 20
  net.ncons[9] = 0;
  auto k2b = k_neighbour_clusters(net, 1);
  CHECK(!k2b.percolating);
  // a loop through the sheared boundary: winding along a2 only
  Network v;
  v.N = 4;
  v.lattice = Lattice::box2d(10, 8, 3.0);
  v.has_geometry = true;
  v.pos = {1, 1, 1, 3, 1, 5, 1, 7};
  v.radius = {1, 1, 1, 1};
  v.ci = {0, 1, 2, 3};
  v.cj = {1, 2, 3, 0};
  v.ncons = {2, 2, 2, 2};
  // contact 3 -> 0 across the top: image of 0 above is r_0 + a2 = (1 + 3, 9): shift (0, 1)
  v.shift = {0, 0, 0, 0, 0, 0, 0, 1};
  auto kv = k_neighbour_clusters(v, 2);
  CHECK(kv.percolating);
  CHECK(!kv.percolating_dir[0]);
  CHECK(kv.percolating_dir[1]);
}
