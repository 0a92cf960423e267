#pragma once
// Progress report of a run on stderr: on a terminal one refreshing line (strain, percent, ETA
// from the recent strain rate,
// eta_r, gammadot, dt, CG iterations); otherwise a plain line every 10% of the run or every
// minute; nothing with quiet. The final summary is printed by the run loop with summary().
#include <chrono>
#include <cstdio>
#include <deque>
#include <utility>
#include <string>

#include "src/core/frame.hpp"

namespace lfdem {

class Progress {
 public:
  // strain_begin/end: the span this process runs (for percent and ETA). `tty` < 0: detect
  // with isatty(fileno(out)).
  Progress(double strain_begin, double strain_end, bool quiet, int tty = -1,
           std::FILE* out = stderr);
  // After a step: the current strain, the step count and the observables of the state.
  void update(double strain, long steps, const Observables& o);
  // Print a message on its own line (clears the refreshing line first).
  void message(const std::string& text);
  // Ends the refreshing line.
  void finish();
  double elapsed_s() const;
  bool tty() const { return tty_; }
  // The line update() prints, exposed for tests.
  std::string format_line(double strain, long steps, const Observables& o) const;

 private:
  double begin_, end_;
  bool quiet_, tty_;
  std::FILE* out_;
  std::chrono::steady_clock::time_point t0_, last_;
  double next_plain_ = 0;
  bool line_open_ = false;
  // recent (elapsed s, strain) samples: the ETA uses the rate over the last quarter of the
  // elapsed time (at least 5 s), not the start-up transient, whose steps are faster or slower
  std::deque<std::pair<double, double>> samples_;
  void sample(double strain);
};

// "1h02m03s", "4m05s", "6.2s"
std::string format_duration(double seconds);

}  // namespace lfdem
