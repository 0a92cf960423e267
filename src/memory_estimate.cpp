// Memory estimate of a run (see memory_estimate.hpp).
#include "src/memory_estimate.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>

#include "src/core/errors.hpp"

namespace lfdem {

double estimated_run_bytes(const SimParams& p) {
  const int d = p.dim;
  const double r = p.size_ratio, s = p.large_share;
  // mean a^d per particle and the number fraction of large ones (as the generator draws them)
  const double rd = d == 2 ? r * r : r * r * r;
  const double wl = s / rd, ws = 1 - s;
  const double fl = (wl + ws) > 0 ? wl / (wl + ws) : 0;
  const double mean_ad = (1 - fl) + fl * rd;
  // neighbour-list radius: (2 + max_gap) a_max + skin
  const double rs = (2 + p.lub_max_gap) * r + 0.3;
  const double nb = p.phi * std::pow(rs, d) / mean_ad;  // listed neighbours per particle
  // Calibrated on peak resident sizes of the first steps (GCC 12, OpenMP, 1 thread): 2D
  // phi 0.76 N = 2000 / 20000: 27 / 87 MB; 3D phi 0.55 N = 2000 / 8000: 46 / 123 MB, i.e.
  // 3.3 kB (2D) and 12.7 kB (3D) per particle; +25 % for contacts forming later in a run.
  // + the CG guess history since session 15: 2 cg_guess_history vectors of 3 (2D) / 6 doubles
  const double guess = p.cg_guess_history >= 2 ? 2.0 * p.cg_guess_history * (d == 2 ? 3 : 6) * 8 : 0.0;
  const double per_particle = (d == 2 ? 1.5e3 : 3.0e3) + guess;  // state, solver vectors, buffers
  // pair table, history, R and IC(0) blocks (+ 288 B of resistance-function coefficients per
  // pair since session 11, kernels/resistance.hpp)
  const double per_pair = d == 2 ? 688.0 : 1238.0;
  const double base = 32.0 * 1024 * 1024;              // program, Kokkos, HDF5
  return base + 1.25 * (double)p.N * (per_particle + 0.5 * nb * per_pair);
}

long long available_memory_bytes() {
  std::ifstream f("/proc/meminfo");
  std::string key;
  long long v;
  std::string unit;
  while (f >> key >> v) {
    std::getline(f, unit);
    if (key == "MemAvailable:") return v * 1024;
  }
  return -1;
}

std::string format_bytes(double b) {
  char buf[64];
  if (b >= 1024.0 * 1024 * 1024) std::snprintf(buf, sizeof buf, "%.1f GiB", b / (1024.0 * 1024 * 1024));
  else std::snprintf(buf, sizeof buf, "%.0f MiB", b / (1024.0 * 1024));
  return buf;
}

void check_memory(const SimParams& p, const std::string& source) {
  const long long avail = available_memory_bytes();
  if (avail <= 0) return;
  const double need = estimated_run_bytes(p);
  if (need > (double)avail) {
    std::ostringstream o;
    o << source << ": the scene needs about " << format_bytes(need) << " of memory (" << p.dim
      << "D, N = " << p.N << ", phi = " << p.phi << "), but only " << format_bytes((double)avail)
      << " are available (MemAvailable); lower [system].N or run on a larger machine";
    throw InputError(o.str());
  }
}

}  // namespace lfdem
