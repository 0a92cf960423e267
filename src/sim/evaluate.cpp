// One velocity evaluation of SimImpl (src/sim/sim_impl.hpp, docs/physics.md §7, §8): the
// pair force terms, the resistance operator and its solve, stresses, velocities, contact
// statistics and observables; and the per-force stress groups (stress_parts).
#include "src/sim/sim_impl.hpp"

namespace lfdem {
namespace detail {

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::pack_forces_into(const MultiVec<Mem>& Bv, int col, bool accumulate) {
  auto F = fbuf_, T = tbuf_;
  auto B = Bv;
  const int c = col;
  for_rows<Exec>(
      "lfdem::pack_forces", n_, KOKKOS_LAMBDA(const int i) {
        const double f[3] = {F(i, 0), F(i, 1), F(i, 2)}, t[3] = {T(i, 0), T(i, 1), T(i, 2)};
        double o[ND];
        pack_ft<DIM>(f, t, o);
        for (int a = 0; a < ND; ++a) {
          if (accumulate) B(i * ND + a, c) += o[a];
          else B(i * ND + a, c) = o[a];
        }
      });
}

// Per-pair forces of every active pair force term.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::term_forces() {
  for (auto& t : terms_)
    if (t->active()) t->compute(pt_, parts_);
}

// Every row of v set to 0: for_rows, so that it may run in a host team (deep_copy may not)
template <class Exec, class V>
void zero_rows(const V& v) {
  const int n = (int)v.extent(0);
  const int w = (int)v.extent(1);
  for_rows<Exec>(
      "lfdem::zero_rows", n, KOKKOS_LAMBDA(const int i) {
        for (int c = 0; c < w; ++c) v(i, c) = 0.0;
      });
}

// The rate-independent right-hand side in b_ column 0: the pair force terms' per-pair forces
// (term_forces), summed per particle (gather_term) and packed. Row loops only (for_rows), so
// that it runs as one host team ([solver] cg_team, SimImpl::in_team); the terms' buffers sized
// to the pair table before (PairForceTerm::resize: compute() then allocates nothing).
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::rate_independent_rhs() {
  term_forces();
  bool first = true, torque_written = false;
  for (const auto& t : terms_) {
    if (!t->active()) continue;
    gather_term(*t, !first, torque_written);
    first = false;
  }
  if (first) zero_rows<Exec>(fbuf_);
  if (!torque_written) zero_rows<Exec>(tbuf_);  // no term with torques (or no pairs)
  pack_forces(0, false);
}

// A term's per-pair forces (and torques, if it has any) summed per particle into fbuf_/tbuf_.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::gather_term(const PairForceTerm<Exec, DIM>& t, bool accumulate, bool& torque_written) {
  const auto& f = t.forces();
  Vec3View<Mem> none;
  if (f.torques()) {
    if (accumulate && !torque_written) zero_rows<Exec>(tbuf_);  // the first torques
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

// What each solve column's stress sums book: under stress control column 0 = the
// rate-independent part (the pair force terms' x.F), column 1 = the unit-rate affine part;
// under rate control the one column holds both.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::stress_columns(StressColumn cols[2]) const {
  if (!u_.rate) {
    cols[0].affine = 0; cols[0].forces = 1;
    cols[1].affine = 1; cols[1].forces = 0;
  } else {
    cols[0].affine = 1; cols[0].forces = 1;
  }
}

// The stress sums in internal stress units: / volume, with the solvent 2 eta0 E^ and the
// Einstein term in the column holding the unit-rate affine part.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::scaled_stress(const StressSums& ss, double S[2][kNumStressGroups][6]) const {
  for (int c = 0; c < 2; ++c)
    for (int g = 0; g < kNumStressGroups; ++g)
      for (int k = 0; k < 6; ++k) S[c][g][k] = ss.v[c][g][k] / volume_;
  const int cp = u_.rate ? 0 : 1;  // the column holding the unit-rate affine part
  S[cp][GroupHydro][2] += 1.0 / (6 * M_PI);  // solvent 2 eta0 E^ (E^_xz = 1/2)
  if (p_.einstein_term) S[cp][GroupHydro][2] += 5 * phi_ / (6 * M_PI) * 0.5;
}

// The stress observables of one evaluation (viscosities, N1, N2, the group tensors, pressures)
// from its scaled stress sums S (scaled_stress) at shear rate `rate` (stress control; 1 under
// rate control). With xz-only sums every value that needs another component is NaN.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::stress_observables(const double S[2][kNumStressGroups][6], double rate,
                                            Observables& o) const {
  const bool stress = !u_.rate;
  const bool* used = groups_used_;
  double tot[kNumStressGroups][6] = {};
  for (int g = 0; g < kNumStressGroups; ++g)
    for (int k = 0; k < 6; ++k) tot[g][k] = stress ? S[0][g][k] + rate * S[1][g][k] : S[0][g][k];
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
}

// Fills the stress observables an evaluation between output strains left out (xz-only sums):
// the full sums of the same state (its operator and solution; rebuilt after an import or a
// restore, as stress_parts does).
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::complete_observables() {
  if (!stress_light_ || n_ == 0) return;
  make_operator_current();
  const bool stress = !u_.rate;
  StressColumn cols[2];
  stress_columns(cols);
  const StressSums ss = stress_sums<Exec, DIM>(R_, x_, stress ? 2 : 1, cols, stress_forces(), false);
  double S[2][kNumStressGroups][6];
  scaled_stress(ss, S);
  stress_observables(S, stress ? shear_rate_ : 1.0, obs_);
  obs_.energy = contact_energy();
  stress_light_ = false;
}

// LF_DEM's potential energy (its getPotentialEnergy, internal units): per contact
// kn abar^2 xi^2 / 2 (+ kt abar |u_t|^2 / 2 and kr abar |u_r|^2 / 2 when state >= 2), per
// interaction with repulsion G lambda exp(-h/lambda) (h > 0) or G lambda (1 - h) (h <= 0),
// G = a0 a1/(a0 + a1), without the amplitude (LF_DEM's RepulsiveForce::calcEnergy). Of the
// current pair table, geometry and contact histories.
template <class Exec, int DIM>
double SimImpl<Exec, DIM>::contact_energy() const {
  double energy = 0;
  if (pt_.npairs == 0) return energy;
  auto p0 = pt_.p0, p1 = pt_.p1;
  auto dist = pt_.dist;
  auto xiv = pt_.xi;
  const ContactHistory<Mem>& hist = springs_->history();
  auto st = hist.state;
  auto ut = hist.ut, ur = hist.ur;
  auto rad = parts_.radius;
  const double lmg = q_.lub_max_gap;
  const ContactParams& cp = springs_->params();
  const double ekn = cp.kn, ekt = cp.kt, ekr = cp.kr, elam = rp_.length;
  const bool erep = rp_.active(), eroll = cp.rolling() && ur.extent(0) > 0;
  // The energy is a sum of doubles: gathered per particle over its sorted pair row (half of
  // each pair from either side), then summed over particles, so that neither the pair
  // table's length nor its skin pairs (a table rebuilt at a restart holds other ones) change
  // the rounding. A flat sum over pairs split between threads did, at 2 threads.
  auto offs = pt_.full_offsets;
  auto fp = pt_.full_pairs;
  if (offs.extent(0) > 0)
    Kokkos::parallel_reduce(
        "lfdem::contact_energy", Kokkos::RangePolicy<Exec>(0, n_),
        KOKKOS_LAMBDA(const int r, double& en) {
          double e = 0;
          for (int q = offs(r); q < offs(r + 1); ++q) {
            const int k = fp(q);
            const int i = p0(k), j = p1(k);
            const double xi = xiv(k);
            const bool in_range = pair_in_range(dist(k), rad(i), rad(j), lmg);
            double ek = 0;
            if ((in_range || st(k) >= 1) && erep) {
              const double a0 = rad(i), a1 = rad(j), h = dist(k) - a0 - a1, G = a0 * a1 / (a0 + a1);
              ek += h > 0 ? G * elam * kx::exp(-h / elam) : G * elam * (1 - h);
            }
            if (st(k) >= 1) {
              const double t2 = ut(k, 0) * ut(k, 0) + ut(k, 1) * ut(k, 1) + ut(k, 2) * ut(k, 2);
              const double ab = 0.5 * (rad(i) + rad(j));
              ek += 0.5 * ekn * ab * ab * xi * xi;
              if (st(k) >= 2) {
                ek += 0.5 * ekt * ab * t2;
                if (eroll) ek += 0.5 * ekr * ab * (ur(k, 0) * ur(k, 0) + ur(k, 1) * ur(k, 1) + ur(k, 2) * ur(k, 2));
              }
            }
            e += 0.5 * ek;
          }
          en += e;
        },
        Kokkos::Sum<double>(energy));
  return energy;
}

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::make_operator_current() {
  if (eval_current_) return;
  term_forces();
  R_.build(parts_, pt_, springs_->history().state, hs_);
  ic_current_ = false;
  eval_current_ = true;
}

// Column c of b_ / x_ (the warm start) copied into bcol_[c] / xcol_[c], solved alone with op and
// copied back; on a host-task thread the copies run inline (for_rows)
template <class Exec, int DIM>
template <class Op>
CGResult SimImpl<Exec, DIM>::solve_column(int c, const Op& op, double tol) {
  const int nrows = (int)b_.extent(0);
  const auto B = b_, X = x_, BC = bcol_[c], XC = xcol_[c];
  for_rows<Exec>(
      "lfdem::cg_col_in", nrows, KOKKOS_LAMBDA(const int r) {
        BC(r, 0) = B(r, c);
        XC(r, 0) = X(r, c);
      });
  const CGResult one = pcg_solve_team<Exec>(op, BC, XC, 1, tol, p_.cg_max_iter, wscol_[c], p_.cg_team);
  for_rows<Exec>("lfdem::cg_col_out", nrows, KOKKOS_LAMBDA(const int r) { X(r, c) = XC(r, 0); });
  return one;
}

// The two columns of b_ / x_ solved as two one-column CGs (solve_column): side by side, one
// host task each (kernels/host_tasks.hpp), with op0 and op1, or one after the other with op0.
// A column's CG is the same arithmetic alone as beside the other (per-column scalars,
// per-column sums in the same row order; a converged column is frozen either way), so the
// result is bitwise that of pcg_solve on both columns on one thread.
template <class Exec, int DIM>
template <class Op0, class Op1>
CGResult SimImpl<Exec, DIM>::solve_columns_apart(const Op0& op0, const Op1& op1, double tol,
                                                 bool side_by_side) {
  CGResult one[2];
  if (!side_by_side) {  // one after the other, with the kernels of Exec; op0 for both
    for (int c = 0; c < 2; ++c) one[c] = solve_column(c, op0, tol);
  } else if constexpr (Kokkos::SpaceAccessibility<Kokkos::HostSpace, Mem>::accessible) {
    run_host_tasks(2, [&](int c) { one[c] = c == 0 ? solve_column(0, op0, tol) : solve_column(1, op1, tol); });
  } else {
    (void)op1;
    throw std::logic_error("solve_columns_apart: side by side on host backends only");
  }
  CGResult res;
  res.ncols = 2;
  res.converged = one[0].converged && one[1].converged;
  res.breakdown = one[0].breakdown || one[1].breakdown;
  for (int c = 0; c < 2; ++c) {
    res.iterations[c] = one[c].iterations[0];
    res.residual[c] = one[c].residual[0];
  }
  return res;
}

// The lab-frame velocities of the solution x_ at rate (U~ = U_RI + rate U_RP in una_) with
// their largest non-affine magnitudes and count of non-finite components, and the contact
// statistics (sliding speed, min gap, max overlap, interacting pairs, max |u_t|, the contact
// counts). Row loops only (fold_rows, count_rows): evaluate runs it as one host team; the
// caller checks the results (nothing here throws). Results of an empty pair table: s as given.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::velocity_stats(double rate, VelocityStats& s) {
  {
    auto X = x_;
    auto U = una_;
    auto pos = parts_.pos, vel = parts_.vel, om = parts_.omega;
    const bool two = !u_.rate;
    const double g = rate;
    fold_rows<Exec>(
        "lfdem::velocities", n_,
        KOKKOS_LAMBDA(const int i, double& m2, double& w2, double& nbad) {
          double o[ND];
          for (int a = 0; a < ND; ++a) {
            o[a] = two ? X(i * ND + a, 0) + g * X(i * ND + a, 1) : X(i * ND + a, 0);
            U(i * ND + a, 0) = o[a];
            if (!kx::isfinite(o[a])) nbad += 1;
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
        fold_max(s.vmax2), fold_max(s.wmax2), fold_sum(s.bad));
  }
  // --- contact statistics: sliding speed, min gap, max overlap, interacting pairs, max |u_t|
  if (pt_.npairs > 0) {
    auto p0 = pt_.p0, p1 = pt_.p1;
    auto nvec = pt_.nvec;
    auto dist = pt_.dist;
    auto xiv = pt_.xi;
    auto image = pt_.image;
    const ContactHistory<Mem>& hist = springs_->history();
    auto st = hist.state;
    auto ut = hist.ut;
    auto vel = parts_.vel, om = parts_.omega;
    auto rad = parts_.radius;
    const double dv = rate * box_.lz, lmg = q_.lub_max_gap;
    const ContactParams& cp = springs_->params();
    const bool fr = cp.frictional();
    fold_rows<Exec>(
        "lfdem::contact_stats", pt_.npairs,
        KOKKOS_LAMBDA(const int k, double& s2, double& gm, double& om_, double& u2, double& ni) {
          const int i = p0(k), j = p1(k);
          const double xi = xiv(k);
          const bool in_range = pair_in_range(dist(k), rad(i), rad(j), lmg);
          if (in_range && xi < gm) gm = xi;
          if (in_range || st(k) >= 1) ni += 1;
          if (st(k) >= 1) {
            if (-xi > om_) om_ = -xi;
            const double t2 = ut(k, 0) * ut(k, 0) + ut(k, 1) * ut(k, 1) + ut(k, 2) * ut(k, 2);
            if (t2 > u2) u2 = t2;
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
        fold_max(s.smax2), fold_min(s.gmin), fold_max(s.omax), fold_max(s.utmax2), fold_sum(s.ninter));
  }
  s.cc = count_contacts<Exec>(springs_->history(), pt_.npairs);
}

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::evaluate(double tol) {
  const bool stress = !u_.rate;
  const double cg_tol = tol > 0 ? tol : solve_tol(stress);
  // --- rate-independent forces: the pair force terms (springs with their torques, repulsion, ...)
  for (auto& t : terms_)
    if (t->active()) t->resize(pt_.npairs);  // before the team: nothing allocates inside one
  in_team([this]() { rate_independent_rhs(); });
  lap(pht_.forces);
  // --- resistance and the rate-proportional right-hand side
  R_.build(parts_, pt_, springs_->history().state, hs_);
  const int ncols = stress ? 2 : 1;
  R_.hydro_rhs(b_, stress ? 1 : 0, !stress);
  lap(pht_.resistance);
  // --- solve
  CGResult cg;
  cg.ncols = ncols;
  ++pht_.evaluations;
  if (!(tol > 0)) {  // a step's own solve (not the starting configuration's cg_tol_start)
    ++pht_.cg_step_solves;
    pht_.cg_log_tol_sum += std::log10(cg_tol);
    pht_.cg_tol_min = pht_.cg_tol_min > 0 ? std::min(pht_.cg_tol_min, cg_tol) : cg_tol;
    pht_.cg_tol_max = std::max(pht_.cg_tol_max, cg_tol);
  }
  if (R_.has_pair_blocks()) {
    bool ic = use_ic0_;
    if (ic) {
      ic = ic_.factor(R_);
      ic_current_ = ic;
      if (!ic) ++pht_.ic0_failed;  // not SPD even shifted: block Jacobi for this solve
      else if (ic_.shift() > 0) ++pht_.ic0_shifted;
      if (ic) pht_.ic0_local_pivots += ic_.local_pivots();
      ++pht_.ic0_factors;
      pht_.ic0_domains_sum += ic_.chunks();
      pht_.ic0_separator_sum += ic_.separator_size();
      pht_.ic0_particles_sum += ic_.n();
      lap(pht_.precond);
    }
    const bool alone = ncols == 2 && (columns_apart_ || columns_seq_);  // column 0 in wscol_[0]
    const bool apart = ncols == 2 && columns_apart_, seq = ncols == 2 && columns_seq_;
    if (apart && ic) ic_col1_.share_factor(ic_);
    // The solve phase: column 0's initial guess from its last solutions, the solve, and, once
    // converged, the guess's record and the drift removal. Its row loops are for_rows /
    // reduce_rows only, so on a multi-threaded host it runs as one host team (one OpenMP region
    // for the whole phase instead of ~15 Kokkos regions around the solves; the guess and drift
    // sums in chunk order, Kokkos::Serial's arithmetic; perf/README.md "Session 19"); the
    // counters and the error below are the caller's.
    bool guessed = false;
    auto solve_phase = [&](CGResult& out, bool& g) {
      g = guess_.guess(b_, 0, x_, 0);
      if (apart || seq) {  // side by side, column 1 with its own IC(0) scratch; or one after the other
        if (ic)
          out = solve_columns_apart(IC0PreconditionedOperator<Exec, DIM>{R_, ic_},
                                    IC0PreconditionedOperator<Exec, DIM>{R_, apart ? ic_col1_ : ic_}, cg_tol, apart);
        else
          out = solve_columns_apart(R_, R_, cg_tol, apart);
      } else if (ic) {
        out = pcg_solve_team<Exec>(IC0PreconditionedOperator<Exec, DIM>{R_, ic_}, b_, x_, ncols, cg_tol,
                                   p_.cg_max_iter, ws_, p_.cg_team);
      } else {
        out = pcg_solve_team<Exec>(R_, b_, x_, ncols, cg_tol, p_.cg_max_iter, ws_, p_.cg_team);
      }
      if (!out.converged) return;  // the caller throws; nothing recorded
      guess_.record(x_, 0, b_, 0, alone ? wscol_[0].r : ws_.r, 0);
      remove_drift(x_, ncols);
    };
    {
      // nothing may allocate inside in_team (a team of several threads or of one: View copies
      // untracked): the workspaces at their sizes first
      const int nrows = (int)b_.extent(0);
      if (seq) {
        for (int c = 0; c < 2; ++c) wscol_[c].resize(nrows, 1);
      } else {
        ws_.resize(nrows, ncols);
      }
    }
    if (apart) {  // host tasks side by side (one-thread Exec): as it is
      solve_phase(cg, guessed);
    } else {
      in_team([&]() {
        CGResult r;
        bool g = false;
        solve_phase(r, g);
        if (host_team_rank() == 0) cg = r, guessed = g;
      });
    }
    if (guessed) ++pht_.cg_guesses;
    if (apart) ++pht_.cg_apart_solves;
    if (seq) ++pht_.cg_seq_solves;
    pht_.cg_iterations += cg.total_iterations();
    if (ncols == 2) pht_.cg_iterations_rp += cg.iterations[1];
    if (opens_host_team<Exec>(p_.cg_team)) {
      ++pht_.cg_team_solves;
      pht_.cg_team_threads = Exec().concurrency();
    }
    if (!cg.converged) {
      std::ostringstream m;
      m << "CG did not converge: ";
      for (int c = 0; c < ncols; ++c)
        m << (c ? ", " : "") << (ncols == 2 ? (c == 0 ? "rate-independent" : "rate-proportional") : "rhs")
          << " column " << cg.iterations[c] << " iterations, relative residual " << fmtg(cg.residual[c]);
      m << " (tol " << fmtg(cg_tol) << ", max_iter " << p_.cg_max_iter << (cg.breakdown ? ", breakdown" : "")
        << ") at strain " << fmtg(strain_);
      throw DivergenceError(m.str());
    }
  } else {
    R_.precondition(b_, x_, ncols);  // exact: block-diagonal operator
    guess_.clear();  // no CG: what is stored would be of another operator's kind
  }
  lap(pht_.solve);
  // --- stresses
  StressColumn cols[2];
  stress_columns(cols);
  // between output strains only the xz sums (what the shear rate needs); the step that lands
  // on the next stop strain (an output row, frame or checkpoint of the run loop), or every step
  // when no stop strain is set, sums the full tensor (complete_observables fills it later)
  const bool light = stop_strain_ > 0 && strain_ != stop_strain_;
  const StressSums ss = stress_sums<Exec, DIM>(R_, x_, ncols, cols, stress_forces(), light);
  stress_light_ = light;
  lap(pht_.stress);
  double S[2][kNumStressGroups][6];
  scaled_stress(ss, S);
  double rate = 1.0;
  if (stress) {
    double ri = 0, rpz = 0;
    for (int g = 0; g < kNumStressGroups; ++g) {
      if (!groups_used_[g]) continue;
      ri += S[0][g][2];
      rpz += S[1][g][2];
    }
    rate = (target_stress_ - ri) / rpz;
    // the amplification of the rate-independent column's xz stress error into gamma_dot:
    // d(gamma_dot)/gamma_dot = A d(sigma_RI)/|sigma_RI|; the next solve's tolerance (solve_tol)
    const double den = target_stress_ - ri;
    cg_amp_ = den > 0 && std::isfinite(ri) ? std::fabs(ri) / den : kAmpUnknown;
    if (!std::isfinite(rate))
      throw DivergenceError("non-finite shear rate (" + fmtg(rate) + ") at strain " + fmtg(strain_));
    if (!(rate > 0) && p_.jam_steps == 0)
      throw DivergenceError("shear jammed: gamma_dot <= 0 at strain " + fmtg(strain_) + " (gamma_dot = " +
                            fmtg(rate) + ")");
  }
  // --- velocities and contact statistics: row loops only, one host team (in_team)
  VelocityStats vs;
  in_team([&]() {
    VelocityStats mine;
    velocity_stats(rate, mine);
    if (host_team_rank() == 0) vs = mine;
  });
  if (vs.bad > 0)
    throw DivergenceError("non-finite velocities (" + std::to_string((long long)vs.bad) + " components) at strain " +
                          fmtg(strain_));
  max_vna_ = std::sqrt(std::max(vs.vmax2, 0.0));
  max_wna_ = std::sqrt(std::max(vs.wmax2, 0.0));
  // Kokkos reducers start from their identity (-DBL_MAX for Max), not from the initial value
  const double smax2 = std::max(vs.smax2, 0.0), gmin = vs.gmin, omax = std::max(vs.omax, 0.0);
  const double utmax2 = std::max(vs.utmax2, 0.0), ninter = vs.ninter;
  max_slide_prev_ = max_slide_;  // [integration] dt_slide_lag
  max_slide_ = std::sqrt(smax2);
  shear_rate_ = rate;
  const ContactCounts cc = vs.cc;
  if (omax > p_.max_overlap_abort)
    throw DivergenceError("overlap " + fmtg(omax) + " beyond max_overlap_abort " + fmtg(p_.max_overlap_abort) +
                          " at strain " + fmtg(strain_));
  // --- observables (input units: stress in sigma0, rate in gammadot0, times in t*)
  Observables o;
  o.strain = strain_;
  o.time = time_ / u_.X;
  o.dt = dt_ / u_.X;
  o.shear_rate = u_.rate ? u_.X : rate;
  o.Z = 2.0 * cc.frictional / n_;
  o.contact_number = 2.0 * cc.contacts / n_;
  o.frictional_contact_number = o.Z;
  o.n_interactions = (int)ninter;
  o.n_contacts = cc.contacts;
  stress_observables(S, rate, o);
  o.max_velocity = max_vna_ * u_.X;   // input units: v_in = v_internal X (rate control)
  o.max_angular_velocity = max_wna_ * u_.X;
  o.max_tangential_displacement = std::sqrt(utmax2);
  // the energy is an output observable only: between output strains (light) it is left to
  // complete_observables, like the full stress tensor (5 % of a step at N = 500, its exp())
  o.energy = light ? std::numeric_limits<double>::quiet_NaN() : contact_energy();
  o.min_gap = gmin < 1e299 ? gmin : 0.0;
  o.max_overlap = omax;
  o.cg_iterations = cg.total_iterations();
  o.cg_tol = cg_tol;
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
    for_rows<Exec>(
        "lfdem::remove_drift", n_, KOKKOS_LAMBDA(const int i) {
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
  make_operator_current();  // after a restart or a restore: the forces and operator of this state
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
  // the first pass's columns start from their last solutions' combination
  // ([solver] cg_guess_history) while they hold the same components as then
  long long sig = nc;
  for (int k = 0; k < std::min(2, nc); ++k) sig = 64 * sig + comp[k] + 1;
  if (sig != pguess_sig_) {
    for (auto& g : pguess_) g.clear();
    pguess_sig_ = sig;
  }
  if (use_ic0_ && !ic_current_ && nc > 0) ic_current_ = ic_.factor(R_);
  // [output] stress_parts_tol; 0: the tolerance of this row's evaluation (o.cg_tol: cg_tol_start
  // on the starting configuration's row, cg_rate_error's rule under stress control), so the
  // groups are solved as accurately as the velocity whose stresslet they split
  const double tol = p_.stress_parts_tol > 0 ? p_.stress_parts_tol
                     : o.cg_tol > 0          ? o.cg_tol
                     : step_ == 0            ? start_cg_tol()
                                             : p_.cg_tol;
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
    if (c0 == 0)
      for (int c = 0; c < m; ++c) pguess_[c].guess(bp_, c, xp_, c);
    wsp_.resize(nrows, m);
    CGResult cg;
    if (use_ic0_ && ic_current_)
      cg = pcg_solve_team<Exec>(IC0PreconditionedOperator<Exec, DIM>{R_, ic_}, bp_, xp_, m, tol,
                                p_.cg_max_iter, wsp_, p_.cg_team);
    else
      cg = pcg_solve_team<Exec>(R_, bp_, xp_, m, tol, p_.cg_max_iter, wsp_, p_.cg_team);
    pht_.stress_parts_cg_iterations += cg.total_iterations();
    if (!cg.converged) ok = false;
    if (c0 == 0 && cg.converged)
      for (int c = 0; c < m; ++c) pguess_[c].record(xp_, c, bp_, c, wsp_.r, c);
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

#define LFDEM_SIM_EVALUATE_MEMBERS(X, E, D)                                                    \
  X template void SimImpl<E, D>::pack_forces_into(const MultiVec<E::memory_space>&, int, bool); \
  X template void SimImpl<E, D>::term_forces();                                               \
  X template void SimImpl<E, D>::rate_independent_rhs();                                      \
  X template void SimImpl<E, D>::velocity_stats(double, VelocityStats&);                      \
  X template void SimImpl<E, D>::gather_term(const PairForceTerm<E, D>&, bool, bool&);        \
  X template StressForces<E::memory_space> SimImpl<E, D>::stress_forces() const;              \
  X template void SimImpl<E, D>::evaluate(double);                                               \
  X template void SimImpl<E, D>::scaled_stress(const StressSums&, double[2][kNumStressGroups][6]) const; \
  X template void SimImpl<E, D>::stress_observables(const double[2][kNumStressGroups][6], double, Observables&) const; \
  X template void SimImpl<E, D>::make_operator_current();                                     \
  X template void SimImpl<E, D>::complete_observables();                                      \
  X template double SimImpl<E, D>::contact_energy() const;                                    \
  X template void SimImpl<E, D>::stress_columns(StressColumn[2]) const;                       \
  X template void SimImpl<E, D>::remove_drift(const MultiVec<E::memory_space>&, int);         \
  X template void SimImpl<E, D>::stress_parts(Observables&);
LFDEM_SIM_INSTANTIATE(LFDEM_SIM_EVALUATE_MEMBERS)

}  // namespace detail
}  // namespace lfdem
