// Run progress on stderr.
#include "src/progress.hpp"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace lfdem {

std::string format_duration(double s) {
  char b[64];
  if (!std::isfinite(s) || s < 0) return "?";
  if (s < 60) std::snprintf(b, sizeof b, "%.1fs", s);
  else if (s < 3600) std::snprintf(b, sizeof b, "%dm%02ds", (int)(s / 60), (int)std::fmod(s, 60));
  else std::snprintf(b, sizeof b, "%dh%02dm%02ds", (int)(s / 3600), (int)std::fmod(s / 60, 60),
                     (int)std::fmod(s, 60));
  return b;
}

Progress::Progress(double strain_begin, double strain_end, bool quiet, int tty, std::FILE* out)
    : begin_(strain_begin), end_(strain_end), quiet_(quiet), out_(out) {
  tty_ = tty < 0 ? ::isatty(::fileno(out)) != 0 : tty != 0;
  t0_ = last_ = std::chrono::steady_clock::now();
  next_plain_ = 0.1;
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0_).count();
}

std::string Progress::format_line(double strain, long steps, const Observables& o) const {
  double span = end_ - begin_;
  double frac = span > 0 ? (strain - begin_) / span : 1.0;
  frac = std::min(1.0, std::max(0.0, frac));
  double el = elapsed_s();
  double eta = frac > 0 ? el * (1 - frac) / frac : NAN;
  if (samples_.size() >= 2) {  // the recent rate (see samples_)
    const auto& a = samples_.front();
    double dt = el - a.first, ds = strain - a.second;
    if (dt > 1.0 && ds > 0) eta = (end_ - strain) * dt / ds;
  }
  char b[256];
  std::snprintf(b, sizeof b,
                "strain %.4f / %.4g (%5.1f%%)  ETA %s  eta_r %.4g  gdot %.4g  dt %.3g  CG %d  "
                "steps %ld",
                strain, end_, 100 * frac, frac > 0 ? format_duration(eta).c_str() : "?",
                o.viscosity, o.shear_rate, o.dt, o.cg_iterations, steps);
  return b;
}

void Progress::sample(double strain) {
  double el = elapsed_s();
  if (samples_.empty() || el - samples_.back().first >= 0.25) samples_.push_back({el, strain});
  const double window = std::max(5.0, 0.25 * el);
  while (samples_.size() > 2 && samples_[1].first < el - window) samples_.pop_front();
}

void Progress::update(double strain, long steps, const Observables& o) {
  if (quiet_) return;
  sample(strain);
  auto now = std::chrono::steady_clock::now();
  double span = end_ - begin_;
  double frac = span > 0 ? (strain - begin_) / span : 1.0;
  if (tty_) {
    if (std::chrono::duration<double>(now - last_).count() < 0.2 && frac < 1.0) return;
    std::fprintf(out_, "\r\033[K%s", format_line(strain, steps, o).c_str());
    std::fflush(out_);
    line_open_ = true;
    last_ = now;
  } else {
    bool due_frac = frac + 1e-12 >= next_plain_;
    bool due_time = std::chrono::duration<double>(now - last_).count() >= 60.0;
    if (!due_frac && !due_time) return;
    std::fprintf(out_, "%s\n", format_line(strain, steps, o).c_str());
    std::fflush(out_);
    while (next_plain_ <= frac + 1e-12) next_plain_ += 0.1;
    last_ = now;
  }
}

void Progress::message(const std::string& text) {
  if (line_open_) { std::fprintf(out_, "\r\033[K"); line_open_ = false; }
  std::fprintf(out_, "%s\n", text.c_str());
  std::fflush(out_);
}

void Progress::finish() {
  if (line_open_) { std::fprintf(out_, "\n"); line_open_ = false; std::fflush(out_); }
}

}  // namespace lfdem
