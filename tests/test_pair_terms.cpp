// The pair force terms (kernels/terms/): the list a run builds, their scene sections, and the
// stress sums' booking of each term's x.F in its group.
#include <Kokkos_Core.hpp>
#include <catch2/catch_test_macros.hpp>

#include <cmath>
#include <string>

#include "kernels/stress.hpp"
#include "src/core/errors.hpp"
#include "src/pair_terms.hpp"
#include "src/scene.hpp"
#include "src/terms.hpp"
#include "tests/test_backend.hpp"
#include "tests/test_hydro_util.hpp"

using namespace lfdem;

namespace {
template <class Mem>
void fill_pairs(const Vec3View<Mem>& v, unsigned long long seed) {
  auto h = Kokkos::create_mirror_view(v);
  for (size_t k = 0; k < h.extent(0); ++k)
    for (int c = 0; c < 3; ++c) h(k, c) = c == 1 ? 0.0 : hydro_test::urand(seed) - 0.5;  // 2D: no y
  Kokkos::deep_copy(v, h);
}
}  // namespace

BACKEND_TEST_CASE("pair force terms: springs first, then the registered terms from their sections", "[terms]") {
  SimParams p;
  set_term_value(p, "repulsion", "amplitude", 2.0);
  set_term_value(p, "repulsion", "length", 0.07);
  // rate control at X = 4: the internal force unit is F_H = 4 F_R, so the amplitude is 0.5
  auto terms = make_pair_terms<Exec, 2>(p, p, 4.0);
  REQUIRE(terms.size() == 2);
  CHECK(std::string(terms[0]->name()) == "contact_springs");
  CHECK(terms[0]->group() == GroupContact);
  CHECK(terms[0]->share_by_radius());
  CHECK(terms[0]->active());
  CHECK(std::string(terms[1]->name()) == "repulsion");
  CHECK(terms[1]->group() == GroupRepulsive);
  CHECK_FALSE(terms[1]->share_by_radius());
  auto* rep = dynamic_cast<RepulsionTerm<Exec, 2>*>(terms[1].get());
  REQUIRE(rep != nullptr);
  CHECK(rep->params().amplitude == 0.5);
  CHECK(rep->params().length == 0.07);  // not a force: unchanged
  CHECK(rep->describe().find("amp=2,") != std::string::npos);  // the run header shows input units
  set_term_value(p, "repulsion", "amplitude", 0.0);
  CHECK_FALSE(make_pair_terms<Exec, 2>(p, p, 1.0)[1]->active());
}

TEST_CASE("term sections: keys in the scene's one key table, defaults, ranges and errors", "[terms][scene]") {
  SimParams d;
  CHECK(term_value(d, "repulsion", "amplitude") == 1.0);  // not set: the term's default
  CHECK(term_value(d, "repulsion", "length") == 0.05);
  CHECK_THROWS_AS(term_value(d, "repulsion", "lenght"), InputError);
  CHECK_THROWS_AS(set_term_value(d, "hertz", "k", 1.0), InputError);
  const SimParams p = parse_scene("[repulsion]\namplitude = 2.5\n", "t.toml");
  CHECK(term_value(p, "repulsion", "amplitude") == 2.5);
  const std::string resolved = scene_to_toml(p);
  CHECK(resolved.find("[repulsion]\namplitude = 2.5\nlength = 0.05\n") != std::string::npos);
  CHECK(term_value(parse_scene(resolved, "resolved.toml"), "repulsion", "amplitude") == 2.5);
  try {
    parse_scene("[repulsion]\nlength = 0\n", "t.toml");
    FAIL("length = 0 accepted");
  } catch (const InputError& e) {
    const std::string m = e.what();
    CHECK(m.find("t.toml:2") != std::string::npos);
    CHECK(m.find("[repulsion].length") != std::string::npos);
    CHECK(m.find("> 0") != std::string::npos);
  }
  CHECK(scene_key_reference().find("Debye length") != std::string::npos);
}

BACKEND_TEST_CASE("stress sums: each term's x.F in its own group, summed in list order", "[terms][stress]") {
  using Mem = typename Exec::memory_space;
  auto s = hydro_test::jittered_scene<Exec>(2, 11);
  ResistanceOperator<Exec, 2> R;
  R.build(s.parts, s.pt, IView1D<Mem>(), hydro_test::settings(0, 1.0));  // no lubrication
  const int np = s.pt.npairs;
  REQUIRE(np > 3);
  Vec3View<Mem> fa("fa", np), fb("fb", np);
  fill_pairs(fa, 5);
  fill_pairs(fb, 6);
  MultiVec<Mem> U("U", R.n() * 3, 1);  // at rest: only the forces' x.F
  StressColumn cols[2];
  cols[0].forces = 1;
  auto brute = [&](const Vec3View<Mem>& f, double out[6]) {
    auto hf = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), f);
    auto hn = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.pt.nvec);
    auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), s.pt.dist);
    for (int k = 0; k < 6; ++k) out[k] = 0;
    for (int k = 0; k < np; ++k) {
      const double dr[3] = {hd(k) * hn(k, 0), hd(k) * hn(k, 1), hd(k) * hn(k, 2)};
      const double g[3] = {hf(k, 0), hf(k, 1), hf(k, 2)};
      out[0] += dr[0] * g[0];
      out[1] += 0.5 * (dr[0] * g[1] + dr[1] * g[0]);
      out[2] += 0.5 * (dr[0] * g[2] + dr[2] * g[0]);
      out[3] += dr[1] * g[1];
      out[4] += 0.5 * (dr[1] * g[2] + dr[2] * g[1]);
      out[5] += dr[2] * g[2];
    }
  };
  double ea[6], eb[6];
  brute(fa, ea);
  brute(fb, eb);
  {  // two terms, two groups (one split by radius, one half and half: the box sums are the same)
    StressForces<Mem> sf;
    sf.add(fa, GroupContact, true);
    sf.add(fb, GroupRepulsive, false);
    const StressSums ss = stress_sums<Exec, 2>(R, U, 1, cols, sf);
    for (int k = 0; k < 6; ++k) {
      INFO("component " << k);
      CHECK(std::fabs(ss.v[0][GroupContact][k] - ea[k]) <= 1e-12 * (1 + std::fabs(ea[k])));
      CHECK(std::fabs(ss.v[0][GroupRepulsive][k] - eb[k]) <= 1e-12 * (1 + std::fabs(eb[k])));
      CHECK(ss.v[0][GroupHydro][k] == 0.0);
      CHECK(ss.v[0][GroupDashpot][k] == 0.0);
    }
  }
  {  // two terms in one group add up; a view not sized to the pair table is skipped
    StressForces<Mem> sf;
    sf.add(fa, GroupDashpot, true);
    sf.add(fb, GroupDashpot, true);
    sf.add(Vec3View<Mem>("wrong", np + 1), GroupContact, true);
    const StressSums ss = stress_sums<Exec, 2>(R, U, 1, cols, sf);
    for (int k = 0; k < 6; ++k) {
      CHECK(std::fabs(ss.v[0][GroupDashpot][k] - (ea[k] + eb[k])) <= 1e-12 * (1 + std::fabs(ea[k] + eb[k])));
      CHECK(ss.v[0][GroupContact][k] == 0.0);
    }
  }
  {  // cols[c].forces = 0: no x.F at all
    StressForces<Mem> sf;
    sf.add(fa, GroupContact, true);
    StressColumn none[2];
    const StressSums ss = stress_sums<Exec, 2>(R, U, 1, none, sf);
    for (int k = 0; k < 6; ++k) CHECK(ss.v[0][GroupContact][k] == 0.0);
  }
  StressForces<Mem> full;
  for (int t = 0; t < StressForces<Mem>::kMax; ++t) full.add(fa, GroupContact, true);
  CHECK_THROWS_AS(full.add(fa, GroupContact, true), std::logic_error);
}

namespace {
template <class V>
auto on_host(const V& v) {
  return Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
}
// (state, u_t) of every pair, on the host
template <class Mem>
std::vector<double> history_values(const ContactHistory<Mem>& h) {
  auto st = on_host(h.state);
  auto ut = on_host(h.ut);
  std::vector<double> v;
  for (size_t k = 0; k < st.extent(0); ++k) {
    v.push_back(st(k));
    for (int c = 0; c < 3; ++c) v.push_back(ut(k, c));
  }
  return v;
}
}  // namespace

BACKEND_TEST_CASE("the contact term owns its history: by pair key across rebuilds, saved, restored, checkpointed",
                  "[terms][contact]") {
  using Mem = typename Exec::memory_space;
  auto s = hydro_test::jittered_scene<Exec>(2, 3);
  const int n = s.parts.n, np = s.pt.npairs;
  REQUIRE(np > 4);
  {  // relative motion, so that sticking contacts accumulate tangential stretch
    auto hv = Kokkos::create_mirror_view(s.parts.vel);
    unsigned long long q = 9;
    for (int i = 0; i < n; ++i) {
      hv(i, 0) = hydro_test::urand(q) - 0.5;
      hv(i, 2) = hydro_test::urand(q) - 0.5;
    }
    Kokkos::deep_copy(s.parts.vel, hv);
  }
  ContactParams cp;
  cp.mu_s = cp.mu_d = 10.0;
  ContactSpringsTerm<Exec, 2> t(cp, cp);
  CHECK(t.history_width() == 7);
  t.pairs_rebuilt(PairTable<Mem>(), s.pt, n);  // a new table: empty history
  t.geometry_updated(s.pt, s.parts);            // contact states of the overlaps
  {
    auto st = on_host(t.history().state);
    auto xi = on_host(s.pt.xi);
    int contacts = 0;
    for (int k = 0; k < np; ++k) {
      CHECK((st(k) >= 1) == (xi(k) <= 0));
      contacts += st(k) >= 1;
    }
    REQUIRE(contacts > 0);
  }
  t.advance_history(s.pt, s.parts, 0.01, 0.0, s.box, false);
  const auto h1 = history_values(t.history());
  double stretch = 0;
  for (size_t q = 0; q < h1.size(); q += 4) stretch += std::fabs(h1[q + 1]) + std::fabs(h1[q + 3]);
  REQUIRE(stretch > 0);
  // step backup: advance, restore -> the saved values; the saved copy is not aliased
  t.save_history();
  t.advance_history(s.pt, s.parts, 0.01, 0.0, s.box, false);
  CHECK(history_values(t.history()) != h1);
  t.restore_history();
  CHECK(history_values(t.history()) == h1);
  t.advance_history(s.pt, s.parts, 0.01, 0.0, s.box, false);
  t.restore_history();
  CHECK(history_values(t.history()) == h1);
  // predictor-corrector: from the saved history, twice the same
  t.advance_history(s.pt, s.parts, 0.02, 0.0, s.box, true);
  const auto pc = history_values(t.history());
  t.advance_history(s.pt, s.parts, 0.02, 0.0, s.box, true);
  CHECK(history_values(t.history()) == pc);
  t.restore_history();
  // checkpoint: export, import into a new term -> the same history
  RestartState st;
  t.export_history(s.pt, st);
  ContactSpringsTerm<Exec, 2> u(cp, cp);
  std::vector<int> identity(n);
  for (int i = 0; i < n; ++i) identity[i] = i;
  u.import_history(st, identity, s.pt, n);
  CHECK(history_values(u.history()) == h1);
  // a rebuild that drops the first pair: every other pair keeps its history by key
  PairTable<Mem> sub;
  sub.npairs = np - 1;
  sub.p0 = IView1D<Mem>("p0", np - 1);
  sub.p1 = IView1D<Mem>("p1", np - 1);
  Kokkos::deep_copy(sub.p0, Kokkos::subview(s.pt.p0, std::make_pair(1, np)));
  Kokkos::deep_copy(sub.p1, Kokkos::subview(s.pt.p1, std::make_pair(1, np)));
  t.pairs_rebuilt(s.pt, sub, n);
  const auto h2 = history_values(t.history());
  REQUIRE(h2.size() == h1.size() - 4);
  CHECK(std::vector<double>(h1.begin() + 4, h1.end()) == h2);
  // a checkpoint with a contact index out of range is refused, naming the problem
  st.ints["contact_pairs"][0] = n + 5;
  CHECK_THROWS_AS(u.import_history(st, identity, s.pt, n), InputError);
}
