// The registered force terms' scene sections and values (src/terms.hpp).
#include "src/terms.hpp"

#include "kernels/terms/term_list.hpp"
#include "src/core/errors.hpp"

namespace lfdem {

const std::vector<TermSection>& registered_term_sections() {
  static const std::vector<TermSection> s = [] {
    std::vector<TermSection> v;
#define LFDEM_TERM_SECTION_(Name) v.push_back(Name##Info::section());
    LFDEM_PAIR_TERMS(LFDEM_TERM_SECTION_)
#undef LFDEM_TERM_SECTION_
    return v;
  }();
  return s;
}

namespace {
const TermKey& find_term_key(const std::string& section, const std::string& key) {
  for (const auto& s : registered_term_sections())
    if (s.section == section)
      for (const auto& k : s.keys)
        if (k.key == key) return k;
  throw InputError("no force term key [" + section + "]." + key);
}
}  // namespace

double term_value(const SimParams& p, const std::string& section, const std::string& key) {
  const TermKey& k = find_term_key(section, key);
  auto it = p.term_values.find(section + "." + key);
  return it == p.term_values.end() ? k.def : it->second;
}

void set_term_value(SimParams& p, const std::string& section, const std::string& key, double v) {
  find_term_key(section, key);
  p.term_values[section + "." + key] = v;
}

TermValues term_values(const SimParams& p, const TermSection& s, double force_divisor) {
  TermValues v;
  for (const auto& k : s.keys) {
    const double x = term_value(p, s.section, k.key);
    v[k.key] = k.force_unit ? x / force_divisor : x;
  }
  return v;
}

}  // namespace lfdem
