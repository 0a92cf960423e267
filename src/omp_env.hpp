#pragma once
// OpenMP environment defaults for the commands that start Kokkos (run, analyze, rigidity),
// applied at the very start of main() when the user set none:
//   OMP_PROC_BIND=false      Kokkos otherwise prints a binding warning on stdout (libgomp does
//                            not bind by default either, so this changes no placement)
//   OMP_NUM_THREADS=free     when the user chose no thread count and other runnable work holds
//                            cores at start: the free cores only (omp_free_core_threads). On
//                            the 2-core VM with one competing process, N = 2000: 2 threads
//                            3.3 ms/step (passive) against 2.4 on the free core, 1.75 alone
//                            (perf/README.md "Shared machines").
//                            `lfdem run` left with one free core instead keeps every thread,
//                            steps on one (Serial) and goes on to all once the cores are free
//                            ([run] adapt_threads, src/contention.hpp): LFDEM_OMP_START_SINGLE=1
//                            tells it; LFDEM_OMP_THREADS_AUTO=1 says no count was chosen.
//   OMP_WAIT_POLICY=passive  only when the machine is oversubscribed at start (see
//                            omp_oversubscribed): threads waiting at the end of a parallel
//                            region then sleep at once instead of spinning. With a competing
//                            process on one of the cores, each of the many short regions per
//                            CG iteration otherwise waits for a descheduled spinning thread:
//                            perf/oversubscribed.sh measured 86-504 ms/step spinning vs
//                            2.4-32 ms/step passive (N = 500, 2 threads, loaded 2-core VM).
// libgomp reads its environment when the library is loaded, before main(): setenv() alone is
// too late for OMP_WAIT_POLICY, so the process re-executes itself once (/proc/self/exe, same
// argv and pid) with the variable set; LFDEM_OMP_ENV=1 marks the second start.
// LFDEM_OMP_ENV=0 (any value other than "passive") set by the user disables all of this;
// LFDEM_OMP_ENV=passive forces the passive policy (and the re-exec) whatever the load.
namespace lfdem {

// Call first thing in main(). May not return (execv); on any failure it carries on as is.
void apply_omp_env_defaults(int argc, char** argv);

// The decision: other runnable work (runnable tasks now, the median of a few samples; not
// the lagging 1-minute load average) plus our threads exceeds the cores we may run on by more
// than half a core.
bool omp_oversubscribed(double load1, int threads, int cpus);

// The thread count when the user chose none: the cores not taken by other runnable work at
// start (`other`, rounded), at least 1. With it OMP_NUM_THREADS is set for the re-exec and
// LFDEM_OMP_FREE_CORES says why (`lfdem run` prints it).
int omp_free_core_threads(double other, int cpus);

}  // namespace lfdem
