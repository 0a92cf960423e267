#pragma once
// The stress groups: where each part of the particle stress is booked (docs/interfaces.md,
// "Stress groups"). A force term names its group (kernels/terms/pair_term.hpp); the stress sums
// (kernels/stress.hpp) accumulate per group; the observables registry writes
// stress_<group>_<component> after the total (Observables::stress[0]) in this order. A new group
// is one entry here. Kokkos-free: used by the engine, the I/O layer and the analyses.
namespace lfdem {

enum StressGroup : int { GroupContact = 0, GroupHydro = 1, GroupRepulsive = 2, GroupDashpot = 3 };
constexpr int kNumStressGroups = 4;

// The group's name in outputs (stress_<name>_xz, viscosity_<name>).
inline const char* stress_group_name(int g) {
  constexpr const char* names[kNumStressGroups] = {"contact", "hydro", "repulsive", "dashpot"};
  return g >= 0 && g < kNumStressGroups ? names[g] : "?";
}

}  // namespace lfdem
