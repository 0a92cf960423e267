#pragma once
// SimImpl<Exec, DIM>: the simulation driver behind lfdem::Simulation (src/simulation.hpp).
// Its parts, one file each:
//   src/sim/sim_impl.hpp    the class: setup, buffers, the evolving state listed once
//                           (visit_state) with the step backup, the run header
//   src/sim/integrator.cpp  one time step: Euler or Heun predictor-corrector, adaptive dt,
//                           pair-table refresh, shear-jamming and stall tests
//   src/sim/evaluate.cpp    one velocity evaluation: pair force terms, resistance, solve,
//                           stresses, velocities, observables; per-force stress groups
//   src/sim/snapshot.cpp    host frames (particles and contacts in input order)
//   src/sim/state.cpp       checkpoints: export/import of the visited state,
//                           restart_configuration
//   src/simulation.cpp      the Simulation facade and the backend/dimension factory
// Explicit instantiations: each .cpp instantiates the members it defines for the execution
// spaces and dimensions of kernels/instantiate.hpp (LFDEM_SIM_INSTANTIATE).
//
// The driver owns the device state and advances it. One velocity evaluation (docs/physics.md §7, §8.1):
//   contact springs + repulsion -> F_RI;  R_FE:E^ - R_dash U^inf(E^) -> F_RP (unit rate);
//   R_FU [U_RI, U_RP] = [F_RI, F_RP] by block-Jacobi PCG (one two-column pass), or a direct
//   block-diagonal solve when no pair has a resistance;
//   stress control: gamma_dot = (sigma_target - Sigma_RI,xz) / Sigma_RP,xz, U~ = U_RI + gamma_dot U_RP;
//   rate control (internal F* = F_H, gamma_dot = 1): one right-hand side F_RI + F_RP.
// Time integration: Euler or Heun predictor-corrector (docs/physics.md §9.1) with the adaptive dt of §9.2;
// the Lees-Edwards offset advances with the same strain as the particles (PC: with the average
// of the predictor and corrector rates).
#include "src/simulation.hpp"

#include <limits>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>
#include <sstream>

#include "kernels/cg.hpp"
#include "kernels/cg_guess.hpp"
#include "kernels/contact.hpp"
#include "kernels/ic0.hpp"
#include "kernels/neighbor_list.hpp"
#include "kernels/resistance.hpp"
#include "kernels/row_reduce.hpp"
#include "kernels/stress.hpp"
#include "kernels/view_helpers.hpp"
#include "src/core/errors.hpp"
#include "src/core/pair_map.hpp"
#include "src/scene.hpp"
#include "src/io/observables.hpp"
#include "src/pair_terms.hpp"

#include "kernels/instantiate.hpp"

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

namespace detail {

inline std::string fmtg(double v) {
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

inline HydroSettings make_hydro(const SimParams& q) {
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
    for (auto& t : terms_) t->pairs_rebuilt(PairTable<Mem>(), pt_, n_);  // empty histories
    resize_pair_buffers();
    for (auto& t : terms_) t->geometry_updated(pt_, parts_);  // contacts present at t = 0
    evaluate(start_cg_tol());  // from x = 0: the strain-0 row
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
    // IC(0) domains only where threads can use them: on one thread the separator ordering gains
    // nothing and costs ~4 % more CG iterations (perf/README.md "IC(0) domains")
    // [solver] ic0_chunk 0 (auto): min(1000, N/2), so two threads get two domains at N = 500 (the
    // sweeps of one domain are one thread's work; with two, session 16's one-region CG made two
    // threads 1.1-1.8x one on the solve, by where the VM put its two vCPUs: perf/README.md
    // "Session 16"); N >= 2000 as with 1000
    const int chunk = p_.ic0_chunk > 0 ? p_.ic0_chunk : std::max(1, std::min(1000, c.n() / 2));
    ic_.set_chunk_rows(Exec().concurrency() > 1 ? chunk : std::numeric_limits<int>::max());
    ic_.set_local_pivots(p_.ic0_local_pivots);
    ic_.set_team(p_.cg_team);  // the factorisation and the operator build as one host team
    R_.set_team(p_.cg_team);   // each, where CG is one (session 19)
    // the columns apart: stress control, a step on one host thread, two threads to run them on.
    // Not beside a multi-threaded Exec: at N = 2000 on two OpenMP threads they were 4 % slower
    // than both columns over both threads with the IC(0) domains (1.19-1.26 against 1.14-1.21 ms
    // per step, 3 alternated rounds while it was written; perf/README.md "Session 14")
    columns_apart_ = p_.columns_apart && !u_.rate && Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible &&
                     Exec().concurrency() == 1 && std::min(p_.host_task_threads, host_task_threads()) >= 2;
    // elsewhere (stress control) one after the other: the rate-proportional column converges
    // in 0.6-2 of the 9-16 iterations per step at N = 500, and two columns together carry it
    // through every iteration of the other (perf/README.md "Session 15")
    columns_seq_ = p_.columns_apart && !u_.rate && !columns_apart_;
    use_ic0_ = p_.preconditioner == Preconditioner::IC0 ||
               (p_.preconditioner == Preconditioner::Auto &&
                Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible);
    // the pair force terms (src/pair_terms.hpp); their forces are in the internal unit
    terms_ = make_pair_terms<Exec, DIM>(p_, q_, u_.X);
    springs_ = static_cast<ContactSpringsTerm<Exec, DIM>*>(terms_.front().get());
    groups_used_[GroupContact] = groups_used_[GroupHydro] = true;
    for (const auto& t : terms_) {
      // the repulsion's parameters enter LF_DEM's potential energy
      if (auto* r = dynamic_cast<RepulsionTerm<Exec, DIM>*>(t.get())) rp_ = r->params();
      groups_used_[t->group()] = true;
    }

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
    guess_.resize(nrows, p_.cg_guess_history);
    for (auto& g : pguess_) g.resize(nrows, p_.cg_guess_history);
    una_ = MultiVec<Mem>("lfdem::u_na", nrows, 1);
    fbuf_ = Vec3View<Mem>("lfdem::fbuf", n_);
    tbuf_ = Vec3View<Mem>("lfdem::tbuf", n_);
    vpred_ = Vec3View<Mem>("lfdem::vpred", n_);
    wpred_ = Vec3View<Mem>("lfdem::wpred", n_);
    cross_ = IView1D<Mem>("lfdem::cross", n_);
    ws_.resize(nrows, ncols);
    if (columns_apart_ || columns_seq_)
      for (int c = 0; c < 2; ++c) {
        bcol_[c] = MultiVec<Mem>("lfdem::rhs_col", nrows, 1);
        xcol_[c] = MultiVec<Mem>("lfdem::sol_col", nrows, 1);
        wscol_[c].resize(nrows, 1);
      }
  }

  // ---------------------------------------------------------------------------------------
  void step() override {
    lap_start();
    const Backup& bk = save();
    lap(pht_.update);
    try {
      // dt_rule local_error: a step whose error estimate exceeds kRejectFactor x the tolerance
      // is taken again from the backup with the smaller dt the controller proposes (dt_next_
      // survives the restore); after kMaxRejects the step is kept
      for (int tries = 0;; ++tries) {
        step_rejected_ = false;
        do_step();
        if (!step_rejected_ || tries >= kMaxRejects) break;
        const double dn = dt_next_;
        restore(bk);
        dt_next_ = dn;
        ++pht_.rejected_steps;
      }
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
    complete_observables();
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
    o << " | solver=" << (use_ic0_ ? "block-IC(0)(domains=" + std::to_string(BlockIC0<Exec, DIM>::domains_for(n_, ic_.chunk_rows())) + ")" : std::string("block-Jacobi"))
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
  //   pair_terms(PairTable&, terms)        the pair table and the terms' per-pair histories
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
    v.real("dt_next", s.dt_next_, 0.0);
    v.real("max_slide_prev", s.max_slide_prev_, 0.0);  // absent before dt_slide_lag existed
    v.real("cg_amplification", s.cg_amp_, kAmpUnknown);  // absent before cg_rate_error: cg_tol for the first solve
    v.integer("stress_light", s.stress_light_, false);  // absent before xz-only sums: full observables  // dt_rule local_error; absent before it existed: the disp_max rule starts
    v.solver("cg_warm_start", s.x_);
    v.solver("u_nonaffine", s.una_);
    v.pair_terms(s.pt_, s.terms_);
    v.observables(s.obs_, s.max_wna_);
  }

  // The step backup: copies of the visited state in buffers that persist between steps (no
  // allocation per step); restore() copies out of them, so they are never aliased by the live
  // state. The pair force terms save their per-pair histories themselves (save_history).
  struct Backup {
    std::vector<Vec3View<Mem>> particles;
    std::vector<MultiVec<Mem>> solver;
    std::vector<double> reals;
    std::vector<long long> ints;
    Box box;
    PairTable<Mem> pt;  // shallow: the step rebuilds it into new views or updates its geometry
    int rebuilds = 0;
    Observables obs;
    double max_wna = 0;
    int una = -1;  // index in solver of the non-affine velocities at the step's start (local_error)
  };
  struct SaveVisitor {
    Backup& b;
    size_t np = 0, ns = 0;
    void particles(const char*, const Vec3View<Mem>& v) {
      if (b.particles.size() <= np) b.particles.resize(np + 1);
      copy_into(b.particles[np++], v, "lfdem::bk_particles");
    }
    void solver(const char* name, const MultiVec<Mem>& v) {
      if (b.solver.size() <= ns) b.solver.resize(ns + 1);
      if (!std::strcmp(name, "u_nonaffine")) b.una = (int)ns;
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
    void pair_terms(const PairTable<Mem>& pt, const PairTermList<Exec, DIM>& terms) {
      for (const auto& t : terms) t->save_history();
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
    void pair_terms(PairTable<Mem>& pt, PairTermList<Exec, DIM>& terms) {
      for (auto& t : terms) t->restore_history();  // into fresh views: the saved copies stay private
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
    guess_.clear();  // not in the backup (visit_unbacked_state)
    for (auto& g : pguess_) g.clear();
    update_pair_geometry<Exec, DIM>(parts_, box_, pt_);  // the step moved the geometry in place
    resize_pair_buffers();
  }







  // the integrator (src/sim/integrator.cpp): Euler or Heun predictor-corrector with adaptive dt
  double adapt_dt() const;
  void control_local_error(double dt, double g0);
  void move(double dt, double dtp, bool corrector, bool store_pred, double rate);
  void shift_crossers(double dD);
  void refresh_pairs();
  std::string dt_diagnosis(double dt) const;
  void do_step();
  void advance_histories(double dt, double rate, bool from_saved);
  // one evaluation at the state; tol: the CG tolerance (default [solver].cg_tol)
  void evaluate(double tol = -1);
  void term_forces();
  void rate_independent_rhs();
  // f() as one host team of Exec's threads where [solver] cg_team asks for it on a host space
  // (may_open_host_team, kernels/row_reduce.hpp), else on the calling thread: for code made of
  // for_rows / reduce_rows / fold_rows / count_rows loops that allocates nothing and throws
  // nothing (kernels/host_team.hpp). Several threads: one OpenMP region instead of a Kokkos
  // region per loop (perf/README.md "Session 20"); one thread: a team of one, the same loops
  // inline in chunk order (Serial's arithmetic) without a Kokkos dispatch per loop and with
  // View copies untracked (their atomic reference counts were 2.8 % of a one-thread step at
  // N = 500; "Session 21").
  template <class F>
  void in_team(const F& f) {
    if (may_open_host_team<Exec>(p_.cg_team)) run_host_team(Exec().concurrency(), f);
    else f();
  }
  // the velocities of the solution (lab frame, at the shear rate) with their largest
  // non-affine magnitudes, and the contact statistics of the evaluation: row loops only
  struct VelocityStats {
    double vmax2 = 0, wmax2 = 0, bad = 0;                        // |U~|^2, |W~|^2 max, non-finite
    double smax2 = 0, gmin = 1e300, omax = 0, utmax2 = 0, ninter = 0;  // contact_stats
    ContactCounts cc;
  };
  void velocity_stats(double rate, VelocityStats& s);
  void gather_term(const PairForceTerm<Exec, DIM>& t, bool accumulate, bool& torque_written);
  StressForces<Mem> stress_forces() const;
  void pack_forces(int col, bool accumulate) { pack_forces_into(b_, col, accumulate); }
  void pack_forces_into(const MultiVec<Mem>& B, int col, bool accumulate);
  void stress_parts(Observables& o);
  void stress_columns(StressColumn cols[2]) const;
  void scaled_stress(const StressSums& ss, double S[2][kNumStressGroups][6]) const;
  void stress_observables(const double S[2][kNumStressGroups][6], double rate, Observables& o) const;
  void complete_observables();
  double contact_energy() const;  // LF_DEM's potential energy of the current state (an output observable)
  // the forces and operator of the current state, rebuilt after an import or a restore (the
  // evaluation's own otherwise); what stress_parts and complete_observables work on
  void make_operator_current();
  // the CG tolerance of the starting configuration (its evaluation and its row's stress groups)
  double start_cg_tol() const { return std::min(p_.cg_tol, p_.cg_tol_start); }
  // the tolerance of a step's solve: [solver] cg_rate_error's rule under stress control (the
  // shear rate's relative error budget over 1 + A, A of the previous evaluation, clamped to
  // [cg_tol, cg_tol_max]); cg_tol under rate control, when the rule is off, or before the first
  // evaluation (A unknown)
  double solve_tol(bool stress) const {
    if (!stress || !(p_.cg_rate_error > 0) || !(p_.cg_tol_max > p_.cg_tol) || !(cg_amp_ >= 0) ||
        cg_amp_ >= kAmpUnknown)
      return p_.cg_tol;
    return std::min(p_.cg_tol_max, std::max(p_.cg_tol, p_.cg_rate_error / (1.0 + cg_amp_)));
  }
  // A of the last evaluation (stress control): |sigma_RI,xz| / (sigma - sigma_RI,xz); kAmpUnknown
  // when gamma_dot <= 0 or before the first evaluation
  static constexpr double kAmpUnknown = 1e300;
  double cg_amp_ = kAmpUnknown;
  // the last evaluation summed only the xz stresses (between output strains): obs_ holds NaN
  // for the other components until complete_observables()
  bool stress_light_ = false;
  void remove_drift(const MultiVec<Mem>& X, int ncols);
  // per-force stress groups of the written rows (output_observables): the observables with
  // the groups rebooked, valid until the next evaluation; eval_current_: R_, ic_, the pair
  // forces belong to the current state (false after import/restore until the next evaluate)
  Observables parts_obs_;
  bool parts_valid_ = false, eval_current_ = false, ic_current_ = false;
  MultiVec<Mem> bp_, xp_;
  CGWorkspace<Exec> wsp_;
  // [solver] cg_guess_history for the per-force solves of the first pass (its two columns);
  // pguess_sig_ names the components the columns held (-1: none)
  CGGuess<Exec> pguess_[2];
  long long pguess_sig_ = -1;
  // State that checkpoints carry but the step backup does not: the CG guess histories (the
  // step's own, guess_, and the per-force solves'). A restored step clears them (restore()):
  // they only choose where CG starts, so a step taken again, or the run after a diverged step,
  // starts from the last solution (deterministically), and the backup copies ~6 vectors less
  // per step. Absent in checkpoints written before them: none stored.
  template <class S, class V>
  static void visit_unbacked_state(S& s, V& v) {
    v.integer("cg_guess_count", s.guess_.count_state(), 0);
    v.solver_opt("cg_guess_x", s.guess_.x());
    v.solver_opt("cg_guess_p", s.guess_.p());
    v.integer("parts_guess_sig", s.pguess_sig_, -1LL);
    v.integer("parts_guess_count0", s.pguess_[0].count_state(), 0);
    v.integer("parts_guess_count1", s.pguess_[1].count_state(), 0);
    v.solver_opt("parts_guess_x0", s.pguess_[0].x());
    v.solver_opt("parts_guess_p0", s.pguess_[0].p());
    v.solver_opt("parts_guess_x1", s.pguess_[1].x());
    v.solver_opt("parts_guess_p1", s.pguess_[1].p());
  }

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
  RepulsionParams rp_;    // the repulsion term's parameters (LF_DEM's potential energy)
  // the stress groups an evaluation books: contact (springs' and dashpots' x.F), hydro, and each
  // term's group; the dashpot group is filled by stress_parts() only
  bool groups_used_[kNumStressGroups] = {};
  PairTermList<Exec, DIM> terms_;  // pair force terms in evaluation order, springs first
  ContactSpringsTerm<Exec, DIM>* springs_ = nullptr;  // terms_.front()
  int n_ = 0;
  Box box_;
  double volume_ = 1, phi_ = 0;
  double strain_ = 0, time_ = 0, dt_ = 0;
  long step_ = 0;
  double stop_strain_ = -1;
  double target_stress_ = 0;
  double shear_rate_ = 1;
  double max_vna_ = 0, max_slide_ = 0;
  double max_slide_prev_ = 0;  // max_slide_ of the evaluation before the last (dt_slide_lag)
  double max_wna_ = 0;  // max |W~| of the last evaluation (an observable only)
  int jam_run_ = 0;  // consecutive steps ending with gamma_dot <= 0 (stress control)
  // net-progress window of the jamming test (stress control): steps in it, strain at its start
  static constexpr double kJamNetStrain = 1e-5;
  long long jam_win_steps_ = 0;
  double jam_win_strain_ = 0;
  // dt_rule local_error (control_local_error): the next step's dt (internal time; 0 = not yet
  // known: the disp_max rule) and whether the last do_step() asks to be taken again; the
  // non-affine velocities at the step's start it compares with are the step backup's
  double dt_next_ = 0;
  bool step_rejected_ = false;
  static constexpr double kRejectFactor = 4.0, kGrowMax = 1.5, kShrinkMin = 0.2, kSafety = 0.9;
  static constexpr int kMaxRejects = 4;
  int stall_run_ = 0;  // consecutive steps with gamma_dot > 0 that left the strain unchanged
  bool force_rebuild_ = false;
  Observables obs_;

  Particles<Mem> parts_;
  NeighborList<Exec, DIM> nl_;
  PairTable<Mem> pt_;
  ResistanceOperator<Exec, DIM> R_;
  CGWorkspace<Exec> ws_;
  MultiVec<Mem> b_, x_, una_;
  CGGuess<Exec> guess_;  // [solver] cg_guess_history: column 0's initial guess (kernels/cg_guess.hpp)
  // [solver] columns_apart: the two stress-control columns solved as two one-column CGs
  // (evaluate.cpp solve_columns_apart), side by side on two host threads (columns_apart_) or
  // one after the other (columns_seq_): each column's copy, workspace and, side by side, IC(0)
  // scratch
  bool columns_apart_ = false, columns_seq_ = false;
  MultiVec<Mem> bcol_[2], xcol_[2];
  CGWorkspace<Exec> wscol_[2];
  BlockIC0<Exec, DIM> ic_col1_;  // ic_'s factor with scratch of its own (column 1's sweeps)
  template <class Op0, class Op1>
  CGResult solve_columns_apart(const Op0& op0, const Op1& op1, double tol, bool side_by_side);
  template <class Op>
  CGResult solve_column(int c, const Op& op, double tol);
  Vec3View<Mem> fbuf_, tbuf_, vpred_, wpred_;
  IView1D<Mem> cross_;
};

// Explicit instantiations of the members a file defines: MEMBERS(X, E, D) lists them as
// `X template ... SimImpl<E, D>::member(...);` (kernels/instantiate.hpp).
#define LFDEM_SIM_INSTANTIATE(MEMBERS) LFDEM_INSTANTIATE(MEMBERS, )

}  // namespace detail
}  // namespace lfdem
