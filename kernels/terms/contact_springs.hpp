#pragma once
// The contacts as a pair force term (kernels/terms/pair_term.hpp): normal and tangential
// (+ rolling) springs of the pairs in contact, group "contact", x.F split a0/(a0+a1) :
// a1/(a0+a1); and their per-pair history (contact state, tangential and rolling stretch,
// history_width() = 7), which the term owns: carried across pair-table rebuilds by pair key,
// advanced by the tangential increments, updated by the Coulomb rule, backed up with the step,
// checkpointed as contact_pairs / contact_state / contact_ut / contact_ur. The kernels are
// those of kernels/contact.hpp; the parameters the scene's [contacts] section
// (src/term_params.hpp: contact_params). Always active: contacts may form in any run.
#include <cstdio>
#include <string>
#include <vector>

#include "kernels/contact.hpp"
#include "kernels/terms/pair_term.hpp"
#include "kernels/view_helpers.hpp"
#include "src/core/errors.hpp"
#include "src/core/pair_map.hpp"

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
  void compute(const PairTable<Mem>& pt, const Particles<Mem>& p) override {
    resize(pt.npairs);
    if (pt.npairs > 0) contact_spring_forces<Exec, DIM>(pt, p, hist_, cp_, pf_);
  }
  const PairTermForces<Mem>& forces() const override { return f_; }
  // the springs' own per-pair output: normal force fn and tangential force ft (snapshots)
  const PairForces<Mem>& pair_forces() const { return pf_; }
  const ContactParams& params() const { return cp_; }
  // the contact history: state per pair (0 none, 1 frictionless, 2 sticking, 3 sliding; read by
  // the resistance operator's dashpots and the contact statistics), u_t, u_r
  const ContactHistory<Mem>& history() const { return hist_; }

  // ---- history ----
  int history_width() const override { return 7; }  // state, u_t (3), u_r (3)
  void pairs_rebuilt(const PairTable<Mem>& old_pt, const PairTable<Mem>& new_pt, int n) override {
    hist_ = reattach_contact_history<Exec>(old_pt, hist_, new_pt, n, cp_.rolling());
  }
  void geometry_updated(const PairTable<Mem>& pt, const Particles<Mem>& p) override {
    coulomb_update<Exec, DIM>(pt, p, hist_, cp_);
  }
  void advance_history(const PairTable<Mem>& pt, const Particles<Mem>& p, double dt, double shear_rate,
                       const Box& box, bool from_saved) override {
    // predictor-corrector: u_t at t is the saved history (same pair table: no rebuild between)
    const ContactHistory<Mem>& base = from_saved ? saved_ : hist_;
    tangential_increment<Exec, DIM>(pt, p, hist_, base.ut, base.ur, dt, shear_rate, box, cp_);
  }
  void save_history() override {
    copy_into(saved_.ut, hist_.ut, "lfdem::bk_ut");
    copy_into(saved_.ur, hist_.ur, "lfdem::bk_ur");
    copy_into(saved_.state, hist_.state, "lfdem::bk_state");
  }
  void restore_history() override {  // fresh views: the saved copy stays private
    hist_.ut = clone(saved_.ut, "lfdem::hist_ut");
    hist_.ur = clone(saved_.ur, "lfdem::hist_ur");
    hist_.state = clone(saved_.state, "lfdem::hist_state");
  }
  // only pairs with state >= 1 carry information; keyed by (p0, p1) of the internal order
  void export_history(const PairTable<Mem>& pt, RestartState& s) const override {
    auto hst = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hist_.state);
    auto hp0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p0);
    auto hp1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p1);
    auto hut = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hist_.ut);
    auto hur = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hist_.ur);
    std::vector<long long> keys, st;
    std::vector<double> ut, ur;
    for (int k = 0; k < pt.npairs; ++k) {
      if (hst(k) < 1) continue;
      keys.push_back(hp0(k));
      keys.push_back(hp1(k));
      st.push_back(hst(k));
      for (int a = 0; a < 3; ++a) {
        ut.push_back(hut(k, a));
        ur.push_back(hur.extent(0) ? hur(k, a) : 0.0);
      }
    }
    s.ints["contact_pairs"] = keys;
    s.ints["contact_state"] = st;
    s.reals["contact_ut"] = ut;
    s.reals["contact_ur"] = ur;
  }
  void import_history(const RestartState& s, const std::vector<int>& map, const PairTable<Mem>& pt,
                      int n) override {
    const auto& keys = state_ints(s, "contact_pairs");
    const auto& st = state_ints(s, "contact_state");
    const auto& ut = state_reals(s, "contact_ut");
    const auto& ur = state_reals(s, "contact_ur");
    const size_t m = st.size();
    if (keys.size() != 2 * m || ut.size() != 3 * m || ur.size() != 3 * m)
      throw InputError("restart state: inconsistent contact history sizes");
    const bool rolling = cp_.rolling();
    PairTable<Mem> old;
    old.npairs = (int)m;
    old.p0 = IView1D<Mem>("lfdem::imp_p0", m);
    old.p1 = IView1D<Mem>("lfdem::imp_p1", m);
    ContactHistory<Mem> oh = make_contact_history<Exec>((int)m, rolling);
    {
      auto h0 = Kokkos::create_mirror_view(old.p0);
      auto h1 = Kokkos::create_mirror_view(old.p1);
      auto hs = Kokkos::create_mirror_view(oh.state);
      auto hu = Kokkos::create_mirror_view(oh.ut);
      auto hr = Kokkos::create_mirror_view(oh.ur);
      // map the stored pair keys into the internal order; a pair whose order flips is seen
      // from the other particle (u_t and u_r change sign); the table must be sorted by key
      std::vector<long long> all(m);
      for (size_t k = 0; k < m; ++k) {
        const long long a = keys[2 * k], b = keys[2 * k + 1];
        if (a < 0 || a >= n || b < 0 || b >= n || a == b)
          throw InputError("restart state: contact pair index out of range");
        all[k] = (long long)k;
      }
      const auto ord = map_pairs(
          all, [&](long long k) { return keys[2 * k]; }, [&](long long k) { return keys[2 * k + 1]; },
          [&](long long i) { return map[i]; });
      for (size_t q = 0; q < m; ++q) {
        const size_t k = (size_t)ord[q].k;
        const double sg = ord[q].sign;
        h0(q) = ord[q].p0;
        h1(q) = ord[q].p1;
        hs(q) = (int)st[k];
        for (int a = 0; a < 3; ++a) {
          hu(q, a) = sg * ut[3 * k + a];
          if (hr.extent(0)) hr(q, a) = sg * ur[3 * k + a];
        }
      }
      Kokkos::deep_copy(old.p0, h0);
      Kokkos::deep_copy(old.p1, h1);
      Kokkos::deep_copy(oh.state, hs);
      Kokkos::deep_copy(oh.ut, hu);
      if (hr.extent(0)) Kokkos::deep_copy(oh.ur, hr);
    }
    hist_ = m > 0 ? reattach_contact_history<Exec>(old, oh, pt, n, rolling)
                  : make_contact_history<Exec>(pt.npairs, rolling);
  }

 private:
  ContactParams cp_, shown_;
  PairForces<Mem> pf_;
  PairTermForces<Mem> f_;
  ContactHistory<Mem> hist_, saved_;
};

}  // namespace lfdem
