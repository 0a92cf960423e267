// CG solve benchmark: the same IC(0)-preconditioned solve as Kokkos OpenMP regions
// (pcg_solve, a region per row loop), as one host team (pcg_solve_team, kernels/host_team.hpp)
// and on Kokkos::Serial, alternated round by round in one process (the VM's speed drifts over
// minutes; a round is milliseconds), for 2D bidisperse packings at a few N.
//
//   OMP_NUM_THREADS=2 ./perf/bench_cg_team [--sizes 500,2000] [--phi 0.76] [--rounds 200]
//       [--tol 1e-4] [--chunk 250] [--csv bench_cg_team.csv]
//
// Scene as perf/bench_operator.cpp (generate_bidisperse in the Simulation's spatial order,
// tangential lubrication delta 1e-3, dashpots, sd 1). Right-hand side: R_FE:E^, one column (a
// stress-control column solved alone, [solver] columns_apart), zero initial guess, solved to
// --tol; IC(0) in domains of at least --chunk particles ([solver] ic0_chunk). Per round each
// variant solves once; the table gives the median and the quartiles of the solve time over the
// rounds, the iterations (the same for the team and Serial: the same arithmetic) and us per
// iteration.
#include <Kokkos_Core.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>
#include <vector>

#include "kernels/cg.hpp"
#include "kernels/contact.hpp"
#include "kernels/ic0.hpp"
#include "kernels/neighbor_list.hpp"
#include "kernels/resistance.hpp"
#include "perf/bench_util.hpp"

using namespace lfdem;
using lfdem_bench::now;

namespace {
template <class Exec>
struct Problem {
  using Mem = typename Exec::memory_space;
  Particles<Mem> p;
  PairTable<Mem> pt;
  ContactHistory<Mem> hist;
  ResistanceOperator<Exec, 2> R;
  BlockIC0<Exec, 2> M;
  MultiVec<Mem> b, x;
  CGWorkspace<Exec> ws;
  Problem(const InitialConfig& c, int chunk) {
    p = lfdem_bench::particles_from_config<Mem>(c);
    const Box box = lfdem_bench::box_from_config(c);
    NeighborList<Exec, 2> nl(0.5);
    nl.build(p, box, 0.0, pt);
    ContactParams cp;
    hist = make_contact_history<Exec>(pt.npairs, false);
    coulomb_update<Exec, 2>(pt, p, hist, cp);
    R.build(p, pt, hist.state, lfdem_bench::bench_hydro_settings());
    M.set_chunk_rows(chunk);
    if (!M.factor(R)) std::fprintf(stderr, "IC(0) factorisation failed\n");
    const int nr = p.n * 3;
    b = MultiVec<Mem>("b", nr, 1);
    x = MultiVec<Mem>("x", nr, 1);
    R.hydro_rhs(b, 0, false);
    ws.resize(nr, 1);
  }
  // one solve from zero: seconds and the result
  double solve(double tol, bool team, CGResult& res) {
    Kokkos::deep_copy(x, 0.0);
    Kokkos::fence();
    const double t0 = now();
    res = pcg_solve_team<Exec>(IC0PreconditionedOperator<Exec, 2>{R, M}, b, x, 1, tol, 100000, ws, team);
    Kokkos::fence();
    return now() - t0;
  }
};

struct Stats {
  double med, q1, q3;
};
Stats stats(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  auto q = [&](double f) { return v[(size_t)std::min<double>(v.size() - 1, f * (v.size() - 1) + 0.5)]; };
  return {q(0.5), q(0.25), q(0.75)};
}
}  // namespace

int main(int argc, char** argv) {
  std::string sizes = "500,2000", csv = "bench_cg_team.csv";
  double phi = 0.76, tol = 1e-4;
  int rounds = 200, chunk = 250;
  for (int i = 1; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--sizes") && i + 1 < argc) sizes = argv[++i];
    else if (!std::strcmp(argv[i], "--phi") && i + 1 < argc) phi = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--rounds") && i + 1 < argc) rounds = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--tol") && i + 1 < argc) tol = std::atof(argv[++i]);
    else if (!std::strcmp(argv[i], "--chunk") && i + 1 < argc) chunk = std::atoi(argv[++i]);
    else if (!std::strcmp(argv[i], "--csv") && i + 1 < argc) csv = argv[++i];
    else if (argv[i][0] == '-' && argv[i][1] == '-' && std::strncmp(argv[i], "--kokkos", 8) != 0) {
      std::fprintf(stderr, "usage: %s [--sizes a,b] [--phi f] [--rounds r] [--tol t] [--chunk c] [--csv file]\n",
                   argv[0]);
      return 2;
    }
  }
  Kokkos::initialize(argc, argv);
  {
    using D = Kokkos::DefaultHostExecutionSpace;
    using S = Kokkos::Serial;
    FILE* out = std::fopen(csv.c_str(), "w");
    if (out) std::fprintf(out, "N,threads,variant,iterations,median_us,q1_us,q3_us,us_per_iteration\n");
    std::printf("%s with %d threads, phi %.3g, tol %.1g, ic0_chunk %d, %d rounds\n", D::name(), D().concurrency(),
                phi, tol, chunk, rounds);
    std::printf("%6s %-14s %6s %10s %10s %10s %8s\n", "N", "variant", "iter", "median us", "q1", "q3", "us/iter");
    for (const std::string& s : lfdem_bench::split(sizes)) {
      const int N = std::atoi(s.c_str());
      InitialConfig c = generate_bidisperse(2, N, 1.4, 0.5, phi, 1);
      c = reordered(c, spatial_order(c, 2 * 1.4));
      Problem<D> pd(c, chunk);
      Problem<S> ps(c, chunk);
      const char* names[3] = {"kokkos-regions", "team", "serial"};
      std::vector<double> t[3];
      int it[3] = {0, 0, 0};
      for (int r = 0; r < rounds + 5; ++r) {
        for (int v = 0; v < 3; ++v) {
          const int k = (v + r) % 3;  // rotating order
          CGResult res;
          const double dt = k == 2 ? ps.solve(tol, false, res) : pd.solve(tol, k == 1, res);
          it[k] = res.iterations[0];
          if (r >= 5) t[k].push_back(dt * 1e6);  // 5 warm-up rounds
        }
      }
      for (int k = 0; k < 3; ++k) {
        const Stats st = stats(t[k]);
        std::printf("%6d %-14s %6d %10.1f %10.1f %10.1f %8.2f\n", pd.p.n, names[k], it[k], st.med, st.q1, st.q3,
                    st.med / std::max(1, it[k]));
        if (out)
          std::fprintf(out, "%d,%d,%s,%d,%.2f,%.2f,%.2f,%.3f\n", pd.p.n, D().concurrency(), names[k], it[k], st.med,
                       st.q1, st.q3, st.med / std::max(1, it[k]));
      }
    }
    if (out) std::fclose(out);
  }
  Kokkos::finalize();
  return 0;
}
