#include "analysis/state_diagram.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>

#include "analysis/statistics.hpp"

namespace lfdem::analysis {

namespace {

bool same(double a, double b) { return std::fabs(a - b) <= 1e-9 * std::max(1.0, std::fabs(b)); }

// Weighted least squares y = a + b x. Returns false if degenerate.
bool line_fit(const std::vector<double>& x, const std::vector<double>& y, const std::vector<double>& w,
              double& a, double& b) {
  double S = 0, Sx = 0, Sy = 0, Sxx = 0, Sxy = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    S += w[i]; Sx += w[i] * x[i]; Sy += w[i] * y[i];
    Sxx += w[i] * x[i] * x[i]; Sxy += w[i] * x[i] * y[i];
  }
  double D = S * Sxx - Sx * Sx;
  if (!(std::fabs(D) > 1e-300)) return false;
  b = (S * Sxy - Sx * Sy) / D;
  a = (Sy - b * Sx) / S;
  return true;
}

// phi_J from (phi, eta): NaN unless slope < 0 < intercept
double mp_phiJ(const std::vector<double>& phi, const std::vector<double>& eta,
               const std::vector<double>& w, double* A = nullptr) {
  std::vector<double> y(eta.size());
  for (size_t i = 0; i < eta.size(); ++i) y[i] = eta[i] > 0 ? 1.0 / std::sqrt(eta[i]) : NAN;
  for (double v : y) if (!std::isfinite(v)) return NAN;
  double a, b;
  if (!line_fit(phi, y, w, a, b) || !(b < 0 && a > 0)) return NAN;
  if (A) *A = 1.0 / (a * a);
  return -a / b;
}

std::string fmt(const char* f, double x) {
  char b[64];
  std::snprintf(b, sizeof b, f, x);
  return b;
}

// vertex of the parabola through the 3 largest chi, or NaN with a reason
double chi_vertex(const std::vector<double>& phi, const std::vector<double>& chi, std::string* why) {
  const size_t n = phi.size();
  if (n < 3) { if (why) *why = "no peak in range: fewer than 3 state points"; return NAN; }
  std::vector<size_t> idx(n);
  for (size_t i = 0; i < n; ++i) idx[i] = i;
  std::sort(idx.begin(), idx.end(), [&](size_t a, size_t b) { return chi[a] > chi[b]; });
  // phi are sorted ascending by the caller
  if (idx[0] == 0 || idx[0] == n - 1) {
    if (why)
      *why = std::string("no peak in range: chi_rig is largest at the ") +
             (idx[0] == 0 ? "smallest" : "largest") + " phi (" + fmt("%.4g", phi[idx[0]]) + ")";
    return NAN;
  }
  double x[3], y[3];
  for (int k = 0; k < 3; ++k) { x[k] = phi[idx[k]]; y[k] = chi[idx[k]]; }
  // Lagrange form -> a x^2 + b x + c
  double d01 = x[0] - x[1], d02 = x[0] - x[2], d12 = x[1] - x[2];
  if (d01 == 0 || d02 == 0 || d12 == 0) { if (why) *why = "no peak in range: repeated phi"; return NAN; }
  double a = y[0] / (d01 * d02) - y[1] / (d01 * d12) + y[2] / (d02 * d12);
  double b = -y[0] * (x[1] + x[2]) / (d01 * d02) + y[1] * (x[0] + x[2]) / (d01 * d12) -
             y[2] * (x[0] + x[1]) / (d02 * d12);
  if (!(a < 0)) { if (why) *why = "no peak in range: the three largest chi_rig do not bend down"; return NAN; }
  double xv = -b / (2 * a);
  double lo = std::min({x[0], x[1], x[2]}), hi = std::max({x[0], x[1], x[2]});
  if (xv < lo || xv > hi) {
    if (why) *why = "no peak in range: the parabola's vertex " + fmt("%.4g", xv) + " lies outside its points";
    return NAN;
  }
  if (why)
    *why = "parabola through phi = " + fmt("%.4g", x[0]) + ", " + fmt("%.4g", x[1]) + ", " + fmt("%.4g", x[2]);
  return xv;
}

}  // namespace

MaronPierceFit maron_pierce_fit(const std::vector<DiagramPoint>& pts, int nboot, std::uint64_t seed) {
  MaronPierceFit r;
  r.phiJ_upper = NAN;
  std::vector<double> phi, eta, sem, w;
  for (const auto& p : pts) {
    if (p.jammed && (std::isnan(r.phiJ_upper) || p.phi < r.phiJ_upper)) r.phiJ_upper = p.phi;
    if (!p.flowing || !(p.eta > 0) || !std::isfinite(p.eta)) continue;
    phi.push_back(p.phi);
    eta.push_back(p.eta);
    sem.push_back(p.eta_sem);
  }
  r.n_points = (int)phi.size();
  std::vector<double> uphi = phi;
  std::sort(uphi.begin(), uphi.end());
  uphi.erase(std::unique(uphi.begin(), uphi.end()), uphi.end());
  if (uphi.size() < 2) { r.note = "fewer than 2 flowing phi at this stress"; return r; }
  // weights 1/var(y), y = eta^-1/2, dy = 0.5 eta^-3/2 d eta; without errors: equal weights
  bool have_err = true;
  for (double s : sem) have_err = have_err && std::isfinite(s) && s > 0;
  for (size_t i = 0; i < eta.size(); ++i) {
    double dy = 0.5 * std::pow(eta[i], -1.5) * sem[i];
    w.push_back(have_err ? 1.0 / (dy * dy) : 1.0);
  }
  r.phiJ = mp_phiJ(phi, eta, w, &r.A);
  if (!std::isfinite(r.phiJ)) { r.note = "eta_r^(-1/2) does not decrease with phi"; return r; }
  r.ok = true;
  if (r.n_points < 3 || !have_err) {
    r.phiJ_err = NAN;
    r.note = r.n_points < 3 ? "2 points: no uncertainty" : "no block errors: no uncertainty";
    return r;
  }
  Rng rng(seed);
  double s1 = 0, s2 = 0;
  int ok = 0;
  std::vector<double> e2(eta.size());
  for (int b = 0; b < nboot; ++b) {
    for (size_t i = 0; i < eta.size(); ++i) e2[i] = eta[i] + sem[i] * rng.normal();
    double v = mp_phiJ(phi, e2, w);
    if (!std::isfinite(v)) continue;
    s1 += v; s2 += v * v; ++ok;
  }
  r.phiJ_err = ok > 1 ? std::sqrt(std::max(0.0, s2 / ok - (s1 / ok) * (s1 / ok))) : NAN;
  r.note = "weighted fit of " + std::to_string(r.n_points) + " points";
  return r;
}

ChiPeakFit chi_peak_fit(const std::vector<DiagramPoint>& pts, int nboot, std::uint64_t seed) {
  ChiPeakFit r;
  std::vector<std::pair<double, size_t>> order;
  for (size_t i = 0; i < pts.size(); ++i)
    if (pts[i].flowing && std::isfinite(pts[i].chi)) order.push_back({pts[i].phi, i});
  std::sort(order.begin(), order.end());
  std::vector<double> phi, chi, err;
  for (auto& [ph, i] : order) { phi.push_back(ph); chi.push_back(pts[i].chi); err.push_back(pts[i].chi_err); }
  std::string why;
  double v = chi_vertex(phi, chi, &why);
  r.note = why;
  if (!std::isfinite(v)) return r;
  r.found = true;
  r.phic = v;
  Rng rng(seed);
  std::vector<double> c2(chi.size());
  double s1 = 0, s2 = 0;
  int ok = 0;
  for (int b = 0; b < nboot; ++b) {
    for (size_t i = 0; i < chi.size(); ++i) c2[i] = chi[i] + (std::isfinite(err[i]) ? err[i] : 0.0) * rng.normal();
    double x = chi_vertex(phi, c2, nullptr);
    if (!std::isfinite(x)) continue;
    s1 += x; s2 += x * x; ++ok;
  }
  r.boot_share = nboot > 0 ? (double)ok / nboot : 0;
  r.phic_err = ok > 1 ? std::sqrt(std::max(0.0, s2 / ok - (s1 / ok) * (s1 / ok))) : NAN;
  return r;
}

DstResult dst_onset(const std::vector<DiagramPoint>& pts) {
  DstResult r;
  std::vector<double> phis, sigmas;
  for (const auto& p : pts) {
    if (!p.flowing) continue;
    if (std::none_of(phis.begin(), phis.end(), [&](double x) { return same(x, p.phi); })) phis.push_back(p.phi);
    if (std::none_of(sigmas.begin(), sigmas.end(), [&](double x) { return same(x, p.sigma); })) sigmas.push_back(p.sigma);
  }
  std::sort(phis.begin(), phis.end());
  std::sort(sigmas.begin(), sigmas.end());
  std::map<size_t, bool> neg;  // point index -> forward slope negative
  for (double ph : phis) {
    std::vector<size_t> at;
    for (size_t i = 0; i < pts.size(); ++i)
      if (pts[i].flowing && same(pts[i].phi, ph)) at.push_back(i);
    std::sort(at.begin(), at.end(), [&](size_t a, size_t b) { return pts[a].sigma < pts[b].sigma; });
    double onset = NAN;
    for (size_t k = 0; k + 1 < at.size(); ++k) {
      if (pts[at[k + 1]].gdot < pts[at[k]].gdot) {
        neg[at[k]] = true;
        if (std::isnan(onset)) onset = pts[at[k]].sigma;
      }
    }
    r.phis.push_back(ph);
    r.onset_sigma.push_back(onset);
  }
  for (double sg : sigmas) {
    double best = NAN;
    for (auto& [i, isneg] : neg)
      if (isneg && same(pts[i].sigma, sg) && (std::isnan(best) || pts[i].phi < best)) best = pts[i].phi;
    r.sigmas.push_back(sg);
    r.line_phi.push_back(best);
  }
  return r;
}

StateDiagram state_diagram(const std::vector<DiagramPoint>& pts, std::uint64_t seed) {
  StateDiagram d;
  for (const auto& p : pts)
    if (std::none_of(d.sigmas.begin(), d.sigmas.end(), [&](double x) { return same(x, p.sigma); }))
      d.sigmas.push_back(p.sigma);
  std::sort(d.sigmas.begin(), d.sigmas.end());
  for (double sg : d.sigmas) {
    std::vector<DiagramPoint> at;
    for (const auto& p : pts)
      if (same(p.sigma, sg)) at.push_back(p);
    d.phiJ.push_back(maron_pierce_fit(at, 500, seed));
    d.phic.push_back(chi_peak_fit(at, 500, seed + 1));
  }
  d.dst = dst_onset(pts);
  return d;
}

}  // namespace lfdem::analysis
