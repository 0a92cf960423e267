#pragma once
// The scene's parameters as each force term's own parameters: the kernels see only these
// (ContactParams, RepulsionParams), never the whole SimParams.
#include "kernels/contact.hpp"
#include "kernels/repulsion.hpp"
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

inline RepulsionParams repulsion_params(const SimParams& p) {
  RepulsionParams r;
  r.amplitude = p.repulsion;
  r.length = p.repulsive_length;
  r.lub_max_gap = p.lub_max_gap;
  r.lfdem_prefactor = p.repulsion_prefactor_lfdem;
  return r;
}

}  // namespace lfdem
