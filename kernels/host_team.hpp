#pragma once
// One OpenMP region for a whole CG solve: the host threads run the solver's code side by side
// (SPMD), each on its own share of the rows, synchronised by a spin barrier after each row loop.
//
// PUBLIC API:
//   HostTeam* current_host_team()   the team of this thread inside run_host_team, else nullptr
//   int host_team_rank()            this thread's rank in it (0 outside)
//   run_host_team(T, f)             f() on T OpenMP threads at once, each a member of one team;
//                                   returns when every member has returned. Call it from the
//                                   host thread outside any Kokkos region, with code whose
//                                   row loops are for_rows / reduce_rows (kernels/row_reduce.hpp)
//                                   and which every member runs with the same arguments, so
//                                   that all members reach the same loops in the same order:
//                                   control flow may depend only on the loops' reduced values,
//                                   which every member receives identically. Nothing inside
//                                   may allocate Views or call Kokkos dispatch directly, and
//                                   nothing may throw after the first loop (a member that left
//                                   would leave the others at the barrier). View copies made
//                                   inside are untracked (no reference counts: the members'
//                                   copies of the same Views would otherwise contend on them).
//   HostTeam::barrier(me)            member me waits for all (spins, then yields: a member
//                                   descheduled on a shared machine does not stall the others
//                                   for a whole time slice each)
//   HostTeam::row_range(me, n, b, e)   member me's rows [b, e) of a loop over n rows
//   HostTeam::chunk_range(me, items, b, e)  its 64-row chunks of a reduction (row_reduce.hpp)
//   HostTeam::partials(me, count)    the shared buffer of this reduction's per-chunk partial
//                                   sums (two buffers used in turn, so one barrier per
//                                   reduction suffices)
// In a team, for_rows(label, n, f) runs the member's rows and then the barrier; reduce_rows
// runs its chunks, stores each chunk's partial sums, waits, and every member adds all chunks'
// partials in chunk order: exactly Kokkos::Serial's arithmetic (reduce_rows on Serial adds the
// same chunk partials in the same order), whatever the number of members.
// Why: a CG iteration at N = 500 is 20-30 us of work in ~6 row loops; as Kokkos OpenMP regions
// each costs a fork and a join (0.6-1.4 us measured here with GOMP spinning, more with Kokkos'
// reductions, ~0.1 ms with passive waiting), and at N = 500 two threads gained nothing on CG;
// inside one region a loop costs one barrier (this one 0.07-0.09 us with the VM's two vCPUs
// close, an OpenMP barrier 0.26-0.6 us: perf/bench_threads, perf/README.md "Session 16").
#include "kernels/compat.hpp"

#include <atomic>
#include <cstdlib>
#include <exception>
#include <memory>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif
#include <sched.h>

namespace lfdem {

class HostTeam {
 public:
  explicit HostTeam(int nthreads)
      : n_(nthreads > 0 ? nthreads : 1), spins_(spin_limit(n_)), sense_local_(64 * n_, 0), turn_(64 * n_, 0) {}
  int size() const { return n_; }

  void barrier(int me) {
    if (n_ == 1) return;
    int& mine = sense_local_[64 * me];  // one cache line per member
    const int s = 1 - mine;
    mine = s;
    if (count_.fetch_add(1, std::memory_order_acq_rel) == n_ - 1) {
      count_.store(0, std::memory_order_relaxed);
      sense_.store(s, std::memory_order_release);
    } else {
      int spins = 0;
      while (sense_.load(std::memory_order_acquire) != s) {
        if (++spins < spins_) {
          relax();
        } else {
          sched_yield();
        }
      }
    }
  }
  // [b, e) of n rows for member me: contiguous, in rank order; small loops (fewer rows than
  // 64 per member, e.g. one item per IC(0) domain) split row by row
  void row_range(int me, int n, int& b, int& e) const {
    constexpr int CH = 64;
    if (n < CH * n_) {
      b = (int)((long long)n * me / n_);
      e = (int)((long long)n * (me + 1) / n_);
      return;
    }
    const int items = (n + CH - 1) / CH;
    int cb, ce;
    chunk_range(me, items, cb, ce);
    b = cb * CH;
    e = ce * CH < n ? ce * CH : n;
  }
  void chunk_range(int me, int items, int& b, int& e) const {
    b = (int)((long long)items * me / n_);
    e = (int)((long long)items * (me + 1) / n_);
  }
  // This reduction's buffer of count doubles. Every member calls it once per reduction (the
  // same count): the buffers alternate, and one that is too small is grown by member 0
  // between two barriers.
  double* partials(int me, int count) {
    int& turn = turn_[64 * me];
    std::vector<double>& buf = buf_[turn];
    turn = 1 - turn;
    if ((int)buf.size() < count) {
      barrier(me);
      if (me == 0) buf.resize(2 * count);
      barrier(me);
    }
    return buf.data();
  }

 private:
  // Pauses before a waiting member yields: 20000 (~50-100 us) where every member has a CPU of
  // its own; 50 where the team has more members than the process has CPUs or passive waiting
  // was asked (OMP_WAIT_POLICY=passive, which lfdem's defaults choose on a busy machine:
  // src/omp_env.hpp), since there a spinning member holds the CPU the one it waits for needs
  // (4 threads on 2 cores: the openmp4 tests ran 2-3x longer with 20000)
  static int spin_limit(int members) {
    int cpus = 0;
#ifdef CPU_COUNT
    cpu_set_t s;
    if (sched_getaffinity(0, sizeof s, &s) == 0) cpus = CPU_COUNT(&s);
#endif
    const char* w = std::getenv("OMP_WAIT_POLICY");
    const bool passive = w && (w[0] == 'p' || w[0] == 'P');
    return (cpus > 0 && members > cpus) || passive ? 50 : 20000;
  }
  static void relax() {
    // inline asm rather than a compiler builtin: nvcc's front end parses this host code too
#if defined(__x86_64__) || defined(__i386__)
    __asm__ __volatile__("pause");
#elif defined(__aarch64__)
    __asm__ __volatile__("yield");
#endif
  }
  int n_;
  int spins_;
  alignas(64) std::atomic<int> count_{0};
  alignas(64) std::atomic<int> sense_{0};
  std::vector<int> sense_local_;
  std::vector<int> turn_;  // per member: which buffer its next reduction uses
  std::vector<double> buf_[2];
};

namespace host_team_detail {
struct Ctx {
  HostTeam* team = nullptr;
  int rank = 0;
};
inline Ctx& ctx() {
  static thread_local Ctx c;
  return c;
}
}  // namespace host_team_detail

inline HostTeam* current_host_team() { return host_team_detail::ctx().team; }
inline int host_team_rank() { return host_team_detail::ctx().rank; }

template <class F>
void run_host_team(int nthreads, const F& f) {
  // f() as member `rank` of team t, its View copies untracked; an exception is kept for the caller
  auto member = [&f](HostTeam& t, int rank, std::exception_ptr& err) {
    host_team_detail::Ctx& c = host_team_detail::ctx();
    const host_team_detail::Ctx was = c;
    c.team = &t;
    c.rank = rank;
    kx::view_tracking(false);
    try {
      f();
    } catch (...) {
      err = std::current_exception();
    }
    kx::view_tracking(true);
    c = was;
  };
#ifdef _OPENMP
  if (nthreads > 1) {
    // the calling thread's team of the last call, kept (its reduction buffers are sized once):
    // every member leaves a barrier with the same state, so a finished team can run again
    static thread_local std::unique_ptr<HostTeam> cached;
    std::unique_ptr<HostTeam>& team = cached;  // the caller's (a thread_local named inside the
                                               // region would be each thread's own)
    std::vector<std::exception_ptr> err;
#pragma omp parallel num_threads(nthreads)
    {
      // the team is the threads granted (OMP_THREAD_LIMIT or nesting may give fewer)
#pragma omp single
      {
        if (!team || team->size() != omp_get_num_threads()) team = std::make_unique<HostTeam>(omp_get_num_threads());
        err.resize(omp_get_num_threads());
      }
      const int me = omp_get_thread_num();
      member(*team, me, err[me]);
    }
    for (auto& e : err)
      if (e) std::rethrow_exception(e);
    return;
  }
#endif
  (void)nthreads;
  HostTeam one(1);
  std::exception_ptr err;
  member(one, 0, err);
  if (err) std::rethrow_exception(err);
}

}  // namespace lfdem
