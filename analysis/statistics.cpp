#include "analysis/statistics.hpp"

#include <algorithm>
#include <cmath>

namespace lfdem::analysis {

std::uint64_t Rng::next() {
  std::uint64_t z = (s_ += 0x9e3779b97f4a7c15ull);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}
double Rng::uniform() { return (double)(next() >> 11) * 0x1.0p-53; }
double Rng::normal() {
  double u1 = uniform(), u2 = uniform();
  if (u1 < 1e-300) u1 = 1e-300;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2 * M_PI * u2);
}

namespace {
double mean_of(const double* x, size_t n) {
  double s = 0;
  for (size_t i = 0; i < n; ++i) s += x[i];
  return n ? s / (double)n : NAN;
}
}  // namespace

MeanErr block_mean(const std::vector<double>& x, int nblocks) {
  MeanErr r;
  r.n = (int)x.size();
  r.mean = mean_of(x.data(), x.size());
  if (r.n < 4) { r.sem = NAN; return r; }
  int nb = std::max(2, std::min(nblocks, r.n / 2));
  size_t len = x.size() / (size_t)nb;
  std::vector<double> b(nb);
  for (int k = 0; k < nb; ++k) b[k] = mean_of(x.data() + k * len, len);
  double m = mean_of(b.data(), b.size()), v = 0;
  for (double y : b) v += (y - m) * (y - m);
  v /= (nb - 1);
  r.blocks = nb;
  r.sem = std::sqrt(v / nb);
  return r;
}

Stationarity stationarity(const std::vector<double>& t, const std::vector<double>& x, int nblocks) {
  Stationarity s;
  const size_t n = std::min(t.size(), x.size());
  if (n < 20) { s.note = "too few samples to test stationarity (" + std::to_string(n) + " < 20)"; return s; }
  s.tested = true;
  const double span = t[n - 1] - t[0];
  // MSER-5
  const size_t nb = n / 5;
  std::vector<double> b(nb), tb(nb);
  for (size_t k = 0; k < nb; ++k) {
    b[k] = mean_of(x.data() + 5 * k, 5);
    tb[k] = t[5 * k];
  }
  size_t best_d = 0;
  double best = INFINITY;
  for (size_t d = 0; d <= nb / 2; ++d) {
    size_t m = nb - d;
    double mu = mean_of(b.data() + d, m), ss = 0;
    for (size_t k = d; k < nb; ++k) ss += (b[k] - mu) * (b[k] - mu);
    double stat = ss / ((double)m * (double)m);
    if (stat < best) { best = stat; best_d = d; }
  }
  s.mser_truncation = tb[best_d];
  s.mser_fraction = span > 0 ? (tb[best_d] - t[0]) / span : 0;
  // trend of block means
  int K = std::max(3, std::min(nblocks, (int)(n / 2)));
  size_t len = n / (size_t)K;
  std::vector<double> bm(K), bt(K);
  for (int k = 0; k < K; ++k) {
    bm[k] = mean_of(x.data() + k * len, len);
    bt[k] = mean_of(t.data() + k * len, len);
  }
  double tm = mean_of(bt.data(), K), ym = mean_of(bm.data(), K), sxx = 0, sxy = 0;
  for (int k = 0; k < K; ++k) { sxx += (bt[k] - tm) * (bt[k] - tm); sxy += (bt[k] - tm) * (bm[k] - ym); }
  s.trend_slope = sxx > 0 ? sxy / sxx : 0;
  double rss = 0;
  for (int k = 0; k < K; ++k) {
    double e = bm[k] - (ym + s.trend_slope * (bt[k] - tm));
    rss += e * e;
  }
  s.trend_se = sxx > 0 ? std::sqrt(rss / (K - 2) / sxx) : 0;
  s.trend_z = s.trend_se > 0 ? s.trend_slope / s.trend_se : (s.trend_slope != 0 ? INFINITY : 0);
  const bool transient = s.mser_fraction >= 0.25;
  const bool trend = std::fabs(s.trend_z) >= 3.36;
  s.stationary = !transient && !trend;
  char buf[256];
  if (transient) {
    std::snprintf(buf, sizeof buf, "MSER puts the end of the transient at strain %.3g (%.0f%% into the window)",
                  s.mser_truncation, 100 * s.mser_fraction);
    s.note = buf;
  }
  if (trend) {
    std::snprintf(buf, sizeof buf, "%sdrift %.3g per unit strain over the window (%.1f standard errors)",
                  s.note.empty() ? "" : "; ", s.trend_slope, s.trend_z);
    s.note += buf;
  }
  return s;
}

ChiBoot chi_bootstrap(const std::vector<double>& m, int N, int nboot, std::uint64_t seed) {
  ChiBoot r;
  r.n = (int)m.size();
  auto chi_of = [&](const std::vector<double>& v) {
    double mu = mean_of(v.data(), v.size()), q = 0;
    for (double y : v) q += (y - mu) * (y - mu);
    return v.empty() ? NAN : N * q / (double)v.size();
  };
  r.chi = chi_of(m);
  if (r.n < 2) { r.err = NAN; return r; }
  const size_t n = m.size();
  const size_t L = std::max<size_t>(1, (size_t)std::lround(std::cbrt((double)n)));
  Rng rng(seed);
  std::vector<double> res(n);
  double s1 = 0, s2 = 0;
  for (int b = 0; b < nboot; ++b) {
    size_t k = 0;
    while (k < n) {
      size_t start = (size_t)(rng.uniform() * (double)(n - L + 1));
      for (size_t j = 0; j < L && k < n; ++j) res[k++] = m[start + j];
    }
    double c = chi_of(res);
    s1 += c;
    s2 += c * c;
  }
  double mu = s1 / nboot;
  r.err = std::sqrt(std::max(0.0, s2 / nboot - mu * mu));
  return r;
}

}  // namespace lfdem::analysis
