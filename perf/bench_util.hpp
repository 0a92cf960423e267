#pragma once
// Small helpers shared by the perf/ benchmarks.
#include "kernels/types.hpp"  // Kokkos_Core first
#include "src/initial_config.hpp"
#include <KokkosSparse_spmv.hpp>
#include "src/params.hpp"
#include "src/terms.hpp"
#include "kernels/resistance.hpp"

#include <algorithm>
#include <cmath>

#include <chrono>
#include <string>
#include <vector>

namespace lfdem_bench {
// wall-clock seconds
inline double now() {
  return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}
// mean wall seconds of fn() over reps calls, fenced before the clock starts and after the last
// call (fn launches Kokkos work; a host lambda, not a device one)
template <class F>
double mean_seconds(int reps, F&& fn) {
  Kokkos::fence();
  const double t0 = now();
  for (int r = 0; r < reps; ++r) fn();
  Kokkos::fence();
  return (now() - t0) / reps;
}
// "a,b,c" -> {"a", "b", "c"}
inline std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> v;
  size_t pos = 0;
  while (pos <= s.size()) {
    size_t q = s.find(',', pos);
    v.push_back(s.substr(pos, q == std::string::npos ? std::string::npos : q - pos));
    if (q == std::string::npos) break;
    pos = q + 1;
  }
  return v;
}

// Device particles (positions, radii; zero velocities) and the Lees-Edwards box (offset 0) of a
// configuration, for the benchmarks that drive kernels without a Simulation.
template <class Mem>
lfdem::Particles<Mem> particles_from_config(const lfdem::InitialConfig& c) {
  return lfdem::upload_particles<Mem>(c.n(), c.pos.data(), c.radius.data());
}
// the operator benchmarks' hydrodynamics: tangential lubrication delta = 1e-3, sd = 1,
// dashpots c_n = 40, c_t = ln(1/delta)
inline lfdem::HydroSettings bench_hydro_settings() {
  lfdem::HydroSettings hs;
  hs.lub_model = 2;
  hs.delta = 1e-3;
  hs.sd = 1.0;
  hs.dash_cn = 40;
  hs.dash_ct = std::log(1e3);
  return hs;
}
inline lfdem::Box box_from_config(const lfdem::InitialConfig& c) {
  lfdem::Box box;
  box.lx = c.lx;
  box.ly = c.dim == 3 ? c.ly : 0.0;
  box.lz = c.lz;
  box.twod = c.dim == 2;
  return box;
}

// The benchmarks' systems: the seed's 2D system (SimParams defaults), or in 3D the parameters
// of scenes/bulk-3d.toml (phi 0.56, sigma/sigma0 50, mu 1, t_n 2e-3, lambda 0.02).
inline lfdem::SimParams bench_params(int dim, int N) {
  lfdem::SimParams p;
  p.dim = dim;
  p.N = N;
  if (dim == 3) {
    p.phi = 0.56;
    p.control_value = 50;
    p.mu = 1;
    p.contact_relaxation_time = 2e-3;
    lfdem::set_term_value(p, "repulsion", "length", 0.02);
  }
  return p;
}

// The operator R assembled as a KokkosSparse::CrsMatrix (t_asm: its wall time) and z = A x
// timed (t_spmv: mean of reps). Returns A.
template <class Op, class V>
auto assemble_and_time_spmv(const Op& R, const V& x, const V& z, int reps, double& t_asm, double& t_spmv) {
  const double t0 = now();
  auto A = R.assemble();
  Kokkos::fence();
  t_asm = now() - t0;
  KokkosSparse::spmv("N", 1.0, A, x, 0.0, z);
  t_spmv = mean_seconds(reps, [&] { KokkosSparse::spmv("N", 1.0, A, x, 0.0, z); });
  return A;
}

// The largest |y - z| over the first ncols columns of two solve vectors, and the largest |y|.
template <class V>
void max_difference(const V& y, const V& z, int ncols, double& diff, double& max_y) {
  auto hy = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), y);
  auto hz = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), z);
  diff = max_y = 0;
  for (size_t r = 0; r < hy.extent(0); ++r)
    for (int k = 0; k < ncols; ++k) {
      diff = std::max(diff, std::fabs(hy(r, k) - hz(r, k)));
      max_y = std::max(max_y, std::fabs(hy(r, k)));
    }
}
}  // namespace lfdem_bench
