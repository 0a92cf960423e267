#pragma once
// A force term's own scene section: its keys, each with default, allowed range and meaning.
// The scene parser, the resolved-scene writer and `lfdem scene --keys` read these (through
// src/terms.hpp), so a term's parameters are declared once, in the term's file. Kokkos-free:
// the scene parser is compiled without the device compiler.
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

namespace lfdem {

struct TermKey {
  std::string key;
  double def = 0;                      // default
  double lo = 0, hi = 0;               // allowed range
  bool lo_open = false, hi_open = false;  // strict bounds
  bool force_unit = false;  // a force or stiffness in F_R units: / (gammadot/gammadot0) under rate control
  std::string doc;          // one line for `lfdem scene --keys`
};

struct TermSection {
  std::string section;  // [section] of the scene
  std::vector<TermKey> keys;
};

// A section's values as the term receives them, in internal units: key -> value.
using TermValues = std::map<std::string, double>;
inline double term_get(const TermValues& v, const std::string& k) {
  auto it = v.find(k);
  if (it == v.end()) throw std::logic_error("force term: no value for key " + k);
  return it->second;
}

// What every term may need from the rest of the scene: the cut-off of the listed pairs and
// the convention switches of [conventions] (docs/physics.md §11).
struct TermContext {
  double lub_max_gap = 0.5;              // pairs are listed up to this reduced gap (pair_in_range)
  bool repulsion_prefactor_lfdem = false;
};

}  // namespace lfdem
