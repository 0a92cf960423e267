#include "analysis/motion.hpp"

#include <algorithm>

namespace lfdem::analysis {

void RadialCorrelation::init(double dr_, double rmax_) {
  dr = dr_;
  rmax = rmax_;
  int nb = std::max(1, (int)std::ceil(rmax / dr - 1e-9));
  sum.assign(nb, 0.0);
  count.assign(nb, 0.0);
  var_sum = var_n = 0;
}

std::vector<double> RadialCorrelation::centres() const {
  std::vector<double> c(sum.size());
  for (size_t b = 0; b < c.size(); ++b) c[b] = (b + 0.5) * dr;
  return c;
}

std::vector<double> RadialCorrelation::C() const {
  std::vector<double> c(sum.size(), NAN);
  double var = var_n > 0 ? var_sum / var_n : 0;
  for (size_t b = 0; b < c.size(); ++b)
    if (count[b] > 0 && var > 0) c[b] = sum[b] / count[b] / var;
  return c;
}

double RadialCorrelation::r0() const {
  auto c = C();
  auto r = centres();
  int prev = -1;
  for (size_t b = 0; b < c.size(); ++b) {
    if (std::isnan(c[b])) continue;
    if (prev >= 0 && c[prev] > 0 && c[b] <= 0) {
      double t = c[prev] / (c[prev] - c[b]);
      return r[prev] + t * (r[b] - r[prev]);
    }
    prev = (int)b;
  }
  return NAN;
}

double Moments::variance() const {
  if (n <= 0) return NAN;
  double m = s1 / n;
  return std::max(0.0, s2 / n - m * m);
}

double Moments::excess_kurtosis() const {
  if (n <= 0) return NAN;
  double m = s1 / n, e2 = s2 / n, e3 = s3 / n, e4 = s4 / n;
  double m2 = e2 - m * m;
  double m4 = e4 - 4 * m * e3 + 6 * m * m * e2 - 3 * m * m * m * m;
  if (m2 <= 0) return NAN;
  return m4 / (m2 * m2) - 3.0;
}

void Histogram::init(double lo_, double hi_, int nbins_) {
  lo = lo_;
  hi = hi_;
  nbins = nbins_;
  counts.assign(nbins, 0.0);
  fcounts.assign(nbins, 0.0);
  fs1.assign(nbins, 0.0);
  fs2.assign(nbins, 0.0);
  n = fn = nframes = 0;
}

void Histogram::add(double x) {
  n += 1;
  fn += 1;
  if (!(x >= lo && x < hi)) return;
  int b = (int)((x - lo) / (hi - lo) * nbins);
  if (b >= 0 && b < nbins) { counts[b] += 1; fcounts[b] += 1; }
}

void Histogram::end_frame() {
  if (fn <= 0) return;  // a snapshot without samples of this population does not count
  double w = (hi - lo) / nbins;
  for (int b = 0; b < nbins; ++b) {
    double p = fcounts[b] / (fn * w);
    fs1[b] += p;
    fs2[b] += p * p;
    fcounts[b] = 0;
  }
  fn = 0;
  nframes += 1;
}

std::vector<double> Histogram::err_frames() const {
  std::vector<double> e(nbins, NAN);
  if (nframes < 2) return e;
  for (int b = 0; b < nbins; ++b) {
    double m = fs1[b] / nframes, var = std::max(0.0, fs2[b] / nframes - m * m) * nframes / (nframes - 1);
    e[b] = std::sqrt(var / nframes);
  }
  return e;
}

std::vector<double> Histogram::centres() const {
  std::vector<double> c(nbins);
  double w = (hi - lo) / nbins;
  for (int b = 0; b < nbins; ++b) c[b] = lo + (b + 0.5) * w;
  return c;
}

std::vector<double> Histogram::pdf() const {
  std::vector<double> p(nbins, 0.0);
  double w = (hi - lo) / nbins;
  if (n > 0)
    for (int b = 0; b < nbins; ++b) p[b] = counts[b] / (n * w);
  return p;
}

std::vector<double> Histogram::err() const {
  std::vector<double> e(nbins, 0.0);
  double w = (hi - lo) / nbins;
  if (n > 0)
    for (int b = 0; b < nbins; ++b) e[b] = std::sqrt(std::max(0.0, counts[b] * (1 - counts[b] / n))) / (n * w);
  return e;
}

double cluster_rotation(const std::vector<double>& pos_u, const std::vector<double>& vel,
                        const std::vector<double>& weight) {
  const size_t n = weight.size();
  if (n < 2) return NAN;
  double W = 0, R[3] = {0, 0, 0}, V[3] = {0, 0, 0};
  for (size_t i = 0; i < n; ++i) {
    W += weight[i];
    for (int d = 0; d < 3; ++d) { R[d] += weight[i] * pos_u[3 * i + d]; V[d] += weight[i] * vel[3 * i + d]; }
  }
  if (W <= 0) return NAN;
  for (int d = 0; d < 3; ++d) { R[d] /= W; V[d] /= W; }
  double num = 0, den = 0;
  for (size_t i = 0; i < n; ++i) {
    double dx = pos_u[3 * i] - R[0], dz = pos_u[3 * i + 2] - R[2];
    double dvx = vel[3 * i] - V[0], dvz = vel[3 * i + 2] - V[2];
    num += weight[i] * (dz * dvx - dx * dvz);
    den += weight[i] * (dx * dx + dz * dz);
  }
  return den > 0 ? num / den : NAN;
}

}  // namespace lfdem::analysis
