#pragma once
// The scene sections of the registered force terms (kernels/terms/term_list.hpp) and their
// values in SimParams. Kokkos-free (used by the scene parser).
#include <string>
#include <vector>

#include "kernels/terms/term_section.hpp"
#include "src/params.hpp"

namespace lfdem {

// Every registered term's section, in list order.
const std::vector<TermSection>& registered_term_sections();
// The key's value in p (the scene's, or the key's default); InputError for an unknown key.
double term_value(const SimParams& p, const std::string& section, const std::string& key);
void set_term_value(SimParams& p, const std::string& section, const std::string& key, double v);
// A section's values for its term: force_unit keys / force_divisor (X = gammadot/gammadot0
// under rate control, where the internal force unit is F_H = X F_R).
TermValues term_values(const SimParams& p, const TermSection& s, double force_divisor = 1.0);

}  // namespace lfdem
