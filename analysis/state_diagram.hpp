#pragma once
// The lines of the state diagram over (phi, sigma/sigma0), from a table of stress-controlled
// state points (`lfdem sweep collect`). Host only; deterministic (bootstraps take a seed).
//
//  * phi_J(sigma): Maron-Pierce, eta_r = A (1 - phi/phi_J)^-2, i.e. eta_r^(-1/2) linear in phi;
//    a weighted straight-line fit of y = eta_r^(-1/2) against phi at fixed sigma (weights from the
//    block errors of eta_r propagated to y), phi_J = -intercept/slope, A = intercept^-2. The
//    uncertainty of phi_J is the standard deviation over a parametric bootstrap (each eta_r drawn
//    from a normal with its block error). Needs >= 3 flowing points (2 give phi_J without error).
//    Points that shear-jammed are not fitted; the smallest jammed phi bounds phi_J from above.
//  * DST onset (the paper's rule): at each phi, states sorted by sigma; the onset is the first
//    sigma_i with <gammadot>(sigma_{i+1}) < <gammadot>(sigma_i). The line drawn in the diagram is,
//    at each stress, the smallest phi whose forward slope d<gammadot>/dsigma there is negative.
//  * phi_c(sigma): the peak of chi_rig at fixed sigma, as the vertex of the parabola through the
//    three largest chi_rig points. Reported only for an interior peak: the largest chi_rig is
//    not at the smallest or largest phi of that stress, the parabola is concave and its vertex
//    lies within the three points' phi range. Otherwise "no peak in range" (with the reason).
//    The uncertainty is the standard deviation of the vertex over a parametric bootstrap of the
//    chi_rig values (normal with their bootstrap errors), over the resamples that still have an
//    interior peak; the share of such resamples is reported.
#include <cstdint>
#include <string>
#include <vector>

namespace lfdem::analysis {

struct DiagramPoint {
  double phi = 0, sigma = 0;
  double eta = 0, eta_sem = 0;    // eta_r and its block error
  double gdot = 0, gdot_sem = 0;  // <gammadot>
  double chi = 0, chi_err = 0;    // chi_rig (NaN if not analysed / 3D)
  bool flowing = true;            // false: shear-jammed or not finished (not used in fits)
  bool jammed = false;
};

struct MaronPierceFit {
  bool ok = false;
  double phiJ = 0, phiJ_err = 0, A = 0;
  int n_points = 0;
  double phiJ_upper = 0;  // smallest jammed phi at this stress (NaN if none)
  std::string note;
};
MaronPierceFit maron_pierce_fit(const std::vector<DiagramPoint>& at_sigma, int nboot = 500,
                                std::uint64_t seed = 1);

struct ChiPeakFit {
  bool found = false;
  double phic = 0, phic_err = 0;
  double boot_share = 0;  // share of bootstrap resamples with an interior peak
  std::string note;       // "parabola through phi = a, b, c" or "no peak in range: ..."
};
ChiPeakFit chi_peak_fit(const std::vector<DiagramPoint>& at_sigma, int nboot = 500,
                        std::uint64_t seed = 1);

struct DstResult {
  // per phi: sigma of the onset (NaN: no decrease of <gammadot> with sigma at that phi)
  std::vector<double> phis, onset_sigma;
  // per sigma: smallest phi with d<gammadot>/dsigma < 0 towards the next stress (NaN: none)
  std::vector<double> sigmas, line_phi;
};
DstResult dst_onset(const std::vector<DiagramPoint>& points);

struct StateDiagram {
  std::vector<double> sigmas;  // ascending
  std::vector<MaronPierceFit> phiJ;
  std::vector<ChiPeakFit> phic;
  DstResult dst;
};
// Groups the points by sigma (relative tolerance 1e-9) and fits every line.
StateDiagram state_diagram(const std::vector<DiagramPoint>& points, std::uint64_t seed = 1);

}  // namespace lfdem::analysis
