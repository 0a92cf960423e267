#pragma once
// The pair force terms of a run, in evaluation order: the contact springs (every run), then
// the registered terms of kernels/terms/term_list.hpp, each built from its scene section.
#include <memory>
#include <vector>

#include "kernels/terms/contact_springs.hpp"
#include "kernels/terms/term_list.hpp"
#include "src/term_params.hpp"
#include "src/terms.hpp"

namespace lfdem {

template <class Exec, int DIM>
using PairTermList = std::vector<std::unique_ptr<PairForceTerm<Exec, DIM>>>;

// p: the scene (input units); q: its parameters in internal units; force_divisor: X under rate
// control (internal force unit F_H = X F_R), 1 under stress control.
template <class Exec, int DIM>
PairTermList<Exec, DIM> make_pair_terms(const SimParams& p, const SimParams& q, double force_divisor) {
  PairTermList<Exec, DIM> t;
  t.emplace_back(new ContactSpringsTerm<Exec, DIM>(contact_params(q), contact_params(p)));
  TermContext c;
  c.lub_max_gap = q.lub_max_gap;
  c.repulsion_prefactor_lfdem = q.repulsion_prefactor_lfdem;
  const auto& sections = registered_term_sections();
  size_t i = 0;
#define LFDEM_MAKE_TERM_(Name)                                                                    \
  {                                                                                               \
    const TermSection& s = sections.at(i++);                                                      \
    t.emplace_back(new Name##Term<Exec, DIM>(term_values(q, s, force_divisor), c, term_values(p, s))); \
  }
  LFDEM_PAIR_TERMS(LFDEM_MAKE_TERM_)
#undef LFDEM_MAKE_TERM_
  return t;
}

}  // namespace lfdem
