#pragma once
// Neighbour list (Verlet list over a Lees-Edwards-aware cell list) and per-step pair geometry.
//
// PUBLIC API (stable):
//   double interaction_range(a0, a1, lub_max_gap)            r_c of a pair (kernels/pair_range.hpp)
//   bool   pair_in_range(dist, a0, a1, lub_max_gap)          dist < r_c: the pair interacts
//   NeighborList<Exec, DIM> nl(lub_max_gap, skin = 0.3);
//     nl.build(particles, box, strain, pt)                   unconditional rebuild
//     nl.needs_rebuild(particles, box, strain) -> bool       Verlet skin criterion (see below)
//     nl.update(particles, box, strain, pt) -> bool          rebuild iff needed; true if rebuilt
//     nl.rebuild_count(), nl.skin(), nl.max_range(), nl.cells(d), nl.all_pairs()
//   update_pair_geometry<Exec, DIM>(particles, box, pt)      nvec, dist, xi, image of every listed pair
//
// The PairTable (kernels/types.hpp) holds the half list p0 < p1 of every pair whose minimum-image
// distance (Box::min_image) is < r_c(pair) + skin, sorted by (p0, p1), with views of extent exactly
// pt.npairs; and the full CSR (full_offsets[N+1], full_pairs[2*npairs]): row i lists the pair
// indices of i's pairs, ordered by the other particle's index, for deterministic gathers without
// atomics. Both are kept: the half list is what per-pair terms loop over (each pair once) and what
// contact history is aligned with; the full CSR is the transpose needed for per-particle sums.
// Because of the skin, listed pairs may be out of range: every term must test pair_in_range()
// (or xi) itself. build() always allocates FRESH views, so a shallow copy of the PairTable taken
// before build() still describes the old list (needed by reattach_contact_history, contact.hpp).
// build() ends with update_pair_geometry(), so the geometry is valid right after a rebuild.
//
// Cell list: cell edge >= r_c,max + skin with r_c,max = (2 + lub_max_gap) * a_max (an upper bound
// of every pair's r_c). For each particle the searched cells are those covering
// [q - r_s, q + r_s] in every direction (q the wrapped coordinate, r_s = r_c,max + skin); a layer
// reached through the sheared z boundary (image m = -1 below / +1 above) is searched over the
// x-cells covering [x - m*D_x - r_s, x - m*D_x + r_s]. A direction with fewer than 3 cells is not
// binned (one cell: all particles); fewer than 3 cells in z also un-bins x (the LE shift then makes
// x-cells ambiguous). The list is exactly {(i,j): |min_image(r_j - r_i)| < r_c(ij) + skin} for any
// box; physical correctness of one-image-per-pair needs every box length >= 2 r_c,max.
//
// Skin criterion (rebuild when any pair not listed could have come within r_c):
//   2 * max_i |d_i^na| + dgamma * (r_c,max + skin + 2 * max_i |d_i^na|) > skin,
// with d_i the displacement since the build (minimum image, so LE crossings are undone),
// d_i^na = d_i - dgamma * z_i,mid x_hat its non-affine part (z_i,mid = z at build + dz/2) and
// dgamma = strain - strain at build. Derivation: a pair at distance d >= r_c + skin at the build
// moves apart affinely by at most dgamma*d, non-affinely by at most 2 max|d^na|.
//
// Positions must be in the primary cell in z (z in [0, lz), as Box::wrap leaves them; x and y
// may be off by whole box lengths): Box::min_image shifts z by at most one image. The Box must
// be the one the positions live in (its D_x).
#include <cstdio>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "kernels/pair_range.hpp"
#include "kernels/row_reduce.hpp"
#include "kernels/types.hpp"
#include "kernels/instantiate.hpp"

namespace lfdem {


namespace nl_detail {
KOKKOS_INLINE_FUNCTION int floor_div(double q, double w) { return (int)kx::floor(q / w); }
KOKKOS_INLINE_FUNCTION int pmod(int a, int n) {
  int r = a % n;
  return r < 0 ? r + n : r;
}
}  // namespace nl_detail

// Geometry of every listed pair for the current positions: nvec (p0 -> p1, minimum image),
// dist, xi = 2 dist/(a0+a1) - 2, image (nx, ny, nz) of p1 (Box::min_image).
template <class Exec, int DIM>
void update_pair_geometry(const Particles<typename Exec::memory_space>& p, const Box& box,
                          const PairTable<typename Exec::memory_space>& pt) {
  static_assert(DIM == 2 || DIM == 3, "DIM must be 2 or 3");
  if (pt.npairs == 0) return;
  auto p0 = pt.p0;
  auto p1 = pt.p1;
  auto nvec = pt.nvec;
  auto dist = pt.dist;
  auto xi = pt.xi;
  auto image = pt.image;
  auto pos = p.pos;
  auto rad = p.radius;
  Box b = box;
  b.twod = DIM == 2;  // y is never wrapped in 2D
  for_rows<Exec>(
      "lfdem::update_pair_geometry", pt.npairs,
      KOKKOS_LAMBDA(const int k) {
        const int i = p0(k), j = p1(k);
        double dx = pos(j, 0) - pos(i, 0);
        double dy = DIM == 3 ? pos(j, 1) - pos(i, 1) : 0.0;
        double dz = pos(j, 2) - pos(i, 2);
        int nx, ny, nz;
        b.min_image(dx, dy, dz, nx, ny, nz);
        const double r = kx::sqrt(dx * dx + dy * dy + dz * dz);
        const double inv = r > 0 ? 1.0 / r : 0.0;
        nvec(k, 0) = dx * inv;
        nvec(k, 1) = dy * inv;
        nvec(k, 2) = dz * inv;
        dist(k) = r;
        xi(k) = 2.0 * r / (rad(i) + rad(j)) - 2.0;
        image(k, 0) = nx;
        image(k, 1) = ny;
        image(k, 2) = nz;
      });
}

template <class Exec, int DIM>
class NeighborList {
 public:
  static_assert(DIM == 2 || DIM == 3, "DIM must be 2 or 3");
  using exec_space = Exec;
  using Mem = typename Exec::memory_space;

  NeighborList() = default;
  explicit NeighborList(double lub_max_gap, double skin = 0.3)
      : lub_max_gap_(lub_max_gap), skin_(skin) {}

  int rebuild_count() const { return rebuilds_; }
  double skin() const { return skin_; }
  double lub_max_gap() const { return lub_max_gap_; }
  double max_range() const { return rc_max_; }  // r_c,max of the last build
  int cells(int d) const { return nc_[d]; }     // cells per direction (x, y, z) of the last build
  bool all_pairs() const { return nc_[0] * nc_[1] * nc_[2] == 1; }
  bool built() const { return rebuilds_ > 0; }

  // Rebuild if the skin criterion says so (or never built). Returns true when rebuilt.
  bool update(const Particles<Mem>& p, const Box& box, double strain, PairTable<Mem>& pt) {
    if (!built() || p.n != n_ || needs_rebuild(p, box, strain)) {
      build(p, box, strain, pt);
      return true;
    }
    return false;
  }

  // Largest |non-affine displacement| since the last build (one reduction).
  double max_nonaffine_displacement(const Particles<Mem>& p, const Box& box, double strain) const {
    if (!built() || p.n == 0) return 0.0;
    auto pos = p.pos;
    auto ref = pos_build_;
    Box b = box;
    b.twod = DIM == 2;  // y is never wrapped in 2D
    const double dg = strain - strain_build_;
    double m2 = 0;
    fold_rows<Exec>(
        "lfdem::nl_max_disp", p.n,
        KOKKOS_LAMBDA(const int i, double& acc) {
          double dx = pos(i, 0) - ref(i, 0);
          double dy = DIM == 3 ? pos(i, 1) - ref(i, 1) : 0.0;
          double dz = pos(i, 2) - ref(i, 2);
          int nx, ny, nz;
          b.min_image(dx, dy, dz, nx, ny, nz);
          dx -= dg * (ref(i, 2) + 0.5 * dz);
          const double d2 = dx * dx + dy * dy + dz * dz;
          if (d2 > acc) acc = d2;
        },
        fold_max(m2));
    return kx::sqrt(m2);
  }

  bool needs_rebuild(const Particles<Mem>& p, const Box& box, double strain) const {
    if (!built() || p.n != n_) return true;
    const double d = max_nonaffine_displacement(p, box, strain);
    const double dg = kx::fabs(strain - strain_build_);
    return 2.0 * d + dg * (rc_max_ + skin_ + 2.0 * d) > skin_;
  }

  // Unconditional rebuild: cell binning, count -> scan -> fill, sorted rows, half + full CSR,
  // then update_pair_geometry. pt receives freshly allocated views.
  void build(const Particles<Mem>& p, const Box& box, double strain, PairTable<Mem>& pt) {
    const int n = p.n;
    n_ = n;
    ++rebuilds_;
    strain_build_ = strain;
    // r_c,max from the largest radius
    auto rad = p.radius;
    double amax = 0;
    if (n > 0)
      Kokkos::parallel_reduce(
          "lfdem::nl_amax", Kokkos::RangePolicy<Exec>(0, n),
          KOKKOS_LAMBDA(const int i, double& acc) {
            if (rad(i) > acc) acc = rad(i);
          },
          Kokkos::Max<double>(amax));
    rc_max_ = (2.0 + lub_max_gap_) * amax;
    // Search radius, widened by 1e-9 relative so that rounding in the cell arithmetic can never
    // make the search asymmetric; cells are >= (1 + 1e-6) rs wide, so [q - rs, q + rs] still
    // spans at most 3 cells.
    const double rs = (rc_max_ + skin_) * (1.0 + 1e-9);
    // cells per direction
    const double L[3] = {box.lx, DIM == 3 ? box.ly : 0.0, box.lz};
    if (!(rs < 1e300) || !(L[0] > 0 && L[0] < 1e300) || !(L[2] > 0 && L[2] < 1e300) ||
        (DIM == 3 && !(L[1] > 0 && L[1] < 1e300)))
      throw std::invalid_argument("NeighborList::build: box lengths (" + std::to_string(L[0]) + ", " +
                                  std::to_string(L[1]) + ", " + std::to_string(L[2]) +
                                  ") and the search radius must be finite and > 0");
    for (int d = 0; d < 3; ++d) {
      const double q = (L[d] > 0 && rs > 0) ? std::floor(L[d] / (rs * (1.0 + 1e-6))) : 1.0;
      int c = !(q >= 3) ? 1 : q > 1024 ? 1024 : (int)q;  // clamp in double: no int overflow
      nc_[d] = c;
    }
    if (DIM == 2) nc_[1] = 1;
    if (nc_[2] == 1) nc_[0] = 1;  // LE shift makes x-cells ambiguous with one z layer
    {  // bound the total cell count (memory) for dilute boxes; the list does not depend on it
      const long long limit = (long long)(n > (1 << 19) ? 8 * (long long)n : (1LL << 22));
      long long total = (long long)nc_[0] * nc_[1] * nc_[2];
      while (total > limit) {
        for (int d = 0; d < 3; ++d)
          if (nc_[d] > 3) nc_[d] = nc_[d] / 2 < 3 ? 3 : nc_[d] / 2;
        total = (long long)nc_[0] * nc_[1] * nc_[2];
      }
    }
    const int ncx = nc_[0], ncy = nc_[1], ncz = nc_[2];
    const int ncell = ncx * ncy * ncz;
    const double wx = box.lx / ncx, wy = DIM == 3 ? box.ly / ncy : 1.0, wz = box.lz / ncz;
    Box b = box;
    b.twod = DIM == 2;  // y is never wrapped in 2D
    auto pos = p.pos;

    // snapshot of positions for the skin criterion
    pos_build_ = Vec3View<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::nl_pos_build"), n);
    Kokkos::deep_copy(pos_build_, pos);

    // --- binning (counting sort; each cell then sorted by particle index: deterministic) ---
    IView1D<Mem> cell_of(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::nl_cell_of"), n);
    IView1D<Mem> cell_count("lfdem::nl_cell_count", ncell);
    Kokkos::parallel_for(
        "lfdem::nl_bin", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int i) {
          double x = pos(i, 0), y = DIM == 3 ? pos(i, 1) : 0.0, z = pos(i, 2);
          b.wrap(x, y, z);
          int cx = ncx > 1 ? nl_detail::floor_div(x, wx) : 0;
          int cy = ncy > 1 ? nl_detail::floor_div(y, wy) : 0;
          int cz = ncz > 1 ? nl_detail::floor_div(z, wz) : 0;
          cx = cx < 0 ? 0 : (cx >= ncx ? ncx - 1 : cx);
          cy = cy < 0 ? 0 : (cy >= ncy ? ncy - 1 : cy);
          cz = cz < 0 ? 0 : (cz >= ncz ? ncz - 1 : cz);
          const int c = (cz * ncy + cy) * ncx + cx;
          cell_of(i) = c;
          Kokkos::atomic_add(&cell_count(c), 1);
        });
    IView1D<Mem> cell_start("lfdem::nl_cell_start", ncell + 1);
    Kokkos::parallel_scan(
        "lfdem::nl_cell_scan", Kokkos::RangePolicy<Exec>(0, ncell),
        KOKKOS_LAMBDA(const int c, int& upd, const bool fin) {
          upd += cell_count(c);
          if (fin) cell_start(c + 1) = upd;
        });
    IView1D<Mem> cell_fill("lfdem::nl_cell_fill", ncell);
    IView1D<Mem> cell_parts(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::nl_cell_parts"), n);
    Kokkos::parallel_for(
        "lfdem::nl_cell_fill", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int i) {
          const int c = cell_of(i);
          const int slot = Kokkos::atomic_fetch_add(&cell_fill(c), 1);
          cell_parts(cell_start(c) + slot) = i;
        });
    Kokkos::parallel_for(
        "lfdem::nl_cell_sort", Kokkos::RangePolicy<Exec>(0, ncell), KOKKOS_LAMBDA(const int c) {
          const int s = cell_start(c), e = cell_start(c + 1);
          for (int a = s + 1; a < e; ++a) {
            const int v = cell_parts(a);
            int q = a - 1;
            while (q >= s && cell_parts(q) > v) {
              cell_parts(q + 1) = cell_parts(q);
              --q;
            }
            cell_parts(q + 1) = v;
          }
        });

    // positions and radii in cell order: the candidate loop below reads them contiguously
    Vec3View<Mem> cpos(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::nl_cpos"), n);
    View1D<Mem> crad(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::nl_crad"), n);
    Kokkos::parallel_for(
        "lfdem::nl_cell_copy", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int s) {
          const int i = cell_parts(s);
          cpos(s, 0) = pos(i, 0);
          cpos(s, 1) = DIM == 3 ? pos(i, 1) : 0.0;
          cpos(s, 2) = pos(i, 2);
          crad(s) = rad(i);
        });

    // --- count (full and half), scan, fill ---
    const double lmg = lub_max_gap_, skin = skin_;
    const double rs2 = rs * rs;
    IView1D<Mem> cnt_full("lfdem::nl_cnt_full", n), cnt_half("lfdem::nl_cnt_half", n);
    IView1D<Mem> nbr;  // full rows: neighbour indices, filled in the second pass
    IView1D<Mem> full_off("lfdem::pt_full_offsets", n + 1);
    IView1D<Mem> half_off("lfdem::nl_half_offsets", n + 1);
    for (int pass = 0; pass < 2; ++pass) {
      const bool fill = pass == 1;
      auto nb = nbr;
      Kokkos::parallel_for(
          fill ? "lfdem::nl_fill" : "lfdem::nl_count", Kokkos::RangePolicy<Exec>(0, n),
          KOKKOS_LAMBDA(const int si) {
            // particles in cell order (spatially coherent)
            const int i = cell_parts(si);
            const double pix = cpos(si, 0), piy = cpos(si, 1), piz = cpos(si, 2);
            const double ai = crad(si);
            double x = pix, y = piy, z = piz;
            b.wrap(x, y, z);
            int nfull = 0, nhalf = 0;
            const int row = fill ? full_off(i) : 0;
            int zlo = 0, zhi = 0;
            if (ncz > 1) {
              zlo = nl_detail::floor_div(z - rs, wz);
              zhi = nl_detail::floor_div(z + rs, wz);
            }
            for (int lz = zlo; lz <= zhi; ++lz) {
              const int m = lz < 0 ? -1 : (lz >= ncz ? 1 : 0);
              const int cz = lz - m * ncz;
              const double xs = x - m * b.shear_disp;
              int xlo = 0, xhi = 0;
              if (ncx > 1) {
                xlo = nl_detail::floor_div(xs - rs, wx);
                xhi = nl_detail::floor_div(xs + rs, wx);
              }
              int ylo = 0, yhi = 0;
              if (ncy > 1) {
                ylo = nl_detail::floor_div(y - rs, wy);
                yhi = nl_detail::floor_div(y + rs, wy);
              }
              for (int ly = ylo; ly <= yhi; ++ly) {
                const int cy = ncy > 1 ? nl_detail::pmod(ly, ncy) : 0;
                for (int lx = xlo; lx <= xhi; ++lx) {
                  const int cx = ncx > 1 ? nl_detail::pmod(lx, ncx) : 0;
                  const int c = (cz * ncy + cy) * ncx + cx;
                  const int s_end = cell_start(c + 1);
                  for (int s = cell_start(c); s < s_end; ++s) {
                    const int j = cell_parts(s);
                    if (j == i) continue;
                    // canonical orientation (lower index first): symmetric to the bit
                    double dx, dy, dz;
                    if (i < j) {
                      dx = cpos(s, 0) - pix;
                      dy = DIM == 3 ? cpos(s, 1) - piy : 0.0;
                      dz = cpos(s, 2) - piz;
                    } else {
                      dx = pix - cpos(s, 0);
                      dy = DIM == 3 ? piy - cpos(s, 1) : 0.0;
                      dz = piz - cpos(s, 2);
                    }
                    int nx, ny, nz;
                    b.min_image(dx, dy, dz, nx, ny, nz);
                    const double r2 = dx * dx + dy * dy + dz * dz;
                    if (r2 >= rs2) continue;  // cheap reject: every pair's r_c + skin <= rs
                    const double rl = (i < j ? interaction_range(ai, crad(s), lmg)
                                             : interaction_range(crad(s), ai, lmg)) + skin;
                    if (r2 < rl * rl) {
                      if (fill) nb(row + nfull) = j;
                      ++nfull;
                      if (j > i) ++nhalf;
                    }
                  }
                }
              }
            }
            if (!fill) {
              cnt_full(i) = nfull;
              cnt_half(i) = nhalf;
            } else {
              // sort the row by neighbour index
              for (int a = row + 1; a < row + nfull; ++a) {
                const int v = nb(a);
                int q = a - 1;
                while (q >= row && nb(q) > v) {
                  nb(q + 1) = nb(q);
                  --q;
                }
                nb(q + 1) = v;
              }
            }
          });
      if (!fill) {
        int tot_full = 0, tot_half = 0;
        Kokkos::parallel_scan(
            "lfdem::nl_scan_full", Kokkos::RangePolicy<Exec>(0, n),
            KOKKOS_LAMBDA(const int i, int& upd, const bool fin) {
              upd += cnt_full(i);
              if (fin) full_off(i + 1) = upd;
            },
            tot_full);
        Kokkos::parallel_scan(
            "lfdem::nl_scan_half", Kokkos::RangePolicy<Exec>(0, n),
            KOKKOS_LAMBDA(const int i, int& upd, const bool fin) {
              upd += cnt_half(i);
              if (fin) half_off(i + 1) = upd;
            },
            tot_half);
        if (tot_full != 2 * tot_half) {
          char msg[160];
          std::snprintf(msg, sizeof msg,
                        "lfdem::NeighborList: asymmetric pair search (%d full entries, %d pairs)",
                        tot_full, tot_half);
          throw std::runtime_error(msg);
        }
        nbr = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::nl_nbr"),
                           tot_full);
        npairs_ = tot_half;
      }
    }

    // --- pair table ---
    const int np = npairs_;
    PairTable<Mem> t;
    t.npairs = np;
    t.generation = next_pair_generation();
    t.p0 = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::pt_p0"), np);
    t.p1 = IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::pt_p1"), np);
    t.nvec = Vec3View<Mem>("lfdem::pt_nvec", np);
    t.dist = View1D<Mem>("lfdem::pt_dist", np);
    t.xi = View1D<Mem>("lfdem::pt_xi", np);
    t.image = IVec3View<Mem>("lfdem::pt_image", np);
    t.full_offsets = full_off;
    t.full_pairs =
        IView1D<Mem>(Kokkos::view_alloc(Kokkos::WithoutInitializing, "lfdem::pt_full_pairs"), 2 * np);
    auto tp0 = t.p0, tp1 = t.p1, fp = t.full_pairs;
    auto nb = nbr;
    Kokkos::parallel_for(
        "lfdem::nl_pairs", Kokkos::RangePolicy<Exec>(0, n), KOKKOS_LAMBDA(const int i) {
          const int s = full_off(i), e = full_off(i + 1);
          const int gt = e - cnt_half(i);  // first entry with j > i
          for (int k = s; k < e; ++k) {
            const int j = nb(k);
            if (j > i) {
              const int pk = half_off(i) + (k - gt);
              tp0(pk) = i;
              tp1(pk) = j;
              fp(k) = pk;
            } else {
              // find i in the tail (entries > j) of j's row
              int lo = full_off(j + 1) - cnt_half(j), hi = full_off(j + 1) - 1;
              const int gtj = lo;
              int q = -1;
              while (lo <= hi) {
                const int mid = (lo + hi) / 2;
                const int v = nb(mid);
                if (v == i) { q = mid; break; }
                if (v < i) lo = mid + 1; else hi = mid - 1;
              }
              fp(k) = q >= 0 ? half_off(j) + (q - gtj) : -1;
            }
          }
        });
    pt = t;
    update_pair_geometry<Exec, DIM>(p, box, pt);
  }

 private:
  double lub_max_gap_ = 0.5;
  double skin_ = 0.3;
  int rebuilds_ = 0;
  int n_ = -1;
  int npairs_ = 0;
  int nc_[3] = {1, 1, 1};
  double rc_max_ = 0;
  double strain_build_ = 0;
  Vec3View<typename Exec::memory_space> pos_build_;
};

// Explicit instantiations live in kernels/neighbor_list.cpp.
#define LFDEM_NL_SIGNATURES(X, E, D)                                                           \
  X template class NeighborList<E, D>;                                                     \
  X template void update_pair_geometry<E, D>(const Particles<E::memory_space>&, const Box&, \
                                             const PairTable<E::memory_space>&);
LFDEM_INSTANTIATE(LFDEM_NL_SIGNATURES, extern)

}  // namespace lfdem
