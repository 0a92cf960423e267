// One time step of SimImpl (src/sim/sim_impl.hpp): Euler or Heun predictor-corrector
// (docs/physics.md §9.1) with the adaptive dt of §9.2, the pair-table refresh, and the tests
// that stop a run (non-finite dt, a strain that does not advance, shear jamming).
#include "src/sim/sim_impl.hpp"

namespace lfdem {
namespace detail {

template <class Exec, int DIM>
double SimImpl<Exec, DIM>::adapt_dt() const {
  const double g = std::fabs(shear_rate_);  // stress control: gamma_dot may be <= 0 (jam_steps)
  // dt_slide_lag: LF_DEM's rule, the sliding speed of the previous evaluation
  const double vm = std::max(max_vna_, p_.dt_slide_lag ? max_slide_prev_ : max_slide_);
  double dt = vm > 0 ? p_.disp_max / vm : (g > 0 ? p_.disp_max / g : p_.disp_max);
  if (dt * g > p_.disp_max) dt = p_.disp_max / g;
  // local_error: the controller's proposal, capped by the displacement rule above
  if (p_.dt_rule == DtRule::LocalError && dt_next_ > 0 && dt_next_ < dt) dt = dt_next_;
  if (q_.dt_max > 0 && dt > q_.dt_max) dt = q_.dt_max;
  if (q_.dt_min > 0 && dt < q_.dt_min) dt = q_.dt_min;
  return dt;
}

// dt_rule local_error (docs/physics.md §9.2). The Euler step x' = x + v(x) dt has the local
// error (dt^2/2) dv/dt ~ (dt/2)(v(x') - v(x)), which the evaluation at x' gives for free (it is
// the next step's velocity; Heun's corrector would remove exactly this). Per particle the
// estimate is (dt/2)(|dU| + a |dW| + 2 a |d gamma_dot|): the change of its non-affine
// translation, of its rotation at its surface (what the contact springs' tangential stretch
// integrates), and of the affine velocity difference across a pair. The next dt is
// dt * clamp(kSafety sqrt(tol / e), kShrinkMin, kGrowMax) of the largest e; a step with
// e > kRejectFactor tol is taken again from the step backup (SimImpl::step).
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::control_local_error(double dt, double g0) {
  auto U = una_;
  auto P = bk_.solver[bk_.una];  // the non-affine velocities at the step's start (step backup)
  auto rad = parts_.radius;
  const double dg = std::fabs(shear_rate_ - g0);
  double m = 0;
  Kokkos::parallel_reduce(
      "lfdem::local_error", Kokkos::RangePolicy<Exec>(0, n_),
      KOKKOS_LAMBDA(const int i, double& mx) {
        double d[ND];
        for (int a = 0; a < ND; ++a) d[a] = U(i * ND + a, 0) - P(i * ND + a, 0);
        double f[3], t[3];
        unpack_ft<DIM>(d, f, t);
        const double a = rad(i);
        const double e = kx::sqrt(f[0] * f[0] + f[1] * f[1] + f[2] * f[2]) +
                         a * kx::sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]) + 2 * a * dg;
        if (e > mx) mx = e;
      },
      Kokkos::Max<double>(m));
  const double e = 0.5 * dt * std::max(m, 0.0);
  const double tol = p_.local_error_tol;
  const double f = e > 0 ? std::min(kGrowMax, std::max(kShrinkMin, kSafety * std::sqrt(tol / e))) : kGrowMax;
  dt_next_ = f * dt;
  step_rejected_ = e > kRejectFactor * tol;
  if (!step_rejected_) {
    pht_.local_error_sum += e;
    pht_.local_error_max = std::max(pht_.local_error_max, e);
  }
}

template <class Exec, int DIM>
// x += v dt (+ mode 1: x += (v dt - vpred dt_p)); wrap; lab v_x jumps by -cross * rate * lz.
void SimImpl<Exec, DIM>::move(double dt, double dtp, bool corrector, bool store_pred, double rate) {
  auto pos = parts_.pos, vel = parts_.vel, om = parts_.omega;
  auto vp = vpred_, wp = wpred_;
  auto cr = cross_;
  const Box b = box_;
  const double jump = rate * b.lz;
  for_rows<Exec>(
      "lfdem::move", n_, KOKKOS_LAMBDA(const int i) {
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

template <class Exec, int DIM>
// After the corrector changes the LE offset by dD, particles wrapped across z in the
// predictor must follow the new offset.
void SimImpl<Exec, DIM>::shift_crossers(double dD) {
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

// The pair force terms' per-pair histories over dt at rate (the contact springs' tangential
// stretch), with the pair geometry at the start of the step.
template <class Exec, int DIM>
void SimImpl<Exec, DIM>::advance_histories(double dt, double rate, bool from_saved) {
  for (auto& t : terms_) t->advance_history(pt_, parts_, dt, rate, box_, from_saved);
}

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::refresh_pairs() {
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
    for (auto& t : terms_) t->pairs_rebuilt(old, pt_, n_);  // histories carried by pair key
    resize_pair_buffers();
  }
  // the geometry (a rebuild leaves it current) and the contact states of the new geometry:
  // row loops only, one host team (in_team)
  in_team([&]() {
    if (!rebuilt) update_pair_geometry<Exec, DIM>(parts_, box_, pt_);
    for (auto& t : terms_) t->geometry_updated(pt_, parts_);
  });
}

template <class Exec, int DIM>
// Why dt is not a positive finite number (an endless run otherwise: the strain never moves).
std::string SimImpl<Exec, DIM>::dt_diagnosis(double dt) const {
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

template <class Exec, int DIM>
void SimImpl<Exec, DIM>::do_step() {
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
    // the histories (in place) and the positions over dt: one host team (in_team); the box's
    // offset moves first (the histories read only its lz)
    box_.advance_shear(g0 * dt);
    in_team([&]() {
      advance_histories(dt, g0, /*from_saved=*/false);
      move(dt, 0, false, false, g0);
    });
    strain_ = target > 0 ? stop_strain_ : strain0 + g0 * dt;
    time_ += dt;
    dt_ = dt;
    lap(pht_.update);
    refresh_pairs();
    lap(pht_.neighbor);
    evaluate();
    if (p_.dt_rule == DtRule::LocalError) control_local_error(dt, g0);
  } else {
    // predictor
    // from the histories at t: saved by step() (same pair table: no rebuild in between)
    advance_histories(dt, g0, /*from_saved=*/true);
    lap(pht_.forces);
    box_.advance_shear(g0 * dt);
    move(dt, 0, false, true, g0);
    strain_ = strain0 + g0 * dt;
    lap(pht_.update);
    update_pair_geometry<Exec, DIM>(parts_, box_, pt_);
    for (auto& t : terms_) t->geometry_updated(pt_, parts_);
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
    advance_histories(dtc, gav, /*from_saved=*/true);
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

#define LFDEM_SIM_INTEGRATOR_MEMBERS(X, E, D)                                              \
  X template double SimImpl<E, D>::adapt_dt() const;                                      \
  X template void SimImpl<E, D>::control_local_error(double, double);                     \
  X template void SimImpl<E, D>::move(double, double, bool, bool, double);                \
  X template void SimImpl<E, D>::shift_crossers(double);                                  \
  X template void SimImpl<E, D>::advance_histories(double, double, bool);                 \
  X template void SimImpl<E, D>::refresh_pairs();                                         \
  X template std::string SimImpl<E, D>::dt_diagnosis(double) const;                       \
  X template void SimImpl<E, D>::do_step();
LFDEM_SIM_INSTANTIATE(LFDEM_SIM_INTEGRATOR_MEMBERS)

}  // namespace detail
}  // namespace lfdem
