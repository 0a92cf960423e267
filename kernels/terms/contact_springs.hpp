#pragma once
// The contact springs as a pair force term (kernels/terms/pair_term.hpp): normal and tangential
// (+ rolling) springs of the pairs in contact, group "contact", x.F split a0/(a0+a1) :
// a1/(a0+a1). Their mechanics (history, Coulomb update, tangential increments) are in
// kernels/contact.hpp; their parameters are the scene's [contacts] section
// (src/term_params.hpp: contact_params). Always active: contacts may form in any run.
#include <cstdio>

#include "kernels/contact.hpp"
#include "kernels/terms/pair_term.hpp"

namespace lfdem {

template <class Exec, int DIM>
class ContactSpringsTerm final : public PairForceTerm<Exec, DIM> {
 public:
  using Mem = typename Exec::memory_space;
  // cp in internal units; shown: the same in input units (for describe)
  ContactSpringsTerm(const ContactParams& cp, const ContactParams& shown) : cp_(cp), shown_(shown) {}
  const char* name() const override { return "contact_springs"; }
  StressGroup group() const override { return GroupContact; }
  bool share_by_radius() const override { return true; }
  bool active() const override { return true; }
  std::string describe() const override {
    char b[200];
    std::snprintf(b, sizeof b, "contacts(kn=%.6g, kt=%.6g, mu=%.6g, friction_model=%d%s)", shown_.kn, shown_.kt,
                  shown_.mu_s, (int)shown_.friction, cp_.rolling() ? ", rolling" : "");
    return b;
  }
  void resize(int npairs) override {
    if (pf_.npairs != npairs || pf_.f0.extent(0) != (size_t)npairs) {
      pf_ = make_pair_forces<Exec>(npairs);
      f_.f0 = pf_.f0;
      f_.t0 = pf_.t0;
      f_.t1 = pf_.t1;
    }
  }
  void compute(const PairTable<Mem>& pt, const Particles<Mem>& p, const ContactHistory<Mem>& hist) override {
    resize(pt.npairs);
    if (pt.npairs > 0) contact_spring_forces<Exec, DIM>(pt, p, hist, cp_, pf_);
  }
  const PairTermForces<Mem>& forces() const override { return f_; }
  // the springs' own per-pair output: normal force fn and tangential force ft (snapshots)
  const PairForces<Mem>& pair_forces() const { return pf_; }
  const ContactParams& params() const { return cp_; }

 private:
  ContactParams cp_, shown_;
  PairForces<Mem> pf_;
  PairTermForces<Mem> f_;
};

}  // namespace lfdem
