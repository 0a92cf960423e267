// Neighbour list vs brute force, Lees-Edwards wrapping / minimum image, Verlet skin
// (the list on the backend under test; the Box geometry, host code, once).
#include <Kokkos_Core.hpp>
#include <catch2/catch_test_macros.hpp>
#include <cmath>
#include <random>
#include <map>
#include <set>
#include <tuple>
#include <vector>

#include "kernels/neighbor_list.hpp"
#include "tests/test_backend.hpp"

using namespace lfdem;

namespace {

struct HostSys {
  int dim = 3;
  Box box;
  std::vector<double> pos, rad;
  int n() const { return (int)rad.size(); }
};

// Random bidisperse particles plus particles straddling every face, edge and corner.
HostSys make_system(int dim, double L, double shear_frac, int nrand, unsigned seed) {
  HostSys s;
  s.dim = dim;
  s.box.lx = L;
  s.box.lz = 0.8 * L;
  s.box.ly = dim == 3 ? 0.9 * L : 0.0;
  s.box.twod = dim == 2;
  s.box.shear_disp = shear_frac * s.box.lx;
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0, 1);
  auto add = [&](double x, double y, double z) {
    s.pos.push_back(x);
    s.pos.push_back(dim == 3 ? y : 0.0);
    s.pos.push_back(z);
    s.rad.push_back(u(g) < 0.5 ? 1.0 : 1.4);
  };
  for (int i = 0; i < nrand; ++i) add(u(g) * s.box.lx, u(g) * s.box.ly, u(g) * s.box.lz);
  const double e = 0.05;
  const double xs[3] = {e, 0.5 * s.box.lx, s.box.lx - e};
  const double ys[3] = {e, 0.5 * s.box.ly, s.box.ly - e};
  const double zs[3] = {e, 0.5 * s.box.lz, s.box.lz - e};
  for (int a = 0; a < 3; ++a)
    for (int b = 0; b < (dim == 3 ? 3 : 1); ++b)
      for (int c = 0; c < 3; ++c) {
        add(xs[a] + 0.3 * u(g), dim == 3 ? ys[b] : 0.0, zs[c]);
        add(xs[a] - 0.2 * u(g) + (a == 0 ? 0.2 : 0.0), dim == 3 ? ys[b] : 0.0,
            zs[c] + (c == 2 ? -0.3 : 0.3) * u(g));
      }
  // partners of boundary particles across the sheared boundary at the shifted x
  for (int k = 0; k < 6; ++k) {
    double x = u(g) * s.box.lx;
    add(x, u(g) * s.box.ly, s.box.lz - 0.3 * u(g) - 1e-3);
    double x2 = x + s.box.shear_disp + (u(g) - 0.5) * 2.0;
    x2 -= std::floor(x2 / s.box.lx) * s.box.lx;
    add(x2, u(g) * s.box.ly, 0.3 * u(g) + 1e-3);
  }
  return s;
}

template <class Exec>
Particles<typename Exec::memory_space> to_device(const HostSys& s) {
  using Mem = typename Exec::memory_space;
  return upload_particles<Mem>(s.n(), s.pos.data(), s.rad.data());
}

struct RefPair {
  int i, j;
  double r;
  int nx, ny, nz;
};

// O(N^2) reference: minimum-image distance below r_c + skin (+ pairs within 1e-9 of the
// threshold are reported as "borderline" and accepted either way).
void brute_force(const HostSys& s, double lmg, double skin, std::vector<RefPair>& sure,
                 std::set<std::pair<int, int>>& border) {
  for (int i = 0; i < s.n(); ++i)
    for (int j = i + 1; j < s.n(); ++j) {
      double dx = s.pos[3 * j] - s.pos[3 * i], dy = s.pos[3 * j + 1] - s.pos[3 * i + 1],
             dz = s.pos[3 * j + 2] - s.pos[3 * i + 2];
      int nx, ny, nz;
      s.box.min_image(dx, dy, dz, nx, ny, nz);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      const double rl = interaction_range(s.rad[i], s.rad[j], lmg) + skin;
      if (std::fabs(r - rl) < 1e-9) border.insert({i, j});
      else if (r < rl) sure.push_back({i, j, r, nx, ny, nz});
    }
}

template <class Exec, int DIM>
void check_against_bruteforce(const HostSys& s, double skin, int* cells_out = nullptr) {
  using Mem = typename Exec::memory_space;
  auto p = to_device<Exec>(s);
  NeighborList<Exec, DIM> nl(0.5, skin);
  PairTable<Mem> pt;
  nl.build(p, s.box, 0.0, pt);
  if (cells_out)
    for (int d = 0; d < 3; ++d) cells_out[d] = nl.cells(d);
  std::vector<RefPair> ref;
  std::set<std::pair<int, int>> border;
  brute_force(s, 0.5, skin, ref, border);

  auto p0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p0);
  auto p1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p1);
  auto dist = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.dist);
  auto img = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.image);
  auto nv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.nvec);
  auto xi = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.xi);
  auto off = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.full_offsets);
  auto fp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.full_pairs);
  REQUIRE((int)p0.extent(0) == pt.npairs);

  // sorted by (p0, p1), p0 < p1, no duplicates
  for (int k = 0; k < pt.npairs; ++k) {
    REQUIRE(p0(k) < p1(k));
    if (k > 0) REQUIRE(std::make_pair(p0(k - 1), p1(k - 1)) < std::make_pair(p0(k), p1(k)));
  }
  // the same set as brute force (up to borderline pairs), same geometry
  size_t kk = 0;
  int matched = 0;
  for (int k = 0; k < pt.npairs; ++k) {
    while (kk < ref.size() && std::make_pair(ref[kk].i, ref[kk].j) < std::make_pair(p0(k), p1(k))) {
      INFO("missing pair " << ref[kk].i << " " << ref[kk].j << " r " << ref[kk].r);
      CHECK(false);
      ++kk;
    }
    if (kk < ref.size() && ref[kk].i == p0(k) && ref[kk].j == p1(k)) {
      CHECK(std::fabs(dist(k) - ref[kk].r) < 1e-12 * (1 + ref[kk].r));
      CHECK(img(k, 0) == ref[kk].nx);
      CHECK(img(k, 1) == ref[kk].ny);
      CHECK(img(k, 2) == ref[kk].nz);
      const double a2 = s.rad[p0(k)] + s.rad[p1(k)];
      CHECK(std::fabs(xi(k) - (2 * ref[kk].r / a2 - 2)) < 1e-12);
      CHECK(std::fabs(nv(k, 0) * nv(k, 0) + nv(k, 1) * nv(k, 1) + nv(k, 2) * nv(k, 2) - 1) < 1e-12);
      if (DIM == 2) CHECK(nv(k, 1) == 0.0);
      ++kk;
      ++matched;
    } else {
      INFO("extra pair " << p0(k) << " " << p1(k));
      CHECK(border.count({p0(k), p1(k)}) == 1);
    }
  }
  for (; kk < ref.size(); ++kk) {
    INFO("missing pair " << ref[kk].i << " " << ref[kk].j);
    CHECK(false);
  }
  CHECK(matched == (int)ref.size());
  // some pairs cross the sheared boundary (the test exercises it)
  int crossing = 0;
  for (int k = 0; k < pt.npairs; ++k) crossing += img(k, 2) != 0;
  CHECK(crossing > 0);

  // full CSR: every pair exactly twice, in the rows of p0 and p1, rows ordered by the other index
  REQUIRE((int)off.extent(0) == s.n() + 1);
  REQUIRE(off(s.n()) == 2 * pt.npairs);
  std::vector<int> seen(pt.npairs, 0);
  for (int i = 0; i < s.n(); ++i) {
    int prev = -1;
    for (int e = off(i); e < off(i + 1); ++e) {
      const int k = fp(e);
      REQUIRE(k >= 0);
      REQUIRE(k < pt.npairs);
      REQUIRE((p0(k) == i || p1(k) == i));
      const int other = p0(k) == i ? p1(k) : p0(k);
      CHECK(other > prev);
      prev = other;
      ++seen[k];
    }
  }
  for (int k = 0; k < pt.npairs; ++k) REQUIRE(seen[k] == 2);
}

}  // namespace

BACKEND_TEST_CASE("neighbour list equals the brute-force list across the sheared boundary", "[geom]") {
  for (double shear : {0.0, 1.0 / 3.0, 0.5, 0.77}) {
    for (unsigned seed : {1u, 2u}) {
      INFO("shear_disp/lx " << shear << " seed " << seed);
      {
        HostSys s = make_system(2, 40.0, shear, 300, seed);
        int cells[3];
        check_against_bruteforce<Exec, 2>(s, 0.3, cells);
        CHECK(cells[0] >= 3);
        CHECK(cells[2] >= 3);
      }
      {
        HostSys s = make_system(3, 22.0, shear, 500, seed + 10);
        int cells[3];
        check_against_bruteforce<Exec, 3>(s, 0.3, cells);
        CHECK(cells[0] >= 3);
        CHECK(cells[1] >= 3);
        CHECK(cells[2] >= 3);
      }
    }
  }
}

BACKEND_TEST_CASE("neighbour list on small boxes (fewer than 3 cells) falls back correctly", "[geom]") {
  for (double shear : {0.0, 1.0 / 3.0, 0.5}) {
    INFO("shear_disp/lx " << shear);
    // 2D: 11 x 8.8 box -> < 3 cells in z (x un-binned too)
    HostSys s2 = make_system(2, 11.0, shear, 12, 5);
    int cells[3];
    check_against_bruteforce<Exec, 2>(s2, 0.3, cells);
    CHECK(cells[2] == 1);
    CHECK(cells[0] == 1);
    // 3D: x, y binned (>= 3 cells), z not: lx = 13, lz = 10.4
    HostSys s3 = make_system(3, 13.0, shear, 30, 6);
    s3.box.lz = 8.0;
    for (int i = 0; i < s3.n(); ++i) s3.pos[3 * i + 2] = std::fmod(s3.pos[3 * i + 2], 8.0);
    check_against_bruteforce<Exec, 3>(s3, 0.3, cells);
    CHECK(cells[2] == 1);
    // 3D with z binned but y not
    HostSys s4 = make_system(3, 26.0, shear, 150, 7);
    s4.box.ly = 7.0;
    for (int i = 0; i < s4.n(); ++i) s4.pos[3 * i + 1] = std::fmod(s4.pos[3 * i + 1], 7.0);
    check_against_bruteforce<Exec, 3>(s4, 0.3, cells);
    CHECK(cells[1] == 1);
    CHECK(cells[2] >= 3);
  }
}

TEST_CASE("interaction range follows docs/physics.md §3", "[geom]") {
  CHECK(interaction_range(1.0, 1.0, 0.5) == 2.5);
  CHECK(std::fabs(interaction_range(1.0, 1.4, 0.5) - 3.0) < 1e-15);
  CHECK(std::fabs(interaction_range(1.4, 1.0, 0.5) - 3.0) < 1e-15);
  // size ratio >= 2: a_i + a_j + gap * min(a)
  CHECK(std::fabs(interaction_range(1.0, 2.0, 0.5) - 3.5) < 1e-15);
  CHECK(std::fabs(interaction_range(3.0, 1.0, 0.5) - 4.5) < 1e-15);
  CHECK(pair_in_range(2.4999, 1.0, 1.0, 0.5));
  CHECK_FALSE(pair_in_range(2.5, 1.0, 1.0, 0.5));
}

TEST_CASE("Lees-Edwards wrap and minimum image give the right separations and image velocity",
          "[geom]") {
  Box b;
  b.lx = 20;
  b.lz = 16;
  b.ly = 0;
  b.twod = true;
  const double gdot = 0.7;
  for (double D : {0.0, 20.0 / 3.0, 10.0, 17.3}) {
    b.shear_disp = D;
    INFO("D_x " << D);
    // p0 near the top, p1 near the bottom whose image above the top is at x1 + D_x
    const double x0 = 3.0, z0 = 15.6, z1 = 0.5;
    double x1 = x0 - D + 0.8;  // so the image sits at x0 + 0.8
    x1 -= std::floor(x1 / b.lx) * b.lx;
    double dx = x1 - x0, dy = 0, dz = z1 - z0;
    int nx, ny, nz;
    b.min_image(dx, dy, dz, nx, ny, nz);
    CHECK(nz == 1);
    CHECK(std::fabs(dx - 0.8) < 1e-12);
    CHECK(std::fabs(dz - (z1 + b.lz - z0)) < 1e-12);
    // the image position is r1 + nx a_x + nz a_z
    CHECK(std::fabs(x1 + nx * b.lx + nz * D - x0 - dx) < 1e-12);
    // affine flow v = gdot z: the image moves with v1 + nz gdot lz, i.e. gdot * (its z)
    const double v0 = gdot * z0, v1 = gdot * z1;
    CHECK(std::fabs((v1 + nz * gdot * b.lz - v0) - gdot * dz) < 1e-12);
    // the reverse pair sees nz = -1 and the opposite separation
    double ex = x0 - x1, ey = 0, ez = z0 - z1;
    int mx, my, mz;
    b.min_image(ex, ey, ez, mx, my, mz);
    CHECK(mz == -1);
    CHECK(std::fabs(ex + dx) < 1e-12);
    CHECK(std::fabs(ez + dz) < 1e-12);
    // a particle leaving through the top re-enters at the bottom shifted by -D_x, and its
    // minimum-image separation to a fixed partner is unchanged by the wrap
    double px = 5.0, py = 0, pz = b.lz + 0.05;
    const double qx = 5.5, qz = b.lz - 0.4;
    const double d1x = px - qx, d1z = pz - qz;
    int cross = b.wrap(px, py, pz);
    CHECK(cross == 1);
    CHECK(std::fabs(pz - 0.05) < 1e-12);
    double d2x = px - qx, d2y = 0, d2z = pz - qz;
    b.min_image(d2x, d2y, d2z, nx, ny, nz);
    CHECK(std::fabs(d2x - d1x) < 1e-12);
    CHECK(std::fabs(d2z - d1z) < 1e-12);
  }
}

namespace {
template <class Exec, int DIM>
void run_skin_test() {
  using Mem = typename Exec::memory_space;
  const int dim = DIM;
  HostSys s = make_system(dim, dim == 2 ? 40.0 : 22.0, 0.3, dim == 2 ? 300 : 500, 11);
  auto p = to_device<Exec>(s);
  auto hp = Kokkos::create_mirror_view(p.pos);
  PairTable<Mem> pt;
  NeighborList<Exec, DIM> nl(0.5, 0.3);
  std::mt19937_64 g(3);
  std::normal_distribution<double> nd(0.0, 1.0);
  double strain = 0.0;
  const double dgam = 0.004, step = 0.01;
  int rebuilt = 0;
  const int steps = 120;
  for (int t = 0; t < steps; ++t) {
    if (t > 0) {
      // affine shear + random non-affine moves, LE bookkeeping, wrap
      s.box.advance_shear(dgam);
      strain += dgam;
      for (int i = 0; i < s.n(); ++i) {
        s.pos[3 * i] += dgam * s.pos[3 * i + 2] + step * nd(g);
        if (dim == 3) s.pos[3 * i + 1] += step * nd(g);
        s.pos[3 * i + 2] += step * nd(g);
        s.box.wrap(s.pos[3 * i], s.pos[3 * i + 1], s.pos[3 * i + 2]);
      }
      for (int i = 0; i < s.n(); ++i)
        for (int c = 0; c < 3; ++c) hp(i, c) = s.pos[3 * i + c];
      Kokkos::deep_copy(p.pos, hp);
    }
    const bool rb = nl.update(p, s.box, strain, pt);
    rebuilt += rb;
    if (!rb) update_pair_geometry<Exec, DIM>(p, s.box, pt);
    // every pair with r < r_c (brute force) is listed, with the current geometry
    std::vector<RefPair> ref;
    std::set<std::pair<int, int>> border;
    brute_force(s, 0.5, 0.0, ref, border);
    auto p0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p0);
    auto p1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p1);
    auto dist = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.dist);
    std::map<std::pair<int, int>, double> listed;
    for (int k = 0; k < pt.npairs; ++k) listed[{p0(k), p1(k)}] = dist(k);
    int missing = 0, wrong = 0;
    for (auto& r : ref) {
      auto it = listed.find({r.i, r.j});
      if (it == listed.end()) ++missing;
      else if (std::fabs(it->second - r.r) > 1e-12 * (1 + r.r)) ++wrong;
    }
    INFO("step " << t);
    REQUIRE(missing == 0);
    REQUIRE(wrong == 0);
  }
  INFO("dim " << dim << " rebuilds " << rebuilt);
  CHECK(nl.rebuild_count() == rebuilt);
  CHECK(rebuilt > 1);          // the criterion fires
  CHECK(rebuilt < steps / 2);  // ... but not every step
}
}  // namespace

BACKEND_TEST_CASE("Verlet skin: the list always holds every interacting pair; rebuilds are counted",
                  "[geom]") {
  run_skin_test<Exec, 2>();
  run_skin_test<Exec, 3>();
}
