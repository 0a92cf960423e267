// The simulation driver: owns the device state and advances it.
//
// One velocity evaluation (docs/physics.md §7, §8.1):
//   contact springs + repulsion -> F_RI;  R_FE:E^ - R_dash U^inf(E^) -> F_RP (unit rate);
//   R_FU [U_RI, U_RP] = [F_RI, F_RP] by block-Jacobi PCG (one two-column pass), or a direct
//   block-diagonal solve when no pair has a resistance;
//   stress control: gamma_dot = (sigma_target - Sigma_RI,xz) / Sigma_RP,xz, U~ = U_RI + gamma_dot U_RP;
//   rate control (internal F* = F_H, gamma_dot = 1): one right-hand side F_RI + F_RP.
// Time integration: Euler or Heun predictor-corrector (docs/physics.md §9.1) with the adaptive dt of §9.2;
// the Lees-Edwards offset advances with the same strain as the particles (PC: with the average
// of the predictor and corrector rates).
#include "src/simulation.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <memory>
#include <sstream>

#include "kernels/cg.hpp"
#include "kernels/contact.hpp"
#include "kernels/ic0.hpp"
#include "kernels/neighbor_list.hpp"
#include "kernels/resistance.hpp"
#include "kernels/row_reduce.hpp"
#include "kernels/stress.hpp"
#include "kernels/view_helpers.hpp"
#include "src/core/errors.hpp"
#include "src/scene.hpp"
#include "src/io/observables.hpp"
#include "src/pair_terms.hpp"
#include "src/term_params.hpp"

namespace lfdem {

class SimulationBase {
 public:
  virtual ~SimulationBase() = default;
  virtual void step() = 0;
  virtual void set_next_stop_strain(double s) = 0;
  virtual double strain() const = 0;
  virtual double time() const = 0;
  virtual long steps() const = 0;
  virtual const Observables& observables() const = 0;
  virtual Observables output_observables() = 0;
  virtual void snapshot(HostFrame& f) const = 0;
  virtual void export_state(RestartState& s) const = 0;
  virtual void import_state(const RestartState& s) = 0;
  virtual std::string active_terms() const = 0;
  virtual const SimParams& params() const = 0;
  virtual const PhaseTimes& phase_times() const = 0;
  virtual void reset_phase_times() = 0;
};

namespace {

std::string fmtg(double v) {
  char b[64];
  std::snprintf(b, sizeof b, "%.6g", v);
  return b;
}

// Parameters in internal units (docs/physics.md §1): under rate control F* = F_H, so forces scale by
// 1/X, times by X (X = gammadot/gammadot0); under stress control nothing changes.
struct Units {
  double X = 1.0;  // rate control: gammadot/gammadot0; stress control: 1
  bool rate = false;
};

// Pairs (i_k, j_k) renumbered through a particle map (new index of particle i = idx(i)),
// re-oriented so that p0 < p1 and sorted by (p0, p1). A re-oriented pair is seen from the other
// particle: quantities of p0 relative to p1 (tangential force or displacement, image) change
// sign, which `sign` carries.
struct MappedPair {
  int p0, p1;
  long long k;  // index of the pair in the input list
  double sign;  // +1 kept, -1 re-oriented
};
template <class I, class J, class Idx>
std::vector<MappedPair> map_pairs(const std::vector<long long>& ks, I i_of, J j_of, Idx idx) {
  std::vector<MappedPair> out;
  out.reserve(ks.size());
  for (long long k : ks) {
    const int a = idx(i_of(k)), b = idx(j_of(k));
    out.push_back({std::min(a, b), std::max(a, b), k, a < b ? 1.0 : -1.0});
  }
  std::sort(out.begin(), out.end(), [](const MappedPair& x, const MappedPair& y) {
    return x.p0 != y.p0 ? x.p0 < y.p0 : (x.p1 != y.p1 ? x.p1 < y.p1 : x.k < y.k);
  });
  return out;
}

// An entry of a restart state; InputError naming it when the state lacks it.
const std::vector<long long>& state_ints(const RestartState& s, const char* k) {
  auto it = s.ints.find(k);
  if (it == s.ints.end()) throw InputError(std::string("restart state: missing integer entry ") + k);
  return it->second;
}
const std::vector<double>& state_reals(const RestartState& s, const char* k) {
  auto it = s.reals.find(k);
  if (it == s.reals.end()) throw InputError(std::string("restart state: missing real entry ") + k);
  return it->second;
}

HydroSettings make_hydro(const SimParams& q) {
  HydroSettings h;
  h.lub_model = q.lubrication == LubModel::None ? 0 : (q.lubrication == LubModel::Normal ? 1 : 2);
  h.delta = q.lub_delta;
  h.lub_max_gap = q.lub_max_gap;
  h.sd = q.sd_coeff;
  const bool lub = h.lub_model > 0;
  // normal dashpot
  if (q.contact_relaxation_time > 0) h.dash_cn = 4 * q.kn * q.contact_relaxation_time;
  else h.dash_cn = lub ? 1.0 / q.lub_delta : 0.0;
  // tangential dashpot
  if (q.friction == FrictionModel::None && h.lub_model != 2) {
    h.dash_ct = 0;
  } else if (q.contact_relaxation_time_tan > 0 && !lub) {  // (with lubrication: validate_params refuses it)
    h.dash_ct = 6 * q.kt * q.contact_relaxation_time_tan;
  } else {
    h.dash_ct = (lub && q.lub_delta < 1) ? std::log(1.0 / q.lub_delta) : 0.0;
  }
  h.approx_dashpot_torque = q.approx_dashpot_torque;
  h.ym_in_su = q.ym_in_su;
  return h;
}

}  // namespace

namespace detail {
template <class Exec, int DIM>
class SimImpl final : public SimulationBase {
 public:
  using Mem = typename Exec::memory_space;
  static constexpr int ND = DimTraits<DIM>::ndof;

  // A new run from a configuration: the state at t = 0, evaluated once.
  SimImpl(const SimParams& p, const InitialConfig& c) : p_(p) {
    setup(c);
    init_particles(c);
    allocate_buffers();
    nl_ = NeighborList<Exec, DIM>(q_.lub_max_gap);
    nl_.build(parts_, box_, strain_, pt_);
    hist_ = make_contact_history<Exec>(pt_.npairs, rolling_);
    resize_pair_buffers();
    coulomb_update<Exec, DIM>(pt_, parts_, hist_, cp_);  // contacts present at t = 0
    evaluate();
  }

  // A continued run, built directly from a restart state (Simulation::export_state): the
  // particles in the stored internal order, then import_state() restores the rest; nothing is
  // evaluated (the next step's evaluation is the first). A state without "perm" (written before
  // the spatial order existed) holds input order: the particles are ordered as a new run's.
  SimImpl(const SimParams& p, const RestartState& s) : p_(p) {
    const InitialConfig c = restart_configuration(s);
    setup(c);
    const auto pm = s.ints.find("perm");
    if (pm == s.ints.end()) {
      init_particles(c);
    } else {
      perm_.assign(pm->second.begin(), pm->second.end());
      std::vector<int> sp(n_);
      for (int i = 0; i < n_; ++i) sp[i] = c.species[perm_[i]];
      parts_ = upload_particles<Mem>(n_, s.reals.at("pos").data(), s.reals.at("radius").data(), sp.data());
    }
    allocate_buffers();
    import_state(s);
  }

  // Parameters in internal units, the box, strain and packing fraction of c (input order).
  void setup(const InitialConfig& c) {
    p_.apply_lfdem_compat();
    validate(c);
    q_ = p_;
    if (p_.control == Control::Rate) {
      u_.rate = true;
      u_.X = p_.control_value;
      const double X = u_.X;
      q_.kn /= X;
      q_.kt /= X;
      q_.kr /= X;
      q_.contact_relaxation_time *= X;
      q_.contact_relaxation_time_tan *= X;
      q_.dt_min *= X;
      q_.dt_max *= X;
      target_stress_ = 0;
    } else {
      target_stress_ = p_.control_value / (6 * M_PI);
    }
    hs_ = make_hydro(q_);
    ic_.set_chunk_rows(p_.ic0_chunk);
    use_ic0_ = p_.preconditioner == Preconditioner::IC0 ||
               (p_.preconditioner == Preconditioner::Auto &&
                Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible);
    cp_ = contact_params(q_);
    rolling_ = cp_.rolling();
    // the pair force terms (src/pair_terms.hpp); their forces are in the internal unit
    terms_ = make_pair_terms<Exec, DIM>(p_, q_, u_.X);
    springs_ = static_cast<ContactSpringsTerm<Exec, DIM>*>(terms_.front().get());
    for (const auto& t : terms_)  // the repulsion's parameters enter LF_DEM's potential energy
      if (auto* r = dynamic_cast<RepulsionTerm<Exec, DIM>*>(t.get())) rp_ = r->params();

    n_ = c.n();
    box_.lx = c.lx;
    box_.ly = DIM == 3 ? c.ly : 0.0;
    box_.lz = c.lz;
    box_.twod = DIM == 2;
    box_.shear_disp = 0;
    box_.advance_shear(c.shear_disp / c.lz);  // folds into [0, lx)
    strain_ = c.strain;
    jam_win_strain_ = c.strain;
    volume_ = box_.area_or_volume();
    double s = 0;
    for (int i = 0; i < n_; ++i) {
      const double a = c.radius[i];
      s += DIM == 2 ? M_PI * a * a : 4.0 / 3 * M_PI * a * a * a;
    }
    phi_ = s / volume_;
  }

  // Particles of c in the internal order: spatial (src/initial_config.hpp), so that the
  // operator gather, the IC(0) sweeps and the neighbour list read neighbours' data from nearby
  // memory; positions wrapped into the box; species from c or, where c has none, by radius.
  void init_particles(const InitialConfig& c) {
    double amin = 1e300, amax = 0;
    for (int i = 0; i < n_; ++i) {
      amin = std::min(amin, c.radius[i]);
      amax = std::max(amax, c.radius[i]);
    }
    perm_ = spatial_order(c, 2 * amax);
    std::vector<double> pos(3 * (size_t)n_), rad(n_);
    std::vector<int> sp(n_);
    for (int i = 0; i < n_; ++i) {
      const int o = perm_[i];
      double x = c.pos[3 * o], y = DIM == 3 ? c.pos[3 * o + 1] : 0.0, z = c.pos[3 * o + 2];
      box_.wrap(x, y, z);
      pos[3 * i] = x;
      pos[3 * i + 1] = y;
      pos[3 * i + 2] = z;
      rad[i] = c.radius[o];
      sp[i] = (int)c.species.size() == n_ ? c.species[o] : (c.radius[o] > amin * (1 + 1e-9) ? 1 : 0);
    }
    parts_ = upload_particles<Mem>(n_, pos.data(), rad.data(), sp.data());
  }

  void allocate_buffers() {
    const int nrows = n_ * ND;
    // one column under rate control, two under stress control (rate-independent and
    // rate-proportional parts, docs/physics.md §7)
    const int ncols = u_.rate ? 1 : 2;
    b_ = MultiVec<Mem>("lfdem::rhs", nrows, ncols);
    x_ = MultiVec<Mem>("lfdem::sol", nrows, ncols);
    una_ = MultiVec<Mem>("lfdem::u_na", nrows, 1);
    fbuf_ = Vec3View<Mem>("lfdem::fbuf", n_);
    tbuf_ = Vec3View<Mem>("lfdem::tbuf", n_);
    vpred_ = Vec3View<Mem>("lfdem::vpred", n_);
    wpred_ = Vec3View<Mem>("lfdem::wpred", n_);
    cross_ = IView1D<Mem>("lfdem::cross", n_);
    ws_.resize(nrows, ncols);
  }

  // ---------------------------------------------------------------------------------------
  void step() override {
    lap_start();
    const Backup& bk = save();
    lap(pht_.update);
    try {
      do_step();
    } catch (DivergenceError&) {
      restore(bk);
      throw;
    }
  }

  void set_next_stop_strain(double s) override { stop_strain_ = s; }
  double strain() const override { return strain_; }
  double time() const override { return time_ / u_.X; }
  long steps() const override { return step_; }
  const Observables& observables() const override { return obs_; }
  Observables output_observables() override {
    if (p_.stress_parts == StressParts::TotalVelocity) return obs_;
    if (!parts_valid_) {  // cleared by every evaluation, import and restore
      parts_obs_ = obs_;
      Kokkos::Timer t;
      stress_parts(parts_obs_);
      Kokkos::fence();
      pht_.stress_parts += t.seconds();
      ++pht_.stress_parts_rows;
      parts_valid_ = true;
    }
    return parts_obs_;
  }
  const SimParams& params() const override { return p_; }
  const PhaseTimes& phase_times() const override { return pht_; }
  void reset_phase_times() override { pht_ = PhaseTimes(); }

  std::string active_terms() const override {
    std::ostringstream o;
    o << "dim=" << DIM << " backend=" << Exec::name() << " N=" << n_ << " phi=" << fmtg(phi_);
    o << " control=" << (u_.rate ? "rate" : "stress") << "(" << fmtg(p_.control_value) << ")";
    o << " | stokes_drag(sd=" << fmtg(hs_.sd) << ")";
    if (hs_.lub_model == 0) o << " | lubrication=off";
    else
      o << " | lubrication=" << (hs_.lub_model == 1 ? "normal" : "tangential")
        << "(delta=" << fmtg(hs_.delta) << ", xi_max=" << fmtg(hs_.lub_max_gap) << ")";
    if (hs_.dashpots())
      o << " | dashpot(c_n=" << fmtg(hs_.dash_cn) << ", c_t=" << fmtg(hs_.dash_ct)
        << (hs_.approx_dashpot_torque ? ", LF_DEM approximate U_inf torque" : ", exact U_inf term")
        << ")";
    for (const auto& t : terms_)
      if (t->active()) o << " | " << t->describe();
    o << " | R_SU rotation uses " << (hs_.ym_in_su ? "Y^M (LF_DEM)" : "Y^H");
    o << " | einstein_term=" << (p_.einstein_term ? "on" : "off");
    o << " | integrator=" << (p_.integrator == Integrator::Euler ? "euler" : "predictor-corrector");
    o << " | solver=" << (use_ic0_ ? "block-IC(0)(chunk=" + std::to_string(p_.ic0_chunk) + ")" : std::string("block-Jacobi"))
      << " PCG(tol=" << fmtg(p_.cg_tol) << ", max_iter=" << p_.cg_max_iter
      << ")";
    return o.str();
  }

  void snapshot(HostFrame& f) const override;
  void export_state(RestartState& s) const override;
  void import_state(const RestartState& s) override;

 // (everything public: nvcc forbids extended lambdas in private member functions)
  // Each kind of input is validated in one place: parameters by validate_params (the scene's
  // key table and rules, src/scene.cpp), configurations by validate_config
  // (src/initial_config.cpp); here only whether the two belong together.
  void validate(const InitialConfig& c) const {
    validate_params(p_, "simulation parameters", /*with_configuration=*/true);
    validate_config(c, "initial configuration");
    if (c.dim != p_.dim)
      throw InputError("the initial configuration is " + std::to_string(c.dim) + "D but dim = " +
                       std::to_string(p_.dim));
  }

  void resize_pair_buffers() {
    for (auto& t : terms_) t->resize(pt_.npairs);
  }

  // ---- The evolving state, listed once ---------------------------------------------------
  // Everything a step changes, in an order a restart can rebuild from (positions, box and
  // clock before the pair table and its contact history). The step backup (save/restore of a
  // diverged step) and checkpoints (export_state/import_state) visit this one list, so a new
  // piece of state is one line here. A visitor V provides
  //   particles(name, Vec3View&)           per-particle vectors, internal order
  //   box(Box&)                            the Lees-Edwards box
  //   reals(name, {double*, ...})          scalars stored together
  //   integer(name, T&[, def]), real(name, double&[, def])
  //                                        scalars; def: the value when a checkpoint lacks one
  //   solver(name, MultiVec&)              solve vectors (row = particle dof)
  //   contacts(PairTable&, ContactHistory&) the pair table and the contact history by pair key
  //   observables(Observables&, double& max_wna)  those of the last evaluation
  // S is SimImpl or const SimImpl (export).
  template <class S, class V>
  static void visit_state(S& s, V& v) {
    v.particles("pos", s.parts_.pos);
    v.particles("vel", s.parts_.vel);
    v.particles("omega", s.parts_.omega);
    v.box(s.box_);
    v.reals("clock", {&s.strain_, &s.time_, &s.dt_, &s.shear_rate_, &s.max_vna_, &s.max_slide_, &s.stop_strain_});
    v.integer("step", s.step_);
    v.integer("jam_run", s.jam_run_, 0);  // absent in checkpoints written before jam_steps existed
    v.integer("jam_window_steps", s.jam_win_steps_, 0LL);  // absent before the window test: a new window
    v.real("jam_window_strain", s.jam_win_strain_, s.strain_);
    v.solver("cg_warm_start", s.x_);
    v.solver("u_nonaffine", s.una_);
    v.contacts(s.pt_, s.hist_);
    v.observables(s.obs_, s.max_wna_);
  }

  // The step backup: copies of the visited state in buffers that persist between steps (no
  // allocation per step); restore() copies out of them, so they are never aliased by the live
  // state. hist is the contact history at the start of the step (the corrector's u_t at t).
  struct Backup {
    std::vector<Vec3View<Mem>> particles;
    std::vector<MultiVec<Mem>> solver;
    std::vector<double> reals;
    std::vector<long long> ints;
    Box box;
    ContactHistory<Mem> hist;
    PairTable<Mem> pt;  // shallow: the step rebuilds it into new views or updates its geometry
    int rebuilds = 0;
    Observables obs;
    double max_wna = 0;
  };
  struct SaveVisitor {
    Backup& b;
    size_t np = 0, ns = 0;
    void particles(const char*, const Vec3View<Mem>& v) {
      if (b.particles.size() <= np) b.particles.resize(np + 1);
      copy_into(b.particles[np++], v, "lfdem::bk_particles");
    }
    void solver(const char*, const MultiVec<Mem>& v) {
      if (b.solver.size() <= ns) b.solver.resize(ns + 1);
      copy_into(b.solver[ns++], v, "lfdem::bk_solver");
    }
    void box(const Box& x) { b.box = x; }
    void reals(const char*, std::initializer_list<double*> ps) {
      for (double* p : ps) b.reals.push_back(*p);
    }
    template <class T, class... D>
    void integer(const char*, const T& x, D...) { b.ints.push_back((long long)x); }
    template <class... D>
    void real(const char*, const double& x, D...) { b.reals.push_back(x); }
    void contacts(const PairTable<Mem>& pt, const ContactHistory<Mem>& h) {
      copy_into(b.hist.ut, h.ut, "lfdem::bk_ut");
      copy_into(b.hist.ur, h.ur, "lfdem::bk_ur");
      copy_into(b.hist.state, h.state, "lfdem::bk_state");
      b.pt = pt;
    }
    void observables(const Observables& o, const double& w) {
      b.obs = o;
      b.max_wna = w;
    }
  };
  struct RestoreVisitor {
    const Backup& b;
    size_t np = 0, ns = 0, nr = 0, ni = 0;
    void particles(const char*, const Vec3View<Mem>& v) { Kokkos::deep_copy(v, b.particles[np++]); }
    void solver(const char*, const MultiVec<Mem>& v) { Kokkos::deep_copy(v, b.solver[ns++]); }
    void box(Box& x) { x = b.box; }
    void reals(const char*, std::initializer_list<double*> ps) {
      for (double* p : ps) *p = b.reals[nr++];
    }
    template <class T, class... D>
    void integer(const char*, T& x, D...) { x = (T)b.ints[ni++]; }
    template <class... D>
    void real(const char*, double& x, D...) { x = b.reals[nr++]; }
    void contacts(PairTable<Mem>& pt, ContactHistory<Mem>& h) {  // fresh views: the backup stays private
      h.ut = clone(b.hist.ut, "lfdem::hist_ut");
      h.ur = clone(b.hist.ur, "lfdem::hist_ur");
      h.state = clone(b.hist.state, "lfdem::hist_state");
      pt = b.pt;
    }
    void observables(Observables& o, double& w) {
      o = b.obs;
      w = b.max_wna;
    }
  };

  struct ExportVisitor;
  struct ImportVisitor;

  Backup& save() {
    bk_.reals.clear();
    bk_.ints.clear();
    SaveVisitor v{bk_};
    visit_state(*this, v);
    bk_.rebuilds = nl_.rebuild_count();
    return bk_;
  }
  Backup bk_;

  void restore(const Backup& b) {
    RestoreVisitor v{b};
    visit_state(*this, v);
    if (nl_.rebuild_count() != b.rebuilds) force_rebuild_ = true;
    eval_current_ = false;  // R_, ic_ and the pair forces are those of the failed step
    parts_valid_ = false;
    update_pair_geometry<Exec, DIM>(parts_, box_, pt_);  // the step moved the geometry in place
    resize_pair_buffers();
  }

  double adapt_dt() const {
    const double g = std::fabs(shear_rate_);  // stress control: gamma_dot may be <= 0 (jam_steps)
    const double vm = std::max(max_vna_, max_slide_);
    double dt = vm > 0 ? p_.disp_max / vm : (g > 0 ? p_.disp_max / g : p_.disp_max);
    if (dt * g > p_.disp_max) dt = p_.disp_max / g;
    if (q_.dt_max > 0 && dt > q_.dt_max) dt = q_.dt_max;
    if (q_.dt_min > 0 && dt < q_.dt_min) dt = q_.dt_min;
    return dt;
  }

  // x += v dt (+ mode 1: x += (v dt - vpred dt_p)); wrap; lab v_x jumps by -cross * rate * lz.
  void move(double dt, double dtp, bool corrector, bool store_pred, double rate) {
    auto pos = parts_.pos, vel = parts_.vel, om = parts_.omega;
    auto vp = vpred_, wp = wpred_;
    auto cr = cross_;
    const Box b = box_;
    const double jump = rate * b.lz;
    Kokkos::parallel_for(
        "lfdem::move", Kokkos::RangePolicy<Exec>(0, n_), KOKKOS_LAMBDA(const int i) {
          double x = pos(i, 0), y = pos(i, 1), z = pos(i, 2);
          for (int a = 0; a < 3; ++a) {
            const double d = corrector ? vel(i, a) * dt - vp(i, a) * dtp : vel(i, a) * dt;
            if (a == 0) x += d;
            else if (a == 1) y += (DIM == 3 ? d : 0.0);
            else z += d;
          }
          const int c = b.wrap(x, y, z);
          pos(i, 0) = x;
          pos(i, 1) = DIM == 3 ? y : 0.0;
          pos(i, 2) = z;
          if (c != 0) vel(i, 0) -= c * jump;
          if (store_pred) {
            cr(i) = c;
            for (int a = 0; a < 3; ++a) {
              vp(i, a) = vel(i, a);
              wp(i, a) = om(i, a);
            }
          }
        });
  }

  // After the corrector changes the LE offset by dD, particles wrapped across z in the
  // predictor must follow the new offset.
  void shift_crossers(double dD) {
    if (dD == 0) return;
    auto pos = parts_.pos;
    auto cr = cross_;
    const Box b = box_;
    Kokkos::parallel_for(
        "lfdem::shift_crossers", Kokkos::RangePolicy<Exec>(0, n_), KOKKOS_LAMBDA(const int i) {
          if (cr(i) == 0) return;
          double x = pos(i, 0) - cr(i) * dD, y = pos(i, 1), z = pos(i, 2);
          b.wrap(x, y, z);
          pos(i, 0) = x;
        });
  }

  void refresh_pairs() {
    PairTable<Mem> old = pt_;
    bool rebuilt;
    if (force_rebuild_) {
      nl_.build(parts_, box_, strain_, pt_);
      rebuilt = true;
      force_rebuild_ = false;
    } else {
      rebuilt = nl_.update(parts_, box_, strain_, pt_);
    }
    if (rebuilt) {
      hist_ = reattach_contact_history<Exec>(old, hist_, pt_, n_, rolling_);
      resize_pair_buffers();
    } else {
      update_pair_geometry<Exec, DIM>(parts_, box_, pt_);
    }
    coulomb_update<Exec, DIM>(pt_, parts_, hist_, cp_);
  }

  // Why dt is not a positive finite number (an endless run otherwise: the strain never moves).
  std::string dt_diagnosis(double dt) const {
    std::ostringstream m;
    const double vm = std::max(max_vna_, max_slide_);
    m << "dt = " << fmtg(dt) << " at strain " << fmtg(strain_) << " (step " << step_ << "): ";
    if (!std::isfinite(vm) || vm > 1e150)
      m << "the largest non-affine velocity is " << fmtg(max_vna_) << " and sliding velocity "
        << fmtg(max_slide_) << " (|u|^2 overflowed), so disp_max / |u| = 0";
    else
      m << "largest non-affine velocity " << fmtg(max_vna_) << ", sliding velocity " << fmtg(max_slide_)
        << ", gamma_dot " << fmtg(shear_rate_) << ", dt_min " << fmtg(q_.dt_min) << ", dt_max " << fmtg(q_.dt_max);
    if (!u_.rate) m << " (stress sigma/sigma0 = " << fmtg(p_.control_value) << " too large?";
    else m << " (rate gammadot/gammadot0 = " << fmtg(p_.control_value) << " too large?";
    if (p_.lubrication == LubModel::None) m << " sd_coeff = " << fmtg(p_.sd_coeff) << " too small?";
    m << ")";
    return m.str();
  }

  void do_step() {
    const double g0 = shear_rate_;
    double dt = adapt_dt();
    if (!(dt > 0) || !std::isfinite(dt)) throw DivergenceError(dt_diagnosis(dt));
    double target = -1;  // strain increment to land on exactly
    if (stop_strain_ > strain_ && g0 * dt >= stop_strain_ - strain_) {
      target = stop_strain_ - strain_;
      dt = target / g0;
    }
    const double strain0 = strain_;
    if (p_.integrator == Integrator::Euler) {
      tangential_increment<Exec, DIM>(pt_, parts_, hist_, hist_.ut, hist_.ur, dt, g0, box_, cp_);
      lap(pht_.forces);
      box_.advance_shear(g0 * dt);
      move(dt, 0, false, false, g0);
      strain_ = target > 0 ? stop_strain_ : strain0 + g0 * dt;
      time_ += dt;
      dt_ = dt;
      lap(pht_.update);
      refresh_pairs();
      lap(pht_.neighbor);
      evaluate();
    } else {
      // predictor
      // u_t at t: the backup taken by step() holds exactly hist_.ut / ur (same pair table)
      const Vec3View<Mem> ut0 = bk_.hist.ut, ur0 = bk_.hist.ur;
      tangential_increment<Exec, DIM>(pt_, parts_, hist_, ut0, ur0, dt, g0, box_, cp_);
      lap(pht_.forces);
      box_.advance_shear(g0 * dt);
      move(dt, 0, false, true, g0);
      strain_ = strain0 + g0 * dt;
      lap(pht_.update);
      update_pair_geometry<Exec, DIM>(parts_, box_, pt_);
      coulomb_update<Exec, DIM>(pt_, parts_, hist_, cp_);
      lap(pht_.neighbor);
      evaluate();
      // corrector
      const double g1 = shear_rate_;
      const double gav = 0.5 * (g0 + g1);
      const bool land = target > 0 && gav > 0;  // gamma_dot may turn <= 0 in the predictor
      const double dtc = land ? target / gav : dt;
      const double dgam = gav * dtc;
      const double extra = dgam - g0 * dt;
      const double D_before = box_.shear_disp;
      box_.advance_shear(extra);
      shift_crossers(box_.shear_disp - D_before);
      {  // v = (v+ + v-)/2 (lab frame at X')
        auto vel = parts_.vel, om = parts_.omega;
        auto vp = vpred_, wp = wpred_;
        Kokkos::parallel_for(
            "lfdem::pc_average", Kokkos::RangePolicy<Exec>(0, n_), KOKKOS_LAMBDA(const int i) {
              for (int a = 0; a < 3; ++a) {
                vel(i, a) = 0.5 * (vel(i, a) + vp(i, a));
                om(i, a) = 0.5 * (om(i, a) + wp(i, a));
              }
            });
      }
      lap(pht_.update);
      tangential_increment<Exec, DIM>(pt_, parts_, hist_, ut0, ur0, dtc, gav, box_, cp_);
      lap(pht_.forces);
      move(dtc, dt, true, false, gav);
      strain_ = land ? stop_strain_ : strain0 + dgam;
      time_ += dtc;
      dt_ = dtc;
      lap(pht_.update);
      refresh_pairs();
      lap(pht_.neighbor);
      evaluate();
    }
    ++step_;
    ++pht_.steps;
    // the strain must move while gamma_dot > 0 (dt * gamma_dot below the strain's resolution
    // would run forever); stall_run_ is not restart state: it only decides when to stop
    if (g0 > 0 && !(strain_ > strain0)) {
      if (++stall_run_ >= 1000)
        throw DivergenceError("the strain does not advance: " + std::to_string(stall_run_) +
                              " steps at strain " + fmtg(strain_) + " with gamma_dot = " + fmtg(g0) +
                              " and dt = " + fmtg(dt) + " (dt * gamma_dot = " + fmtg(g0 * dt) +
                              " is below the resolution of the strain)");
    } else {
      stall_run_ = 0;
    }
    if (!u_.rate) {
      if (shear_rate_ > 0) {
        jam_run_ = 0;
      } else if (++jam_run_ >= p_.jam_steps) {
        throw DivergenceError("shear jammed: gamma_dot <= 0 for " + std::to_string(jam_run_) +
                              " consecutive steps (jam_steps) at strain " + fmtg(strain_) + " (gamma_dot = " +
                              fmtg(shear_rate_) + ")");
      }
      // gamma_dot may also flip sign from step to step around 0: the strain then stays put
      // although no run of jam_steps steps with gamma_dot <= 0 occurs. Net progress below
      // kJamNetStrain over a window of jam_steps steps (1000 if 0) is shear jamming too: a
      // flowing state advances ~1e-4 strain per step, so 1e4 times more per window.
      const int window = p_.jam_steps > 0 ? p_.jam_steps : 1000;
      if (++jam_win_steps_ >= window) {
        const double net = strain_ - jam_win_strain_;
        if (net < kJamNetStrain)
          throw DivergenceError("shear jammed: the strain advanced by only " + fmtg(net) + " over the last " +
                                std::to_string(jam_win_steps_) + " steps (jam_steps), at strain " +
                                fmtg(strain_) + " (gamma_dot = " + fmtg(shear_rate_) +
                                ", fluctuating around 0)");
        jam_win_steps_ = 0;
        jam_win_strain_ = strain_;
      }
    }
    obs_.step = step_;
    obs_.dt = dt_ / u_.X;
  }

  void evaluate();
  void term_forces(bool only_springs = false);
  void gather_term(const PairForceTerm<Exec, DIM>& t, bool accumulate, bool& torque_written);
  StressForces<Mem> stress_forces() const;
  void pack_forces(int col, bool accumulate) { pack_forces_into(b_, col, accumulate); }
  void pack_forces_into(const MultiVec<Mem>& B, int col, bool accumulate);
  void stress_parts(Observables& o);
  void remove_drift(const MultiVec<Mem>& X, int ncols);
  // per-force stress groups of the written rows (output_observables): the observables with
  // the groups rebooked, valid until the next evaluation; eval_current_: R_, ic_, the pair
  // forces belong to the current state (false after import/restore until the next evaluate)
  Observables parts_obs_;
  bool parts_valid_ = false, eval_current_ = false, ic_current_ = false;
  MultiVec<Mem> bp_, xp_;
  CGWorkspace<Exec> wsp_;

  // phase timers: lap(slot) charges the time since the previous lap to slot
  void lap_start() {
    Kokkos::fence();
    timer_.reset();
  }
  void lap(double& slot) {
    Kokkos::fence();
    slot += timer_.seconds();
    timer_.reset();
  }
  Kokkos::Timer timer_;
  PhaseTimes pht_;
  std::vector<int> perm_;  // internal particle index -> index in the input configuration (I/O order)
  bool use_ic0_ = false;
  BlockIC0<Exec, DIM> ic_;

  SimParams p_, q_;
  Units u_;
  HydroSettings hs_;
  ContactParams cp_;      // contact mechanics (history, Coulomb update), internal units
  RepulsionParams rp_;    // the repulsion term's parameters (LF_DEM's potential energy)
  PairTermList<Exec, DIM> terms_;  // pair force terms in evaluation order, springs first
  ContactSpringsTerm<Exec, DIM>* springs_ = nullptr;  // terms_.front()
  bool rolling_ = false;
  int n_ = 0;
  Box box_;
  double volume_ = 1, phi_ = 0;
  double strain_ = 0, time_ = 0, dt_ = 0;
  long step_ = 0;
  double stop_strain_ = -1;
  double target_stress_ = 0;
  double shear_rate_ = 1;
  double max_vna_ = 0, max_slide_ = 0;
  double max_wna_ = 0;  // max |W~| of the last evaluation (an observable only)
  int jam_run_ = 0;  // consecutive steps ending with gamma_dot <= 0 (stress control)
  // net-progress window of the jamming test (stress control): steps in it, strain at its start
  static constexpr double kJamNetStrain = 1e-5;
  long long jam_win_steps_ = 0;
  double jam_win_strain_ = 0;
  int stall_run_ = 0;  // consecutive steps with gamma_dot > 0 that left the strain unchanged
  bool force_rebuild_ = false;
  Observables obs_;

  Particles<Mem> parts_;
  NeighborList<Exec, DIM> nl_;
  PairTable<Mem> pt_;
  ContactHistory<Mem> hist_;
  ResistanceOperator<Exec, DIM> R_;
  CGWorkspace<Exec> ws_;
  MultiVec<Mem> b_, x_, una_;
  Vec3View<Mem> fbuf_, tbuf_, vpred_, wpred_;
  IView1D<Mem> cross_;
};

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::pack_forces_into(const MultiVec<Mem>& Bv, int col, bool accumulate) {
  auto F = fbuf_, T = tbuf_;
  auto B = Bv;
  const int c = col;
  Kokkos::parallel_for(
      "lfdem::pack_forces", Kokkos::RangePolicy<Exec>(0, n_), KOKKOS_LAMBDA(const int i) {
        const double f[3] = {F(i, 0), F(i, 1), F(i, 2)}, t[3] = {T(i, 0), T(i, 1), T(i, 2)};
        double o[ND];
        pack_ft<DIM>(f, t, o);
        for (int a = 0; a < ND; ++a) {
          if (accumulate) B(i * ND + a, c) += o[a];
          else B(i * ND + a, c) = o[a];
        }
      });
}

// Per-pair forces of every active pair force term (only the springs': what snapshots need).
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::term_forces(bool only_springs) {
  for (auto& t : terms_) {
    if (t->active()) t->compute(pt_, parts_, hist_);
    if (only_springs) break;
  }
}

// A term's per-pair forces (and torques, if it has any) summed per particle into fbuf_/tbuf_.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::gather_term(const PairForceTerm<Exec, DIM>& t, bool accumulate, bool& torque_written) {
  const auto& f = t.forces();
  Vec3View<Mem> none;
  if (f.torques()) {
    if (accumulate && !torque_written) Kokkos::deep_copy(tbuf_, 0.0);  // the first torques
    gather_pair_forces<Exec, DIM>(pt_, f.f0, f.t0, f.t1, fbuf_, tbuf_, accumulate);
    torque_written = true;
  } else {
    gather_pair_forces<Exec, DIM>(pt_, f.f0, none, none, fbuf_, none, accumulate);
  }
}

// The terms' forces as the stress sums book them: x.F in each term's group.
template <class Exec, int DIM>
StressForces<typename Exec::memory_space> SimImpl<Exec, DIM>::stress_forces() const {
  StressForces<Mem> sf;
  for (const auto& t : terms_)
    if (t->active()) sf.add(t->forces().f0, t->group(), t->share_by_radius());
  return sf;
}

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::evaluate() {
  const bool stress = !u_.rate;
  // --- rate-independent forces: the pair force terms (springs with their torques, repulsion, ...)
  term_forces();
  {
    bool first = true, torque_written = false;
    for (const auto& t : terms_) {
      if (!t->active()) continue;
      gather_term(*t, !first, torque_written);
      first = false;
    }
    if (first) Kokkos::deep_copy(fbuf_, 0.0);
    if (!torque_written) Kokkos::deep_copy(tbuf_, 0.0);  // no term with torques (or no pairs)
  }
  pack_forces(0, false);
  lap(pht_.forces);
  // --- resistance and the rate-proportional right-hand side
  R_.build(parts_, pt_, hist_.state, hs_);
  const int ncols = stress ? 2 : 1;
  R_.hydro_rhs(b_, stress ? 1 : 0, !stress);
  lap(pht_.resistance);
  // --- solve
  CGResult cg;
  cg.ncols = ncols;
  ++pht_.evaluations;
  if (R_.has_pair_blocks()) {
    bool ic = use_ic0_;
    if (ic) {
      ic = ic_.factor(R_);
      ic_current_ = ic;
      if (!ic) ++pht_.ic0_failed;  // not SPD even shifted: block Jacobi for this solve
      else if (ic_.shift() > 0) ++pht_.ic0_shifted;
      lap(pht_.precond);
    }
    if (ic)
      cg = pcg_solve<Exec>(IC0PreconditionedOperator<Exec, DIM>{R_, ic_}, b_, x_, ncols, p_.cg_tol,
                           p_.cg_max_iter, ws_);
    else
      cg = pcg_solve<Exec>(R_, b_, x_, ncols, p_.cg_tol, p_.cg_max_iter, ws_);
    pht_.cg_iterations += cg.total_iterations();
    if (!cg.converged) {
      std::ostringstream m;
      m << "CG did not converge: ";
      for (int c = 0; c < ncols; ++c)
        m << (c ? ", " : "") << (ncols == 2 ? (c == 0 ? "rate-independent" : "rate-proportional") : "rhs")
          << " column " << cg.iterations[c] << " iterations, relative residual " << fmtg(cg.residual[c]);
      m << " (tol " << fmtg(p_.cg_tol) << ", max_iter " << p_.cg_max_iter << (cg.breakdown ? ", breakdown" : "")
        << ") at strain " << fmtg(strain_);
      throw DivergenceError(m.str());
    }
    remove_drift(x_, ncols);
  } else {
    R_.precondition(b_, x_, ncols);  // exact: block-diagonal operator
  }
  lap(pht_.solve);
  // --- stresses
  StressColumn cols[2];
  if (stress) {
    cols[0].affine = 0; cols[0].forces = 1;
    cols[1].affine = 1; cols[1].forces = 0;
  } else {
    cols[0].affine = 1; cols[0].forces = 1;
  }
  const StressSums ss = stress_sums<Exec, DIM>(R_, x_, ncols, cols, stress_forces());
  lap(pht_.stress);
  // the groups an evaluation books: contact (springs' and dashpots' x.F), hydro, and each
  // term's group; the dashpot group is filled by stress_parts() only
  bool used[kNumStressGroups] = {};
  used[GroupContact] = used[GroupHydro] = true;
  for (const auto& t : terms_) used[t->group()] = true;
  double S[2][kNumStressGroups][6] = {};
  for (int c = 0; c < 2; ++c)
    for (int g = 0; g < kNumStressGroups; ++g)
      for (int k = 0; k < 6; ++k) S[c][g][k] = ss.v[c][g][k] / volume_;
  const int cp = stress ? 1 : 0;  // the column holding the unit-rate affine part
  S[cp][GroupHydro][2] += 1.0 / (6 * M_PI);  // solvent 2 eta0 E^ (E^_xz = 1/2)
  if (p_.einstein_term) S[cp][GroupHydro][2] += 5 * phi_ / (6 * M_PI) * 0.5;
  double rate = 1.0;
  if (stress) {
    double ri = 0, rpz = 0;
    for (int g = 0; g < kNumStressGroups; ++g) {
      if (!used[g]) continue;
      ri += S[0][g][2];
      rpz += S[1][g][2];
    }
    rate = (target_stress_ - ri) / rpz;
    if (!std::isfinite(rate))
      throw DivergenceError("non-finite shear rate (" + fmtg(rate) + ") at strain " + fmtg(strain_));
    if (!(rate > 0) && p_.jam_steps == 0)
      throw DivergenceError("shear jammed: gamma_dot <= 0 at strain " + fmtg(strain_) + " (gamma_dot = " +
                            fmtg(rate) + ")");
  }
  double tot[kNumStressGroups][6] = {};
  for (int g = 0; g < kNumStressGroups; ++g)
    for (int k = 0; k < 6; ++k) tot[g][k] = stress ? S[0][g][k] + rate * S[1][g][k] : S[0][g][k];
  // --- velocities: U~ = U_RI + rate U_RP; lab v = U~ + rate z x^, w = W~ + rate/2 y^
  {
    auto X = x_;
    auto U = una_;
    auto pos = parts_.pos, vel = parts_.vel, om = parts_.omega;
    const bool two = stress;
    const double g = rate;
    double vmax2 = 0, wmax2 = 0;
    int bad = 0;
    Kokkos::parallel_reduce(
        "lfdem::velocities", Kokkos::RangePolicy<Exec>(0, n_),
        KOKKOS_LAMBDA(const int i, double& m2, double& w2, int& nbad) {
          double o[ND];
          for (int a = 0; a < ND; ++a) {
            o[a] = two ? X(i * ND + a, 0) + g * X(i * ND + a, 1) : X(i * ND + a, 0);
            U(i * ND + a, 0) = o[a];
            if (!kx::isfinite(o[a])) ++nbad;
          }
          double u[3], w[3];
          unpack_ft<DIM>(o, u, w);
          vel(i, 0) = u[0] + g * pos(i, 2);
          vel(i, 1) = u[1];
          vel(i, 2) = u[2];
          om(i, 0) = w[0];
          om(i, 1) = w[1] + 0.5 * g;
          om(i, 2) = w[2];
          const double s2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
          if (s2 > m2) m2 = s2;
          const double r2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
          if (r2 > w2) w2 = r2;
        },
        Kokkos::Max<double>(vmax2), Kokkos::Max<double>(wmax2), Kokkos::Sum<int>(bad));
    if (bad > 0)
      throw DivergenceError("non-finite velocities (" + std::to_string(bad) + " components) at strain " +
                            fmtg(strain_));
    max_vna_ = std::sqrt(std::max(vmax2, 0.0));
    max_wna_ = std::sqrt(std::max(wmax2, 0.0));
  }
  // --- contact statistics: sliding speed, min gap, max overlap, interacting pairs, max |u_t|
  double smax2 = 0, gmin = 1e300, omax = 0, utmax2 = 0, energy = 0;
  int ninter = 0;
  if (pt_.npairs > 0) {
    auto p0 = pt_.p0, p1 = pt_.p1;
    auto nvec = pt_.nvec;
    auto dist = pt_.dist;
    auto xiv = pt_.xi;
    auto image = pt_.image;
    auto st = hist_.state;
    auto ut = hist_.ut, ur = hist_.ur;
    auto vel = parts_.vel, om = parts_.omega;
    auto rad = parts_.radius;
    const double dv = rate * box_.lz, lmg = q_.lub_max_gap;
    const bool fr = cp_.frictional();
    // LF_DEM's potential energy (its getPotentialEnergy, internal units): per contact
    // kn abar^2 xi^2 / 2 (+ kt abar |u_t|^2 / 2 and kr abar |u_r|^2 / 2 when state >= 2), per
    // interaction with repulsion G lambda exp(-h/lambda) (h > 0) or G lambda (1 - h) (h <= 0),
    // G = a0 a1/(a0 + a1), without the amplitude (LF_DEM's RepulsiveForce::calcEnergy)
    const double ekn = cp_.kn, ekt = cp_.kt, ekr = cp_.kr, elam = rp_.length;
    const bool erep = rp_.active(), eroll = rolling_ && ur.extent(0) > 0;
    Kokkos::parallel_reduce(
        "lfdem::contact_stats", Kokkos::RangePolicy<Exec>(0, pt_.npairs),
        KOKKOS_LAMBDA(const int k, double& s2, double& gm, double& om_, double& u2, int& ni, double& en) {
          const int i = p0(k), j = p1(k);
          const double xi = xiv(k);
          const bool in_range = pair_in_range(dist(k), rad(i), rad(j), lmg);
          if (in_range && xi < gm) gm = xi;
          if (in_range || st(k) >= 1) {
            ++ni;
            if (erep) {
              const double a0 = rad(i), a1 = rad(j), h = dist(k) - a0 - a1, G = a0 * a1 / (a0 + a1);
              en += h > 0 ? G * elam * kx::exp(-h / elam) : G * elam * (1 - h);
            }
          }
          if (st(k) >= 1) {
            if (-xi > om_) om_ = -xi;
            const double t2 = ut(k, 0) * ut(k, 0) + ut(k, 1) * ut(k, 1) + ut(k, 2) * ut(k, 2);
            if (t2 > u2) u2 = t2;
            const double ab = 0.5 * (rad(i) + rad(j));
            en += 0.5 * ekn * ab * ab * xi * xi;
            if (st(k) >= 2) {
              en += 0.5 * ekt * ab * t2;
              if (eroll) en += 0.5 * ekr * ab * (ur(k, 0) * ur(k, 0) + ur(k, 1) * ur(k, 1) + ur(k, 2) * ur(k, 2));
            }
            if (fr) {
              const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
              double wt[3];
              tangential_slip_velocity(vel, om, rad, i, j, n, image(k, 2) * dv, wt);
              double t2 = 0;
              for (int a = 0; a < 3; ++a) t2 += wt[a] * wt[a];
              if (t2 > s2) s2 = t2;
            }
          }
        },
        Kokkos::Max<double>(smax2), Kokkos::Min<double>(gmin), Kokkos::Max<double>(omax),
        Kokkos::Max<double>(utmax2), Kokkos::Sum<int>(ninter), Kokkos::Sum<double>(energy));
  }
  // Kokkos reducers start from their identity (-DBL_MAX for Max), not from the initial value
  smax2 = std::max(smax2, 0.0);
  omax = std::max(omax, 0.0);
  utmax2 = std::max(utmax2, 0.0);
  max_slide_ = std::sqrt(smax2);
  shear_rate_ = rate;
  const ContactCounts cc = count_contacts<Exec>(hist_, pt_.npairs);
  if (omax > p_.max_overlap_abort)
    throw DivergenceError("overlap " + fmtg(omax) + " beyond max_overlap_abort " + fmtg(p_.max_overlap_abort) +
                          " at strain " + fmtg(strain_));
  // --- observables (input units: stress in sigma0, rate in gammadot0, times in t*)
  Observables o;
  o.strain = strain_;
  o.time = time_ / u_.X;
  o.dt = dt_ / u_.X;
  o.shear_rate = u_.rate ? u_.X : rate;
  const double f = 6 * M_PI / rate;
  double sxz = 0, sxx = 0, syy = 0, szz = 0;
  for (int g = 0; g < kNumStressGroups; ++g) {
    if (!used[g]) continue;
    sxz += tot[g][2];
    sxx += tot[g][0];
    syy += tot[g][3];
    szz += tot[g][5];
  }
  o.viscosity = f * sxz;
  o.viscosity_contact = f * tot[GroupContact][2];
  o.viscosity_hydro = f * tot[GroupHydro][2];
  o.viscosity_repulsive = f * tot[GroupRepulsive][2];
  o.N1 = f * (sxx - szz);
  o.N2 = f * (szz - syy);
  o.Z = 2.0 * cc.frictional / n_;
  o.contact_number = 2.0 * cc.contacts / n_;
  o.frictional_contact_number = o.Z;
  o.n_interactions = ninter;
  o.n_contacts = cc.contacts;
  // stresses in sigma0: internal stress x 6 pi (x X under rate control, where F* = F_H)
  {
    const double us = 6 * M_PI * u_.X;
    for (int k = 0; k < 6; ++k) {
      bool any = false;
      for (int g = 0; g < kNumStressGroups; ++g) {
        if (!used[g]) continue;
        o.stress[1 + g][k] = us * tot[g][k];
        o.stress[0][k] = any ? o.stress[0][k] + o.stress[1 + g][k] : o.stress[1 + g][k];
        any = true;
      }
    }
    // stored order xx, xy, xz, yz, yy, zz (LF_DEM's) from the sums' xx, xy, xz, yy, yz, zz
    for (int g = 0; g < Observables::kStressGroups; ++g) std::swap(o.stress[g][3], o.stress[g][4]);
    auto trace = [](const double* t) { return t[0] + t[4] + t[5]; };
    o.pressure = -trace(o.stress[0]) / 3;
    o.pressure_contact = -trace(o.stress[1]) / 3;
  }
  o.max_velocity = max_vna_ * u_.X;   // input units: v_in = v_internal X (rate control)
  o.max_angular_velocity = max_wna_ * u_.X;
  o.max_tangential_displacement = std::sqrt(utmax2);
  o.energy = energy;
  o.min_gap = gmin < 1e299 ? gmin : 0.0;
  o.max_overlap = omax;
  o.cg_iterations = cg.total_iterations();
  o.cg_residual = cg.ncols > 0 ? (ncols == 2 ? cg.max_residual() : cg.residual[0]) : 0.0;
  o.step = step_;
  obs_ = o;
  eval_current_ = true;
  parts_valid_ = false;
  lap(pht_.update);
}

// The drag-weighted mean translation of a CG solution. Every right-hand side is a sum of
// pair forces, equal and opposite on the two particles (springs, repulsion, R_FE:E and the
// dashpots' -R_dash.U^inf alike), and the pair blocks resist only relative motion, so summing
// R_FU U = F over particles leaves sum_i sd a_i U_i = 0: the exact solution has no drag-weighted
// mean translation. A uniform translation is R_FU's softest mode (eigenvalue ~ sd a), so CG
// stopped at a relative residual leaves most of its error there: with LF_DEM's sd_coeff = 1e-8
// a mean velocity of ~0.7 a_s gammadot0 (2D, sigma/sigma0 = 100), 17 % of max_velocity, that
// the exact solve (LF_DEM's Cholesky) does not have. It moves no stress (the stresslets see
// relative velocities only) but shortens dt through max_velocity and shifts every particle.
// Removing it projects the solution onto the subspace that holds the exact one.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::remove_drift(const MultiVec<Mem>& X, int ncols) {
  constexpr int NT = DIM == 3 ? 3 : 2;  // translational unknowns per particle (2D: U_x, U_z)
  auto rad = parts_.radius;
  for (int c = 0; c < ncols; ++c) {
    double m[3] = {0, 0, 0}, w = 0;
    const int cc = c;
    reduce_rows<Exec>(
        "lfdem::drift", n_,
        KOKKOS_LAMBDA(const int i, double& a0, double& a1, double& a2, double& aw) {
          const double a = rad(i);
          a0 += a * X(i * ND + 0, cc);
          a1 += a * X(i * ND + 1, cc);
          a2 += NT == 3 ? a * X(i * ND + 2, cc) : 0.0;  // 2D: (U_x, U_z, W_y), two translations
          aw += a;
        },
        m[0], m[1], m[2], w);
    if (!(w > 0)) continue;
    const double d0 = m[0] / w, d1 = m[1] / w, d2 = m[2] / w;
    Kokkos::parallel_for(
        "lfdem::remove_drift", Kokkos::RangePolicy<Exec>(0, n_), KOKKOS_LAMBDA(const int i) {
          X(i * ND + 0, cc) -= d0;
          X(i * ND + 1, cc) -= d1;
          if (NT == 3) X(i * ND + 2, cc) -= d2;
        });
  }
}

// Per-force stress groups (LF_DEM's booking, docs/interfaces.md "Stress groups"). evaluate()
// books the lubrication stresslet -R_SU.U~ of the whole non-affine velocity as hydro. The
// velocity is linear in the forces, U~ = U_springs + U_repulsion + U_dashpot + U_flow, each the
// solution of R_FU U = (that force); LF_DEM books the stresslet of each part with its force.
// Here U_springs, U_repulsion and U_dashpot (the response to the dashpots' -R_dash.U^inf) are
// solved with the operator of the current state, their stresslets (stress_sums with neither
// affine nor force terms: the hydro group of a column is exactly -R_SU.U of that column) move
// to contact, repulsive and dashpot, and hydro keeps the rest, so the total is unchanged
// bit for bit and hydro = solvent + R_SE:E^ + the stresslet of U_flow (to the CG tolerance).
// Scaling as in evaluate(): springs and repulsion are rate-independent, the dashpot part is
// rate-proportional (x gamma_dot under stress control; the rate-controlled solve is at unit
// rate in internal units). A component that does not converge makes the groups NaN (the
// total stays): the split is then unknown, not wrong.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::stress_parts(Observables& o) {
  for (int k = 0; k < 6; ++k) o.stress[1 + GroupDashpot][k] = 0;
  o.viscosity_dashpot = 0;
  if (n_ == 0 || !R_.has_pair_blocks()) return;  // no lubricated pair: no stresslet to move
  if (!eval_current_) {  // after a restart or a restore: the forces and operator of this state
    term_forces();
    R_.build(parts_, pt_, hist_.state, hs_);
    ic_current_ = false;
    eval_current_ = true;
  }
  if (R_.lubricated_pairs() == 0) return;
  // components: the active pair force terms in list order (each to its group), then the
  // dashpots (group dashpot). Under stress control the solve of this state already holds
  // U_RI = the sum of the terms' velocities (x_ column 0, the checkpointed warm start after a
  // restart), so with two or more terms the last one's stresslet is U_RI's minus the others'
  // and one two-column pass per two components solves the rest (rate control: the single
  // solve mixes all, so every component is solved).
  std::vector<const PairForceTerm<Exec, DIM>*> active;
  for (const auto& t : terms_)
    if (t->active()) active.push_back(t.get());
  const int nterms = (int)active.size();
  const bool last_by_difference = !u_.rate && nterms >= 2;
  const int ndash = nterms;  // component index of the dashpots
  std::vector<int> comp;     // components to solve
  for (int q = 0; q < nterms - (last_by_difference ? 1 : 0); ++q) comp.push_back(q);
  if (R_.dashpot_pairs() > 0) comp.push_back(ndash);
  const int nc = (int)comp.size();
  std::vector<std::array<double, 6>> gu(nterms + 1, std::array<double, 6>{});  // stresslet sums per component
  if (last_by_difference) {
    StressColumn c1[2];
    const StressSums sri = stress_sums<Exec, DIM>(R_, x_, 1, c1, StressForces<Mem>());
    for (int k = 0; k < 6; ++k) gu[nterms - 1][k] = sri.v[0][GroupHydro][k];  // minus the others' below
  }
  if (nc == 0 && !last_by_difference) return;
  const int nrows = n_ * ND;
  if ((int)bp_.extent(0) != nrows) {
    bp_ = MultiVec<Mem>("lfdem::parts_rhs", nrows, 2);
    xp_ = MultiVec<Mem>("lfdem::parts_sol", nrows, 2);
  }
  if (use_ic0_ && !ic_current_ && nc > 0) ic_current_ = ic_.factor(R_);
  bool ok = true;
  for (int c0 = 0; c0 < nc; c0 += 2) {
    const int m = std::min(2, nc - c0);
    for (int c = 0; c < m; ++c) {
      const int q = comp[c0 + c];
      if (q < nterms) {
        bool torque_written = false;
        gather_term(*active[q], false, torque_written);
        if (!torque_written) Kokkos::deep_copy(tbuf_, 0.0);  // central force: no torque
        pack_forces_into(bp_, c, false);
      } else {
        R_.hydro_rhs(bp_, c, false, RhsDashpot);
      }
    }
    Kokkos::deep_copy(xp_, 0.0);
    wsp_.resize(nrows, m);
    CGResult cg;
    if (use_ic0_ && ic_current_)
      cg = pcg_solve<Exec>(IC0PreconditionedOperator<Exec, DIM>{R_, ic_}, bp_, xp_, m, p_.cg_tol, p_.cg_max_iter,
                           wsp_);
    else
      cg = pcg_solve<Exec>(R_, bp_, xp_, m, p_.cg_tol, p_.cg_max_iter, wsp_);
    pht_.stress_parts_cg_iterations += cg.total_iterations();
    if (!cg.converged) ok = false;
    remove_drift(xp_, m);
    StressColumn cols[2];  // neither affine nor force terms: hydro group = -R_SU.U of the column
    const StressSums ss = stress_sums<Exec, DIM>(R_, xp_, m, cols, StressForces<Mem>());
    for (int c = 0; c < m; ++c)
      for (int k = 0; k < 6; ++k) gu[comp[c0 + c]][k] = ss.v[c][GroupHydro][k];
  }
  if (last_by_difference)
    for (int q = 0; q < nterms - 1; ++q)
      for (int k = 0; k < 6; ++k) gu[nterms - 1][k] -= gu[q][k];  // U_last = U_RI - the others
  if (!ok) {
    for (int g = 1; g < Observables::kStressGroups; ++g)
      for (int k = 0; k < 6; ++k) o.stress[g][k] = NAN;
    o.viscosity_contact = o.viscosity_hydro = o.viscosity_repulsive = o.viscosity_dashpot = NAN;
    o.pressure_contact = NAN;
    return;
  }
  // to the output units of evaluate(): stress x 6 pi X; rate-proportional parts x gamma_dot
  const double us = 6 * M_PI * u_.X / volume_;
  const double rp = u_.rate ? 1.0 : shear_rate_;
  const int order[6] = {0, 1, 2, 4, 3, 5};  // stored xx, xy, xz, yz, yy, zz <- sums' xx, xy, xz, yy, yz, zz
  for (int q = 0; q <= nterms; ++q) {
    if (q == ndash && R_.dashpot_pairs() == 0) continue;
    const int group = 1 + (q < nterms ? (int)active[q]->group() : (int)GroupDashpot);
    const double f = us * (q == ndash ? rp : 1.0);
    for (int k = 0; k < 6; ++k) {
      const double d = f * gu[q][order[k]];
      o.stress[group][k] += d;
      o.stress[1 + GroupHydro][k] -= d;
    }
  }
  const double g = o.shear_rate;
  o.viscosity_contact = o.stress[1 + GroupContact][2] / g;
  o.viscosity_hydro = o.stress[1 + GroupHydro][2] / g;
  o.viscosity_repulsive = o.stress[1 + GroupRepulsive][2] / g;
  o.viscosity_dashpot = o.stress[1 + GroupDashpot][2] / g;
  const double* c = o.stress[1 + GroupContact];
  o.pressure_contact = -(c[0] + c[4] + c[5]) / 3;
}

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::snapshot(HostFrame& f) const {
  f.dim = DIM;
  f.N = n_;
  f.lx = box_.lx;
  f.ly = box_.ly;
  f.lz = box_.lz;
  f.shear_disp = box_.shear_disp;
  f.strain = strain_;
  f.time = time_ / u_.X;
  f.shear_rate = obs_.shear_rate;
  f.step = step_;
  f.obs = obs_;
  // velocities in the input unit: internal times are t_in * X (rate control), so v_in = v_int * X
  const double vs = u_.X;
  auto hp = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.pos);
  auto hv = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.vel);
  auto hw = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.omega);
  auto hr = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.radius);
  auto hs = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), parts_.species);
  f.pos.resize(3 * n_);
  f.vel.resize(3 * n_);
  f.omega.resize(3 * n_);
  f.radius.resize(n_);
  f.species.resize(n_);
  for (int i = 0; i < n_; ++i) {  // back to the input order
    const int o = perm_[i];
    for (int a = 0; a < 3; ++a) {
      f.pos[3 * o + a] = hp(i, a);
      f.vel[3 * o + a] = hv(i, a) * vs;
      f.omega[3 * o + a] = hw(i, a) * vs;
    }
    f.radius[o] = hr(i);
    f.species[o] = hs(i);
  }
  // contacts: spring + dashpot forces (force unit of the input: rate control F_H -> F_R is x X)
  f.c_p0.clear(); f.c_p1.clear(); f.c_state.clear(); f.c_fn.clear(); f.c_ft.clear(); f.c_image.clear();
  const int np = pt_.npairs;
  if (np == 0) return;
  Kokkos::View<double* [4], Kokkos::LayoutRight, Mem> dash("lfdem::snap_dash", np);
  {
    auto kd = R_.kind;
    auto D0 = R_.d0, OF = R_.off;
    auto U = una_;
    auto p0 = pt_.p0, p1 = pt_.p1;
    auto nvec = pt_.nvec;
    auto dist = pt_.dist;
    auto st = hist_.state;
    const double g = shear_rate_;
    const bool have = R_.npairs() == np;
    Kokkos::parallel_for(
        "lfdem::snap_dashpot", Kokkos::RangePolicy<Exec>(0, np), KOKKOS_LAMBDA(const int k) {
          for (int a = 0; a < 4; ++a) dash(k, a) = 0;
          if (!have || st(k) < 1 || kd(k) != PairDashpot) return;
          const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
          double u0[3], w0[3], u1[3], w1[3];
          {
            const int r0 = p0(k) * ND, r1 = p1(k) * ND;
            double a0v[ND], a1v[ND];
            for (int a = 0; a < ND; ++a) { a0v[a] = U(r0 + a, 0); a1v[a] = U(r1 + a, 0); }
            unpack_ft<DIM>(a0v, u0, w0);
            unpack_ft<DIM>(a1v, u1, w1);
          }
          // total velocity up to a rigid motion: U~ + rate (0, W^) at p0, U~ + rate (dz x^, W^) at p1
          double F[3], T[3];
          dashpot_force_p0<DIM>(D0, OF, k, u0, w0, u1, w1, true, 0.5 * g, g * dist(k) * n[2], F, T);
          const double fn = -(F[0] * n[0] + F[1] * n[1] + F[2] * n[2]);
          dash(k, 0) = fn;
          for (int a = 0; a < 3; ++a) dash(k, 1 + a) = F[a] + fn * n[a];
        });
  }
  auto hd = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), dash);
  auto hst = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hist_.state);
  auto hp0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt_.p0);
  auto hp1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt_.p1);
  auto him = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt_.image);
  auto hfn = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), springs_->pair_forces().fn);
  auto hft = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), springs_->pair_forces().ft);
  const double fs = u_.X;  // internal force unit F_H = X F_R under rate control
  // in input indices with p0 < p1: a pair whose order flips is seen from the other particle
  // (tangential force on the new p0 and image of the new p1 change sign)
  std::vector<long long> contacts;
  for (int k = 0; k < np; ++k)
    if (hst(k) >= 1) contacts.push_back(k);
  const auto order = map_pairs(
      contacts, [&](long long k) { return hp0(k); }, [&](long long k) { return hp1(k); },
      [&](int i) { return perm_[i]; });
  for (const MappedPair& e : order) {
    const int k = (int)e.k;
    const double sg = e.sign;
    f.c_p0.push_back(e.p0);
    f.c_p1.push_back(e.p1);
    f.c_state.push_back(hst(k));
    f.c_fn.push_back((hfn(k) + hd(k, 0)) * fs);
    for (int a = 0; a < 3; ++a) {
      f.c_ft.push_back(sg * (hft(k, a) + hd(k, 1 + a)) * fs);
      f.c_image.push_back((int)sg * him(k, a));
    }
  }
}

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
  void contacts(const PairTable<Mem>& pt, const ContactHistory<Mem>& hist) {
    auto hst = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hist.state);
    auto hp0 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p0);
    auto hp1 = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), pt.p1);
    auto hut = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hist.ut);
    auto hur = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), hist.ur);
    std::vector<long long> keys, st;
    std::vector<double> ut, ur;
    for (int k = 0; k < pt.npairs; ++k) {  // only pairs with state >= 1 carry information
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
  void contacts(PairTable<Mem>& pt, ContactHistory<Mem>& hist) {
    // rebuild the pair table (results do not depend on when it was built), re-attach history
    const int n = sim.n_;
    sim.nl_ = NeighborList<Exec, DIM>(sim.q_.lub_max_gap);
    sim.nl_.build(sim.parts_, sim.box_, sim.strain_, pt);
    sim.force_rebuild_ = false;
    const auto& keys = state_ints(s, "contact_pairs");
    const auto& st = state_ints(s, "contact_state");
    const auto& ut = state_reals(s, "contact_ut");
    const auto& ur = state_reals(s, "contact_ur");
    const size_t m = st.size();
    if (keys.size() != 2 * m || ut.size() != 3 * m || ur.size() != 3 * m)
      throw InputError("restart state: inconsistent contact history sizes");
    PairTable<Mem> old;
    old.npairs = (int)m;
    old.p0 = IView1D<Mem>("lfdem::imp_p0", m);
    old.p1 = IView1D<Mem>("lfdem::imp_p1", m);
    ContactHistory<Mem> oh = make_contact_history<Exec>((int)m, sim.rolling_);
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
    hist = m > 0 ? reattach_contact_history<Exec>(old, oh, pt, n, sim.rolling_)
                 : make_contact_history<Exec>(pt.npairs, sim.rolling_);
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
  resize_pair_buffers();
  // forces and resistance of the current state (needed by snapshot); velocities are restored
  term_forces(/*only_springs=*/true);
  R_.build(parts_, pt_, hist_.state, hs_);
  eval_current_ = false;  // the other terms' forces and the IC(0) factor are not restored
  parts_valid_ = false;
}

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

namespace {
using detail::SimImpl;
template <int DIM, class Source>
std::unique_ptr<SimulationBase> make_dim(const SimParams& p, const Source& c) {
  if (p.backend == "serial") {
#if defined(KOKKOS_ENABLE_SERIAL)
    return std::unique_ptr<SimulationBase>(new SimImpl<Kokkos::Serial, DIM>(p, c));
#else
    throw InputError("backend = \"serial\" but Kokkos was built without the Serial backend");
#endif
  }
  if (p.backend == "default" || p.backend.empty())
    return std::unique_ptr<SimulationBase>(new SimImpl<Kokkos::DefaultExecutionSpace, DIM>(p, c));
  throw InputError("backend must be \"default\" or \"serial\", got \"" + p.backend + "\"");
}

}  // namespace

Simulation::Simulation(const SimParams& p, const InitialConfig& c) {
  if (p.dim == 2) impl_ = make_dim<2>(p, c);
  else if (p.dim == 3) impl_ = make_dim<3>(p, c);
  else throw InputError("dim must be 2 or 3, got " + std::to_string(p.dim));
}
Simulation::Simulation(const SimParams& p, const RestartState& s) {
  if (p.dim == 2) impl_ = make_dim<2>(p, s);
  else if (p.dim == 3) impl_ = make_dim<3>(p, s);
  else throw InputError("dim must be 2 or 3, got " + std::to_string(p.dim));
}
Simulation::~Simulation() = default;
Simulation::Simulation(Simulation&&) noexcept = default;
Simulation& Simulation::operator=(Simulation&&) noexcept = default;

void Simulation::step() { impl_->step(); }
void Simulation::set_next_stop_strain(double s) { impl_->set_next_stop_strain(s); }
double Simulation::strain() const { return impl_->strain(); }
double Simulation::time() const { return impl_->time(); }
long Simulation::steps() const { return impl_->steps(); }
const Observables& Simulation::observables() const { return impl_->observables(); }
Observables Simulation::output_observables() { return impl_->output_observables(); }
void Simulation::snapshot(HostFrame& f) const { impl_->snapshot(f); }
void Simulation::export_state(RestartState& s) const { impl_->export_state(s); }
void Simulation::import_state(const RestartState& s) { impl_->import_state(s); }
std::string Simulation::active_terms() const { return impl_->active_terms(); }
const SimParams& Simulation::params() const { return impl_->params(); }
const PhaseTimes& Simulation::phase_times() const { return impl_->phase_times(); }
void Simulation::reset_phase_times() { impl_->reset_phase_times(); }

}  // namespace lfdem
