#pragma once
// Helpers for the [hydro] tests: an O(N^2) brute-force pair table (reference for the neighbour
// list), the tests' hydrodynamic settings and resistance operator, random right-hand sides,
// dense extraction of the resistance operator and a dense Cholesky solver.
#include <Kokkos_Core.hpp>
#include <algorithm>
#include <cmath>
#include <vector>

#include "kernels/resistance.hpp"
#include "kernels/types.hpp"

namespace hydro_test {

template <class Exec>
struct Scene {
  using Mem = typename Exec::memory_space;
  lfdem::Particles<Mem> parts;
  lfdem::PairTable<Mem> pt;
  lfdem::Box box;
};

// Every pair (i < j) with minimum-image distance < rcut(i, j) = (2 + gap_cut) (ai + aj)/2.
template <class Exec>
Scene<Exec> make_scene(int dim, const std::vector<double>& pos, const std::vector<double>& rad,
                       double lx, double ly, double lz, double shear_disp, double gap_cut = 0.5) {
  using Mem = typename Exec::memory_space;
  Scene<Exec> s;
  const int n = (int)rad.size();
  s.box.lx = lx;
  s.box.ly = dim == 3 ? ly : 0.0;
  s.box.lz = lz;
  s.box.twod = dim == 2;
  s.box.shear_disp = shear_disp;
  std::vector<double> p3(pos.begin(), pos.begin() + 3 * n);
  if (dim == 2)
    for (int i = 0; i < n; ++i) p3[3 * i + 1] = 0;
  s.parts = lfdem::upload_particles<Mem>(n, p3.data(), rad.data());
  std::vector<int> P0, P1, IM;
  std::vector<double> NV, D, XI;
  for (int i = 0; i < n; ++i)
    for (int j = i + 1; j < n; ++j) {
      double dx = pos[3 * j] - pos[3 * i], dy = dim == 3 ? pos[3 * j + 1] - pos[3 * i + 1] : 0.0,
             dz = pos[3 * j + 2] - pos[3 * i + 2];
      int nx, ny, nz;
      s.box.min_image(dx, dy, dz, nx, ny, nz);
      const double r = std::sqrt(dx * dx + dy * dy + dz * dz);
      if (r >= (2 + gap_cut) * 0.5 * (rad[i] + rad[j])) continue;
      P0.push_back(i);
      P1.push_back(j);
      NV.push_back(dx / r);
      NV.push_back(dy / r);
      NV.push_back(dz / r);
      D.push_back(r);
      XI.push_back(2 * r / (rad[i] + rad[j]) - 2);
      IM.push_back(nx);
      IM.push_back(ny);
      IM.push_back(nz);
    }
  const int np = (int)P0.size();
  auto& t = s.pt;
  t.npairs = np;
  t.p0 = lfdem::IView1D<Mem>("p0", np);
  t.p1 = lfdem::IView1D<Mem>("p1", np);
  t.nvec = lfdem::Vec3View<Mem>("nvec", np);
  t.dist = lfdem::View1D<Mem>("dist", np);
  t.xi = lfdem::View1D<Mem>("xi", np);
  t.image = lfdem::IVec3View<Mem>("image", np);
  t.full_offsets = lfdem::IView1D<Mem>("off", n + 1);
  t.full_pairs = lfdem::IView1D<Mem>("fp", 2 * np);
  auto h0 = Kokkos::create_mirror_view(t.p0);
  auto h1 = Kokkos::create_mirror_view(t.p1);
  auto hn = Kokkos::create_mirror_view(t.nvec);
  auto hd = Kokkos::create_mirror_view(t.dist);
  auto hx = Kokkos::create_mirror_view(t.xi);
  auto him = Kokkos::create_mirror_view(t.image);
  auto ho = Kokkos::create_mirror_view(t.full_offsets);
  auto hf = Kokkos::create_mirror_view(t.full_pairs);
  for (int k = 0; k < np; ++k) {
    h0(k) = P0[k];
    h1(k) = P1[k];
    for (int a = 0; a < 3; ++a) {
      hn(k, a) = NV[3 * k + a];
      him(k, a) = IM[3 * k + a];
    }
    hd(k) = D[k];
    hx(k) = XI[k];
  }
  // full CSR, each row ordered by the other particle's index
  std::vector<std::vector<std::pair<int, int>>> rows(n);
  for (int k = 0; k < np; ++k) {
    rows[P0[k]].push_back({P1[k], k});
    rows[P1[k]].push_back({P0[k], k});
  }
  int e = 0;
  for (int i = 0; i < n; ++i) {
    std::sort(rows[i].begin(), rows[i].end());
    ho(i) = e;
    for (auto& q : rows[i]) hf(e++) = q.second;
  }
  ho(n) = e;
  Kokkos::deep_copy(t.p0, h0);
  Kokkos::deep_copy(t.p1, h1);
  Kokkos::deep_copy(t.nvec, hn);
  Kokkos::deep_copy(t.dist, hd);
  Kokkos::deep_copy(t.xi, hx);
  Kokkos::deep_copy(t.image, him);
  Kokkos::deep_copy(t.full_offsets, ho);
  Kokkos::deep_copy(t.full_pairs, hf);
  return s;
}

// Deterministic pseudo-random numbers in [0, 1).
inline double urand(unsigned long long& s) {
  s = s * 6364136223846793005ULL + 1442695040888963407ULL;
  return (double)((s >> 11) & ((1ULL << 53) - 1)) / (double)(1ULL << 53);
}

// Both columns of a solve vector filled with urand - 0.5 from `seed` (row by row); the host
// copy is returned.
template <class Mem>
typename lfdem::MultiVec<Mem>::HostMirror fill_random(const lfdem::MultiVec<Mem>& v, unsigned long long seed) {
  auto h = Kokkos::create_mirror_view(v);
  for (size_t r = 0; r < v.extent(0); ++r)
    for (size_t c = 0; c < v.extent(1); ++c) h(r, c) = urand(seed) - 0.5;
  Kokkos::deep_copy(v, h);
  return h;
}

// jittered lattice: pairs in lubrication range, some in contact; LE offset != 0
template <class Exec>
Scene<Exec> jittered_scene(int dim, unsigned long long seed, int m = 0) {
  if (m <= 0) m = dim == 2 ? 4 : 3;  // m per side: 16 particles in 2D, 27 in 3D by default
  const double sp = 2.55, L = m * sp;
  std::vector<double> pos, rad;
  unsigned long long s = seed;
  for (int i = 0; i < m; ++i)
    for (int j = 0; j < (dim == 3 ? m : 1); ++j)
      for (int k = 0; k < m; ++k) {
        pos.push_back((i + 0.5) * sp + 1.4 * (urand(s) - 0.5));
        pos.push_back(dim == 3 ? (j + 0.5) * sp + 1.4 * (urand(s) - 0.5) : 0.0);
        pos.push_back((k + 0.5) * sp + 1.4 * (urand(s) - 0.5));
        rad.push_back(urand(s) < 0.5 ? 1.0 : 1.2);
      }
  return make_scene<Exec>(dim, pos, rad, L, L, L, 0.37 * L);
}
// The tests' settings: lubrication model `model` (2 tangential, 1 normal), Stokes drag `sd`,
// delta = 1e-3, dashpots 4 kn t_n = 40 (kn = 5000, t_n = 2e-3) and ln(1/delta).
inline lfdem::HydroSettings settings(int model = 2, double sd = 1.0) {
  lfdem::HydroSettings h;
  h.lub_model = model;
  h.sd = sd;
  h.delta = 1e-3;
  h.dash_cn = 40;
  h.dash_ct = std::log(1e3);
  return h;
}

// The resistance operator of a scene (no contact state: dashpots where xi <= 0).
template <class Exec, int DIM>
lfdem::ResistanceOperator<Exec, DIM> operator_of(const Scene<Exec>& s, const lfdem::HydroSettings& h = settings()) {
  lfdem::ResistanceOperator<Exec, DIM> R;
  R.build(s.parts, s.pt, lfdem::IView1D<typename Exec::memory_space>(), h);
  return R;
}

// Dense matrix of a linear operator (apply on unit vectors, column 0).
template <class Exec, class Op>
std::vector<double> dense_of(const Op& op, int nrows) {
  using Mem = typename Exec::memory_space;
  lfdem::MultiVec<Mem> x("x", nrows, 2), y("y", nrows, 2);
  std::vector<double> M((size_t)nrows * nrows);
  auto hx = Kokkos::create_mirror_view(x);
  for (int c = 0; c < nrows; ++c) {
    Kokkos::deep_copy(hx, 0.0);
    hx(c, 0) = 1.0;
    Kokkos::deep_copy(x, hx);
    op.apply(x, y, 1);
    auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y);
    for (int r = 0; r < nrows; ++r) M[(size_t)r * nrows + c] = hy(r, 0);
  }
  return M;
}

// Dense Cholesky solve A x = b (A SPD, row-major). Returns false if not SPD.
inline bool dense_cholesky_solve(std::vector<double> A, int n, const std::vector<double>& b,
                                 std::vector<double>& x) {
  for (int j = 0; j < n; ++j) {
    double s = A[(size_t)j * n + j];
    for (int k = 0; k < j; ++k) s -= A[(size_t)j * n + k] * A[(size_t)j * n + k];
    if (!(s > 0)) return false;
    const double d = std::sqrt(s);
    A[(size_t)j * n + j] = d;
    for (int i = j + 1; i < n; ++i) {
      double t = A[(size_t)i * n + j];
      for (int k = 0; k < j; ++k) t -= A[(size_t)i * n + k] * A[(size_t)j * n + k];
      A[(size_t)i * n + j] = t / d;
    }
  }
  x = b;
  for (int i = 0; i < n; ++i) {
    double s = x[i];
    for (int k = 0; k < i; ++k) s -= A[(size_t)i * n + k] * x[k];
    x[i] = s / A[(size_t)i * n + i];
  }
  for (int i = n - 1; i >= 0; --i) {
    double s = x[i];
    for (int k = i + 1; k < n; ++k) s -= A[(size_t)k * n + i] * x[k];
    x[i] = s / A[(size_t)i * n + i];
  }
  return true;
}

// Dense Cholesky solutions x0, x1 of A x = b for the two columns of hb (a host copy); false if
// A is not SPD.
template <class H>
bool dense_solutions(const std::vector<double>& A, const H& hb, std::vector<double>& x0, std::vector<double>& x1) {
  const int n = (int)hb.extent(0);
  std::vector<double> b0(n), b1(n);
  for (int r = 0; r < n; ++r) {
    b0[r] = hb(r, 0);
    b1[r] = hb(r, 1);
  }
  return dense_cholesky_solve(A, n, b0, x0) && dense_cholesky_solve(A, n, b1, x1);
}

// |x(:, c) - ref| / |ref| (2-norms; x a host copy)
template <class H>
double rel_error(const H& x, int c, const std::vector<double>& ref) {
  double e = 0, n = 0;
  for (size_t r = 0; r < ref.size(); ++r) {
    e += (x(r, c) - ref[r]) * (x(r, c) - ref[r]);
    n += ref[r] * ref[r];
  }
  return std::sqrt(e / n);
}

// Eigenvalues of a symmetric matrix (cyclic Jacobi), ascending.
inline std::vector<double> sym_eigenvalues(std::vector<double> A, int n) {
  for (int sweep = 0; sweep < 100; ++sweep) {
    double off = 0;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) off += A[p * n + q] * A[p * n + q];
    if (off < 1e-30) break;
    for (int p = 0; p < n; ++p)
      for (int q = p + 1; q < n; ++q) {
        const double apq = A[p * n + q];
        if (std::fabs(apq) < 1e-300) continue;
        const double th = 0.5 * (A[q * n + q] - A[p * n + p]) / apq;
        const double t = (th >= 0 ? 1.0 : -1.0) / (std::fabs(th) + std::sqrt(th * th + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < n; ++k) {
          const double akp = A[k * n + p], akq = A[k * n + q];
          A[k * n + p] = c * akp - s * akq;
          A[k * n + q] = s * akp + c * akq;
        }
        for (int k = 0; k < n; ++k) {
          const double apk = A[p * n + k], aqk = A[q * n + k];
          A[p * n + k] = c * apk - s * aqk;
          A[q * n + k] = s * apk + c * aqk;
        }
      }
  }
  std::vector<double> ev(n);
  for (int i = 0; i < n; ++i) ev[i] = A[i * n + i];
  std::sort(ev.begin(), ev.end());
  return ev;
}

}  // namespace hydro_test
