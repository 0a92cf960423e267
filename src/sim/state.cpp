// Checkpoints of SimImpl (src/sim/sim_impl.hpp): export and import of the visited state
// (visit_state), and restart_configuration.
#include "src/sim/sim_impl.hpp"

namespace lfdem {
namespace detail {

template <class Mem>
std::vector<double> to_host_vec(const Vec3View<Mem>& v) {
  auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
  std::vector<double> o(3 * h.extent(0));
  for (size_t i = 0; i < h.extent(0); ++i)
    for (int a = 0; a < 3; ++a) o[3 * i + a] = h(i, a);
  return o;
}
template <class Mem>
void from_host_vec(const std::vector<double>& o, const Vec3View<Mem>& v, const char* what) {
  if (o.size() != 3 * v.extent(0)) throw InputError(std::string("restart state: wrong size of ") + what);
  auto h = Kokkos::create_mirror_view(v);
  for (size_t i = 0; i < h.extent(0); ++i)
    for (int a = 0; a < 3; ++a) h(i, a) = o[3 * i + a];
  Kokkos::deep_copy(v, h);
}

// Checkpoint entries of the visited state (docs/interfaces.md, checkpoints): particle vectors
// as 3N reals in the internal order (perm maps it to the input order), solve vectors column
// after column, scalars by name, the contact history of the pairs with state >= 1 keyed by
// (p0, p1), the observables by name (obs.<name>).
template <class Exec, int DIM>
struct SimImpl<Exec, DIM>::ExportVisitor {
  RestartState& s;
  void particles(const char* name, const Vec3View<Mem>& v) { s.reals[name] = to_host_vec(v); }
  void box(const Box& b) { s.reals["box"] = {b.lx, b.ly, b.lz, b.shear_disp}; }
  void reals(const char* name, std::initializer_list<const double*> ps) {
    auto& o = s.reals[name];
    o.clear();
    for (const double* p : ps) o.push_back(*p);
  }
  template <class T, class... D>
  void integer(const char* name, const T& x, D...) { s.ints[name] = {(long long)x}; }
  template <class... D>
  void real(const char* name, const double& x, D...) { s.reals[name] = {x}; }
  void solver(const char* name, const MultiVec<Mem>& v) {
    auto h = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), v);
    const size_t rows = h.extent(0), cols = h.extent(1);
    std::vector<double> o(rows * cols);
    for (size_t c = 0; c < cols; ++c)
      for (size_t r = 0; r < rows; ++r) o[c * rows + r] = h(r, c);
    s.reals[name] = o;
  }
  void solver_opt(const char* name, const MultiVec<Mem>& v) { solver(name, v); }
  void pair_terms(const PairTable<Mem>& pt, const PairTermList<Exec, DIM>& terms) {
    for (const auto& t : terms) t->export_history(pt, s);
  }
  void observables(const Observables& o, const double& max_wna) {
    for (const auto& d : observable_registry()) s.reals["obs." + d.name] = {d.get(o)};
    s.reals["max_wna"] = {max_wna};
  }
};

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::export_state(RestartState& s) const {
  s.reals.clear();
  s.ints.clear();
  // what the state belongs to: dimension, size, control mode, particle order and constants
  s.ints["dim"] = {DIM};
  s.ints["N"] = {n_};
  s.ints["control_rate"] = {u_.rate ? 1 : 0};
  s.ints["perm"] = std::vector<long long>(perm_.begin(), perm_.end());
  s.reals["radius"].resize(n_);
  s.ints["species"].resize(n_);
  {
    auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.radius);
    auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.species);
    for (int i = 0; i < n_; ++i) {
      s.reals["radius"][i] = hr(i);
      s.ints["species"][i] = hs(i);
    }
  }
  ExportVisitor v{s};
  visit_state(*this, v);
  visit_unbacked_state(*this, v);
}

// Reads the visited state back; map: stored particle index -> internal index. Entries added
// since a checkpoint was written take their defaults; observables of checkpoints written
// before they were stored by name are read from their fixed positions.
template <class Exec, int DIM>
struct SimImpl<Exec, DIM>::ImportVisitor {
  const RestartState& s;
  SimImpl& sim;
  const std::vector<int>& map;
  void particles(const char* name, const Vec3View<Mem>& v) {
    const auto& o = state_reals(s, name);
    const int n = sim.n_;
    if (o.size() != 3 * (size_t)n) throw InputError(std::string("restart state: wrong size of ") + name);
    std::vector<double> m(o.size());
    for (int j = 0; j < n; ++j)
      for (int a = 0; a < 3; ++a) m[3 * map[j] + a] = o[3 * j + a];
    from_host_vec(m, v, name);
  }
  void box(Box& b) {
    const auto& bx = state_reals(s, "box");
    if (bx.size() != 4) throw InputError("restart state: box must have 4 entries");
    b.lx = bx[0];
    b.ly = bx[1];
    b.lz = bx[2];
    b.shear_disp = bx[3];
    sim.volume_ = b.area_or_volume();
  }
  void reals(const char* name, std::initializer_list<double*> ps) {
    const auto& o = state_reals(s, name);
    if (o.size() != ps.size())
      throw InputError(std::string("restart state: ") + name + " must have " + std::to_string(ps.size()) + " entries");
    size_t q = 0;
    for (double* p : ps) *p = o[q++];
  }
  template <class T>
  void integer(const char* name, T& x) { x = (T)state_ints(s, name).at(0); }
  template <class T, class D>
  void integer(const char* name, T& x, D def) {
    auto it = s.ints.find(name);
    x = it != s.ints.end() && !it->second.empty() ? (T)it->second[0] : (T)def;
  }
  void real(const char* name, double& x, double def) {
    auto it = s.reals.find(name);
    x = it != s.reals.end() && !it->second.empty() ? it->second[0] : def;
  }
  void solver(const char* name, const MultiVec<Mem>& v) {
    // column after column; a rate-controlled (one-column) state may hold a second, unused
    // column (checkpoints written before the column count was stored exactly)
    const auto& o = state_reals(s, name);
    auto h = Kokkos::create_mirror_view(v);
    const size_t rows = h.extent(0), cols = h.extent(1);
    if (o.size() != rows * cols && !(cols == 1 && o.size() == 2 * rows))
      throw InputError(std::string("restart state: wrong size of the solver vector ") + name);
    for (size_t c = 0; c < cols; ++c)
      for (size_t r = 0; r < rows; ++r) h((size_t)map[r / ND] * ND + r % ND, c) = o[c * rows + r];
    Kokkos::deep_copy(v, h);
  }
  // an entry added since older checkpoints: absent, the view keeps its contents (the count
  // visited with it says how much of it is state)
  void solver_opt(const char* name, const MultiVec<Mem>& v) {
    if (!s.reals.count(name)) return;
    solver(name, v);
  }
  void pair_terms(PairTable<Mem>& pt, PairTermList<Exec, DIM>& terms) {
    // rebuild the pair table (results do not depend on when it was built), re-attach histories
    sim.nl_ = NeighborList<Exec, DIM>(sim.q_.lub_max_gap);
    sim.nl_.build(sim.parts_, sim.box_, sim.strain_, pt);
    sim.force_rebuild_ = false;
    for (auto& t : terms) t->import_history(s, map, pt, sim.n_);
  }
  void observables(Observables& o, double& max_wna) {
    if (s.reals.count("obs.strain")) {
      // by name; an entry the checkpoint lacks (added since it was written) keeps its default
      o = Observables();
      for (const auto& d : observable_registry()) {
        auto it = s.reals.find("obs." + d.name);
        if (it == s.reals.end()) continue;
        if (it->second.size() != 1) throw InputError("restart state: obs." + d.name + " must hold one value");
        d.set(o, it->second[0]);
      }
      auto w = s.reals.find("max_wna");
      if (w != s.reals.end() && w->second.size() == 1) max_wna = w->second[0];
      return;
    }
    // checkpoints written before observables were stored by name: fixed positions
    const auto& orv = state_reals(s, "observables");
    const auto& oi = state_ints(s, "observables");
    if (orv.size() != 14 || oi.size() != 3) throw InputError("restart state: wrong observables size");
    o.strain = orv[0]; o.time = orv[1]; o.dt = orv[2]; o.shear_rate = orv[3]; o.viscosity = orv[4];
    o.viscosity_contact = orv[5]; o.viscosity_hydro = orv[6]; o.viscosity_repulsive = orv[7];
    o.N1 = orv[8]; o.N2 = orv[9]; o.Z = orv[10]; o.min_gap = orv[11]; o.max_overlap = orv[12];
    o.cg_residual = orv[13];
    o.cg_iterations = (int)oi[0]; o.n_contacts = (int)oi[1]; o.step = oi[2];
    auto ext = s.reals.find("observables_ext");  // absent in still older checkpoints
    if (ext != s.reals.end()) {
      const auto& e = ext->second;
      if (e.size() != 10 + 24) throw InputError("restart state: wrong observables_ext size");
      o.contact_number = e[0]; o.frictional_contact_number = e[1]; o.n_interactions = (int)e[2];
      o.max_velocity = e[3]; o.max_angular_velocity = e[4]; o.max_tangential_displacement = e[5];
      o.pressure = e[6]; o.pressure_contact = e[7]; max_wna = e[8]; o.energy = e[9];
      for (int g = 0; g < 4; ++g)
        for (int k = 0; k < 6; ++k) o.stress[g][k] = e[10 + 6 * g + k];
    }
  }
};

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::import_state(const RestartState& s) {
  auto geti = [&](const char* k) -> const std::vector<long long>& { return state_ints(s, k); };
  if (geti("dim").at(0) != DIM || geti("N").at(0) != n_)
    throw InputError("restart state: dimension or particle number differs from the simulation");
  if (geti("control_rate").at(0) != (u_.rate ? 1 : 0))
    throw InputError("restart state: control mode differs from the simulation");
  // Particle order of the stored arrays: "perm" (internal -> input index) of the run that
  // wrote them, adopted as is (bitwise continuation); absent in checkpoints written before the
  // spatial order existed: those arrays are in input order and are mapped into ours.
  std::vector<int> map(n_);  // stored index -> internal index
  {
    auto it = s.ints.find("perm");
    std::vector<int> inv(n_);
    for (int i = 0; i < n_; ++i) inv[perm_[i]] = i;
    if (it != s.ints.end()) {
      if ((int)it->second.size() != n_) throw InputError("restart state: perm must have N entries");
      std::vector<int> sp(n_);
      std::vector<char> seen(n_, 0);
      for (int i = 0; i < n_; ++i) {
        const long long v = it->second[i];
        if (v < 0 || v >= n_ || seen[v]) throw InputError("restart state: perm is not a permutation of 0..N-1");
        seen[v] = 1;
        sp[i] = (int)v;
      }
      if (sp != perm_) {  // re-order the per-particle constants to the stored order
        // (separate host buffers: on a host backend a mirror view IS the device view)
        View1D<Kokkos::HostSpace> nr("lfdem::imp_radius", n_);
        IView1D<Kokkos::HostSpace> ns("lfdem::imp_species", n_);
        {
          auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.radius);
          auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.species);
          for (int i = 0; i < n_; ++i) {
            nr(i) = hr(inv[sp[i]]);
            ns(i) = hs(inv[sp[i]]);
          }
        }
        Kokkos::deep_copy(parts_.radius, nr);
        Kokkos::deep_copy(parts_.species, ns);
        perm_ = sp;
      }
      for (int i = 0; i < n_; ++i) map[i] = i;
    } else {
      for (int j = 0; j < n_; ++j) map[j] = inv[j];
    }
  }
  ImportVisitor v{s, *this, map};
  visit_state(*this, v);
  visit_unbacked_state(*this, v);
  resize_pair_buffers();
  // forces and resistance of the current state (needed by snapshot); velocities are restored
  springs_->compute(pt_, parts_);
  R_.build(parts_, pt_, springs_->history().state, hs_);
  eval_current_ = false;  // the other terms' forces and the IC(0) factor are not restored
  parts_valid_ = false;
}

#define LFDEM_SIM_STATE_MEMBERS(X, E, D)                           \
  X template void SimImpl<E, D>::export_state(RestartState&) const; \
  X template void SimImpl<E, D>::import_state(const RestartState&);
LFDEM_SIM_INSTANTIATE(LFDEM_SIM_STATE_MEMBERS)

}  // namespace detail

InitialConfig restart_configuration(const RestartState& s) {
  auto ints = [&](const char* k) -> const std::vector<long long>& { return state_ints(s, k); };
  auto reals = [&](const char* k) -> const std::vector<double>& { return state_reals(s, k); };
  InitialConfig c;
  if (ints("dim").size() != 1 || ints("N").size() != 1) throw InputError("restart state: dim and N must hold one value");
  c.dim = (int)ints("dim")[0];
  const long long n = ints("N")[0];
  const auto& pos = reals("pos");
  const auto& rad = reals("radius");
  const auto& box = reals("box");
  const auto& clock = reals("clock");
  if (n < 1 || pos.size() != 3 * (size_t)n || rad.size() != (size_t)n)
    throw InputError("restart state: pos and radius must hold 3N and N values");
  if (box.size() != 4) throw InputError("restart state: box must have 4 entries");
  if (clock.empty()) throw InputError("restart state: clock is empty");
  c.lx = box[0];
  c.ly = box[1];
  c.lz = box[2];
  c.shear_disp = box[3];
  c.strain = clock[0];
  // stored (internal) index i is input index perm[i]; without perm the arrays are in input order
  std::vector<long long> perm(n);
  for (long long i = 0; i < n; ++i) perm[i] = i;
  if (auto it = s.ints.find("perm"); it != s.ints.end()) {
    if (it->second.size() != (size_t)n) throw InputError("restart state: perm must have N entries");
    std::vector<char> seen(n, 0);
    for (long long v : it->second)
      if (v < 0 || v >= n || seen[v]++) throw InputError("restart state: perm is not a permutation of 0..N-1");
    perm = it->second;
  }
  const auto sp = s.ints.find("species");  // absent before it was stored: left to the radii
  if (sp != s.ints.end() && sp->second.size() != (size_t)n) throw InputError("restart state: species must have N entries");
  c.pos.resize(3 * n);
  c.radius.resize(n);
  if (sp != s.ints.end()) c.species.resize(n);
  for (long long i = 0; i < n; ++i) {
    const long long o = perm[i];
    for (int a = 0; a < 3; ++a) c.pos[3 * o + a] = pos[3 * i + a];
    c.radius[o] = rad[i];
    if (sp != s.ints.end()) c.species[o] = (int)sp->second[i];
  }
  if (c.species.empty()) {  // the rule of a new run's particles: larger than the smallest -> 1
    const double amin = *std::min_element(c.radius.begin(), c.radius.end());
    c.species.resize(n);
    for (long long i = 0; i < n; ++i) c.species[i] = c.radius[i] > amin * (1 + 1e-9) ? 1 : 0;
  }
  return c;
}

}  // namespace lfdem
