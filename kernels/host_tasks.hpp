#pragma once
// A few independent host tasks side by side, each on its own thread, with their kernels run
// inline: the two stress-control columns of a solve (docs/physics.md §7, "Columns apart").
//
// PUBLIC API:
//   inline_dispatch()       true on a thread inside run_host_tasks: the row loops of
//                           kernels/row_reduce.hpp (reduce_rows, for_rows) then run as plain
//                           loops on that thread, in the order Kokkos::Serial runs them, so a
//                           task touches no Kokkos dispatch state (Kokkos 3.4's OpenMP and
//                           Serial reductions use one shared buffer and may not be called from
//                           two threads at once).
//   host_task_threads()     threads run_host_tasks can use (1 without OpenMP).
//   run_host_tasks(n, f)    f(t) for t = 0 .. n-1, one OpenMP thread per task (fewer threads:
//                           round robin); returns when all are done. An exception thrown by a
//                           task is rethrown here (the first task's first), after every task
//                           has ended. Call it from the host thread only, outside any Kokkos
//                           parallel region, and only with kernels whose Exec is host-accessible.
// Why: a step at N = 500 is ~80 short kernels; Kokkos regions over two threads cost more than
// their work there (perf/README.md "Small systems on one thread"), while the two columns'
// CG solves need no synchronisation at all until both are done: one fork and one join per
// solve instead of ~6 per CG iteration.
#include <exception>
#include <vector>
#ifdef _OPENMP
#include <omp.h>
#endif

namespace lfdem {

namespace host_tasks_detail {
inline bool& inline_flag() {
  static thread_local bool f = false;
  return f;
}
}  // namespace host_tasks_detail

inline bool inline_dispatch() { return host_tasks_detail::inline_flag(); }

inline int host_task_threads() {
#ifdef _OPENMP
  return omp_get_max_threads();
#else
  return 1;
#endif
}

template <class F>
void run_host_tasks(int n, const F& f) {
  std::vector<std::exception_ptr> err(n > 0 ? n : 0);
  auto task = [&](int t) {
    bool& flag = host_tasks_detail::inline_flag();
    const bool was = flag;
    flag = true;
    try {
      f(t);
    } catch (...) {
      err[t] = std::current_exception();
    }
    flag = was;
  };
#ifdef _OPENMP
#pragma omp parallel num_threads(n)
  {
    const int nt = omp_get_num_threads(), me = omp_get_thread_num();
    for (int t = me; t < n; t += nt) task(t);
  }
#else
  for (int t = 0; t < n; ++t) task(t);
#endif
  for (auto& e : err)
    if (e) std::rethrow_exception(e);
}

}  // namespace lfdem
