#pragma once
// OpenMP environment defaults for the commands that start Kokkos (run, analyze, rigidity),
// applied at the very start of main() when the user set none:
//   OMP_PROC_BIND=false    (Kokkos otherwise prints a binding warning on stdout; libgomp
//                           does not bind by default either, so this changes no placement)
//   OMP_WAIT_POLICY=passive  threads waiting at the end of a parallel region sleep at once
//                           instead of spinning: on a shared machine (another process on a
//                           core), many short regions per CG iteration otherwise each wait
//                           for a descheduled spinning thread (perf/oversubscribed.sh).
// libgomp reads its environment when the library is loaded, before main(): setenv() alone
// would be too late for OMP_WAIT_POLICY, so the process re-executes itself once
// (/proc/self/exe, same argv, same pid) with the variables set; LFDEM_OMP_ENV=1 marks the
// second start. LFDEM_OMP_ENV=0 (or any value) set by the user disables all of this.
namespace lfdem {

// Call first thing in main(). May not return (execv); on any failure it carries on as is.
void apply_omp_env_defaults(int argc, char** argv);

}  // namespace lfdem
