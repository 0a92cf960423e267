#pragma once
// The scene's [contacts] section as the contact mechanics' own parameters: the kernels see only
// ContactParams, never the whole SimParams. (Terms with their own scene section get their
// values through src/terms.hpp.)
#include "kernels/contact.hpp"
#include "src/params.hpp"

namespace lfdem {

inline ContactParams contact_params(const SimParams& p) {
  ContactParams c;
  c.kn = p.kn;
  c.kt = p.kt;
  c.kr = p.kr;
  c.mu_s = p.mu;
  c.mu_d = p.mu_dynamic < 0 ? p.mu : p.mu_dynamic;
  c.mu_r = p.mu_rolling;
  c.friction = p.friction;
  return c;
}


}  // namespace lfdem
