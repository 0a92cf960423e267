#pragma once
// Everything needed to continue a run bit-identically, as named arrays; I/O writes each entry
// as one HDF5 dataset (src/checkpoint.*). Kokkos-free: the driver and the force terms (their
// per-pair history) fill and read it.
#include <map>
#include <string>
#include <vector>

#include "src/core/errors.hpp"

namespace lfdem {

struct RestartState {
  std::map<std::string, std::vector<double>> reals;
  std::map<std::string, std::vector<long long>> ints;
};

// An entry of a restart state; InputError naming it when the state lacks it.
inline const std::vector<long long>& state_ints(const RestartState& s, const char* k) {
  auto it = s.ints.find(k);
  if (it == s.ints.end()) throw InputError(std::string("restart state: missing integer entry ") + k);
  return it->second;
}
inline const std::vector<double>& state_reals(const RestartState& s, const char* k) {
  auto it = s.reals.find(k);
  if (it == s.reals.end()) throw InputError(std::string("restart state: missing real entry ") + k);
  return it->second;
}

}  // namespace lfdem
