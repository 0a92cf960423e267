#pragma once
// OpenMP environment defaults for the commands that start Kokkos (run, analyze, rigidity),
// applied at the very start of main() when the user set none:
//   OMP_PROC_BIND=false      Kokkos otherwise prints a binding warning on stdout (libgomp does
//                            not bind by default either, so this changes no placement)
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

}  // namespace lfdem
