#pragma once
// The rigidity case format (shared/cases/rigidity/FORMAT.md): reader, report (the quantities of
// the EXP and KNB lines under the same key names), text/JSON output and comparison with the
// expected values (labels as partitions, windings as lattices).
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "analysis/network.hpp"

namespace lfdem::analysis {

struct RigidityCase {
  std::string path;
  Network net;  // ncons = t (2 non-sliding, 1 sliding); geometry when BOX and all X present
  bool has_box = false;
  using Lines = std::vector<std::pair<std::string, std::vector<std::string>>>;
  Lines exp;                        // EXP key values (file order)
  std::map<int, Lines> knb;         // KNB k key values (file order; `winding` may repeat)
};

// Throws std::runtime_error naming the file, line and problem.
RigidityCase read_rigidity_case(const std::string& path);
RigidityCase parse_rigidity_case(const std::string& text, const std::string& name = "<string>");

struct RigidityReport {
  struct Item { std::string key; std::vector<long long> v; };
  struct Winding { int cid; std::vector<IVec> basis; };
  std::vector<Item> exp;
  std::map<int, std::vector<Item>> knb;
  std::map<int, std::vector<Winding>> windings;
  const Item* find(const std::string& key) const;
  const Item* find(int k, const std::string& key) const;
};

RigidityReport rigidity_report(const Network& net, const std::vector<int>& ks = {2, 3, 4});
// Lines "EXP key v..." / "KNB k key v..." / "KNB k winding cid a b [0 d]" (the case syntax).
std::string report_text(const RigidityReport& r);
// One object: EXP keys at top level, "knb": {"2": {...}, ...}; windings as
// "winding": [{"cluster": cid, "basis": [[a,b],[0,d]]}, ...].
std::string report_json(const RigidityReport& r);

// Compares every expected EXP/KNB value of the case; returns the list of mismatches (empty = ok).
std::vector<std::string> compare_with_expected(const RigidityCase& c, const RigidityReport& r);

}  // namespace lfdem::analysis
