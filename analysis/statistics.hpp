#pragma once
// Statistics of steady-state time series and of state-point tables, for `lfdem sweep collect`.
// Host only, no Kokkos, no HDF5. Every function is deterministic (bootstraps take a seed).
//
// Conventions: a time series is sampled at equally spaced strains (the observables cadence), so
// plain means over samples are strain averages. Errors are standard errors of the mean from
// contiguous blocks (the samples are correlated over ~0.1 strain; blocks of >= 0.1 strain make
// the block means nearly independent).
#include <cstdint>
#include <string>
#include <vector>

namespace lfdem::analysis {

// Mean and its block standard error: the series is cut into `nblocks` contiguous blocks of equal
// length (the remainder is dropped from the error, not from the mean); sem = std(block means) /
// sqrt(nblocks). With fewer than 2 * nblocks samples, nblocks is reduced (down to 2); with fewer
// than 4 samples sem is NaN. Empty input: mean NaN.
struct MeanErr {
  double mean = 0, sem = 0;
  int n = 0, blocks = 0;
};
MeanErr block_mean(const std::vector<double>& x, int nblocks = 10);

// Is a window of a time series stationary? Two checks, both recorded:
//  * MSER-5 (White 1997): batch means of 5 samples; the truncation d (in batches) minimising
//    sum_{k>=d} (b_k - mean_d)^2 / (n_b - d)^2 over d <= n_b / 2. A large optimal truncation
//    means an initial transient is still inside the window.
//  * Trend test: ordinary least squares of the `nblocks` block means against block mid-strain;
//    z = slope / se(slope), se from the residuals of the block means (nblocks - 2 degrees of
//    freedom).
// stationary = (truncation < 25 % of the window) and |z| < 3.36 (two-sided 1 % for 8 degrees of
// freedom). `note` says which check failed, in words.
struct Stationarity {
  bool tested = false;        // false: too few samples (< 20) to test
  bool stationary = true;
  double mser_truncation = 0;  // strain at which MSER would start the window
  double mser_fraction = 0;    // truncated share of the window
  double trend_slope = 0, trend_se = 0, trend_z = 0;  // d x / d strain
  std::string note;
};
Stationarity stationarity(const std::vector<double>& strain, const std::vector<double>& x,
                          int nblocks = 10);

// chi = N (<m^2> - <m>^2) over frames, and its error from a moving-block bootstrap over frames
// (block length ~ n^(1/3), at least 1; `nboot` resamples, `seed` fixes them).
struct ChiBoot {
  double chi = 0, err = 0;
  int n = 0;
};
ChiBoot chi_bootstrap(const std::vector<double>& m, int N, int nboot = 1000, std::uint64_t seed = 1);

// Small deterministic generator for the bootstraps (splitmix64 -> uniform, normal).
class Rng {
 public:
  explicit Rng(std::uint64_t seed) : s_(seed) {}
  std::uint64_t next();
  double uniform();  // [0, 1)
  double normal();   // standard normal (Box-Muller)
 private:
  std::uint64_t s_;
};

}  // namespace lfdem::analysis
