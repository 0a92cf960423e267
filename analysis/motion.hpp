#pragma once
// Motion analyses: pair correlations with Lees-Edwards minimum images (cell list), moments,
// PDFs with sampling errors, cluster rotation rates.
//
// Frame: LF_DEM (x flow, y vorticity, z gradient); positions in the box frame, z in [0, lz)
// measured from the box bottom; 2D monolayers use (x, z) with y = 0.
#include <cmath>
#include <vector>

#include "src/core/le_box.hpp"

namespace lfdem::analysis {

// The Lees-Edwards box (src/core/le_box.hpp): the engine's geometry; min_image(dx, dy, dz)
// sets dy = 0 in 2D.
using lfdem::LEBox;

// Calls f(i, j, dx, dy, dz, r) once for every unordered pair i < j with minimum-image
// distance r < rmax (d = r_j - r_i). Cell list with Lees-Edwards neighbour rows (the x range
// of the row across the sheared boundary is shifted by -/+ D); falls back to all pairs when
// fewer than 3 cells fit along a direction. pos: 3N (x, y, z).
template <class F>
void for_each_pair(const LEBox& box, const std::vector<double>& pos, int N, double rmax, F&& f);

// Binned pair correlation accumulator (sums over frames).
struct RadialCorrelation {
  double dr = 0.1, rmax = 10;
  std::vector<double> sum, count;  // per bin: sum of a_i a_j, number of pairs
  double var_sum = 0, var_n = 0;   // sum of a_i^2 and number of particles (normaliser)
  void init(double dr_, double rmax_);
  void add_pair(double r, double prod) {
    int b = (int)(r / dr);
    if (b >= 0 && b < (int)sum.size()) { sum[b] += prod; count[b] += 1; }
  }
  std::vector<double> centres() const;
  std::vector<double> C() const;  // <a_i a_j>_r / <a^2> (NaN for empty bins)
  // first zero crossing of C by linear interpolation between consecutive non-empty bins
  // (NaN if C never changes sign from positive).
  double r0() const;
};

// Mean, standard deviation, excess kurtosis of pooled samples.
struct Moments {
  double n = 0, s1 = 0, s2 = 0, s3 = 0, s4 = 0;
  void add(double x) { n += 1; s1 += x; s2 += x * x; s3 += x * x * x; s4 += x * x * x * x; }
  double mean() const { return n > 0 ? s1 / n : NAN; }
  double variance() const;        // population variance (1/n)
  double stddev() const { return std::sqrt(variance()); }
  double excess_kurtosis() const; // m4 / m2^2 - 3 (central moments)
};

// Histogram normalised to a PDF with a binomial sampling error per bin:
// p_b = c_b / (n dx), err_b = sqrt(c_b (1 - c_b/n)) / (n dx); n counts out-of-range samples.
// end_frame() closes a snapshot: err_frames() is the standard error of the mean of the
// per-snapshot PDFs (accounts for correlations inside a snapshot; needs >= 2 snapshots).
struct Histogram {
  double lo = -5, hi = 5;
  int nbins = 100;
  std::vector<double> counts;
  double n = 0;
  std::vector<double> fcounts, fs1, fs2;  // current snapshot; sums of per-snapshot PDFs, squares
  double fn = 0, nframes = 0;
  void init(double lo_, double hi_, int nbins_);
  void add(double x);
  void end_frame();
  std::vector<double> centres() const;
  std::vector<double> pdf() const;
  std::vector<double> err() const;
  std::vector<double> err_frames() const;
};

// Cluster rotation rate Omega_C = sum w [(r-R) x (v-V)]_y / sum w |r-R|^2 with
// [(dr) x (dv)]_y = dz dvx - dx dvz, R, V the w-weighted centres (w_i = a_i^2, area weights),
// positions unwrapped (u_i given). Same w in all sums: a rigid rotation at rate W gives W.
// pos_u, vel: 3 per member (x, y, z); returns NaN for < 2 members or zero spread.
double cluster_rotation(const std::vector<double>& pos_u, const std::vector<double>& vel,
                        const std::vector<double>& weight);

// ----- template implementation
template <class F>
void for_each_pair(const LEBox& box, const std::vector<double>& pos, int N, double rmax, F&& f) {
  const double r2max = rmax * rmax;
  auto pair = [&](int i, int j) {
    double dx = pos[3 * j] - pos[3 * i], dy = pos[3 * j + 1] - pos[3 * i + 1], dz = pos[3 * j + 2] - pos[3 * i + 2];
    box.min_image(dx, dy, dz);
    double r2 = dx * dx + dy * dy + dz * dz;
    if (r2 < r2max) f(i, j, dx, dy, dz, std::sqrt(r2));
  };
  int ncx = (int)std::floor(box.lx / rmax), ncz = (int)std::floor(box.lz / rmax);
  int ncy = box.twod ? 1 : (int)std::floor(box.ly / rmax);
  if (ncx < 3 || ncz < 3 || (!box.twod && ncy < 3) || N < 64) {
    for (int i = 0; i < N; ++i)
      for (int j = i + 1; j < N; ++j) pair(i, j);
    return;
  }
  const double wx = box.lx / ncx, wy = box.twod ? 1.0 : box.ly / ncy, wz = box.lz / ncz;
  auto cell_of = [&](int i, int& cx, int& cy, int& cz) {
    auto clampi = [](int v, int n) { return v < 0 ? 0 : (v >= n ? n - 1 : v); };
    double x = std::fmod(pos[3 * i], box.lx);
    if (x < 0) x += box.lx;
    cx = clampi((int)(x / wx), ncx);
    cy = 0;
    if (!box.twod) {
      double y = std::fmod(pos[3 * i + 1], box.ly);
      if (y < 0) y += box.ly;
      cy = clampi((int)(y / wy), ncy);
    }
    cz = clampi((int)(pos[3 * i + 2] / wz), ncz);
  };
  const long long ncell = (long long)ncx * ncy * ncz;
  std::vector<int> head(ncell + 1, 0), list(N);
  std::vector<int> cid(N);
  for (int i = 0; i < N; ++i) {
    int cx, cy, cz;
    cell_of(i, cx, cy, cz);
    cid[i] = (cz * ncy + cy) * ncx + cx;
    ++head[cid[i] + 1];
  }
  for (long long c = 0; c < ncell; ++c) head[c + 1] += head[c];
  {
    std::vector<int> fill(head.begin(), head.end() - 1);
    for (int i = 0; i < N; ++i) list[fill[cid[i]]++] = i;
  }
  for (int i = 0; i < N; ++i) {
    int cx, cy, cz;
    cell_of(i, cx, cy, cz);
    double xi = std::fmod(pos[3 * i], box.lx);
    if (xi < 0) xi += box.lx;
    for (int dzc = -1; dzc <= 1; ++dzc) {
      int rz = cz + dzc;
      double xshift = 0;  // x of the images in this row relative to their stored x
      if (rz >= ncz) { rz -= ncz; xshift = box.shear_disp; }
      else if (rz < 0) { rz += ncz; xshift = -box.shear_disp; }
      // images at x_j + xshift within [xi - rmax, xi + rmax]
      int xlo = (int)std::floor((xi - xshift - rmax) / wx), xhi = (int)std::floor((xi - xshift + rmax) / wx);
      for (int dyc = (box.twod ? 0 : -1); dyc <= (box.twod ? 0 : 1); ++dyc) {
        int ry = cy + dyc;
        if (ry >= ncy) ry -= ncy;
        if (ry < 0) ry += ncy;
        for (int xc = xlo; xc <= xhi; ++xc) {
          int rx = ((xc % ncx) + ncx) % ncx;
          long long c = ((long long)rz * ncy + ry) * ncx + rx;
          for (int p = head[c]; p < head[c + 1]; ++p) {
            int j = list[p];
            if (j > i) pair(i, j);
          }
        }
      }
    }
  }
}

}  // namespace lfdem::analysis
