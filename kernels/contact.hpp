#pragma once
// Contact springs, Coulomb friction and the tangential history (docs/physics.md §5.1). Dashpots are part
// of the resistance operator (hydrodynamics), not here.
//
// PUBLIC API (stable). Mem = typename Exec::memory_space.
//   ContactParams cp (src/term_params.hpp: contact_params(SimParams))  kn, kt, kr, mu_s, mu_d, mu_r, model
//   ContactHistory<Mem> make_contact_history<Exec>(npairs, rolling)           zeroed, state 0
//   ContactHistory<Mem> reattach_contact_history<Exec>(old_pt, old_hist, new_pt, n, rolling)
//       history of every pair of new_pt found by pair key (p0*n + p1) in old_pt (binary search
//       of old_pt's keys, which are sorted because the half list is sorted by (p0, p1));
//       pairs that are new get state 0, u_t = 0.
//   tangential_increment<Exec, DIM>(pt, particles, hist, base_ut, base_ur, dt, shear_rate, box, cp)
//       for every pair with state >= 2 (and rolling with state >= 1 when cp.rolling()):
//         u_t = base_ut + w dt,  w = (v1 + nz*shear_rate*lz x - v0) - (a0 w0 + a1 w1) x n,
//         w <- w - (w.n) n; with the pair geometry (n, image) of the OLD positions (docs/physics.md §2
//       order). State 1 pairs get u_t = base_ut, state 0 pairs u_t = 0. Euler: pass hist.ut
//       as base (in place); predictor-corrector: pass the u_t saved at t (same pair table: no
//       rebuild in between).
//   coulomb_update<Exec, DIM>(pt, particles, hist, cp)      (after update_pair_geometry)
//       xi > 0: state 0, u_t = 0. xi <= 0: newly active -> u_t = 0 and previous state taken as 2;
//       u_t <- u_t - (u_t.n)n with the NEW normal; mu = 0 or FrictionModel::None -> state 1,
//       u_t = 0; Infinite -> 2; Coulomb: threshold mu_s N (previous state 2) or mu_d N,
//       |kt abar u_t| > threshold -> state 3 with |kt abar u_t| = mu_d N, else 2.
//       N = f_n = kn abar^2 (-xi) (spring only). Rolling (kr > 0): |kr abar u_r| capped at mu_r N.
//   PairForces<Mem> make_pair_forces<Exec>(npairs)          per-pair f0, t0, t1, fn, ft
//   contact_spring_forces<Exec, DIM>(pt, particles, hist, cp, pf)
//       per pair: fn = kn abar^2 (-xi) (state >= 1, else 0), ft = kt abar u_t (state >= 2),
//       f0 = -fn n + ft (force on p0; p1 gets -f0), t0 = a0 n x ft, t1 = a1 n x ft
//       (+ rolling a0 n x fr, -a1 n x fr). Non-contacts: all zero. Overwrites pf.
//   gather_pair_forces<Exec, DIM>(pt, f0, t0, t1, force, torque, accumulate)
//       force(i) (+)= sum over i's full-CSR row of (+f0 if i = p0 else -f0), torque(i) (+)= t0 or
//       t1; no atomics, deterministic. t0/t1/torque may be empty views (extent 0): forces only.
//   count_contacts<Exec>(hist, npairs) -> {contacts (state>=1), frictional (state>=2), sliding}
// abar = (a0 + a1)/2. In 2D (DIM = 2) the y components of u_t, f and the x, z torques are zero.
#include <stdexcept>

#include "kernels/neighbor_list.hpp"
#include "kernels/types.hpp"
#include "kernels/friction_model.hpp"
#include "kernels/instantiate.hpp"

namespace lfdem {

// Tangential relative surface velocity of a contact (docs/physics.md §5.1):
// w = (v1 + shift_vx x_hat - v0) - (a0 w0 + a1 w1) x n, projected off n. shift_vx is the
// Lees-Edwards image velocity nz * shear_rate * lz of p1. Used by the u_t increment and by
// the time-step's sliding-speed bound, so both see the same slip.
template <class V, class R>
KOKKOS_FORCEINLINE_FUNCTION void tangential_slip_velocity(const V& vel, const V& om, const R& rad, int i,
                                                         int j, const double n[3], double shift_vx,
                                                         double wt[3]) {
  const double ai = rad(i), aj = rad(j);
  const double wv[3] = {ai * om(i, 0) + aj * om(j, 0), ai * om(i, 1) + aj * om(j, 1),
                        ai * om(i, 2) + aj * om(j, 2)};
  double w[3] = {vel(j, 0) + shift_vx - vel(i, 0), vel(j, 1) - vel(i, 1), vel(j, 2) - vel(i, 2)};
  w[0] -= wv[1] * n[2] - wv[2] * n[1];
  w[1] -= wv[2] * n[0] - wv[0] * n[2];
  w[2] -= wv[0] * n[1] - wv[1] * n[0];
  const double wn = w[0] * n[0] + w[1] * n[1] + w[2] * n[2];
  for (int c = 0; c < 3; ++c) wt[c] = w[c] - wn * n[c];
}

struct ContactParams {
  double kn = 1e4, kt = 5e3, kr = 0.0;
  double mu_s = 1.0, mu_d = 1.0, mu_r = 0.0;
  FrictionModel friction = FrictionModel::Coulomb;
  bool rolling() const { return kr > 0; }
  bool frictional() const {
    return friction == FrictionModel::Infinite || (friction == FrictionModel::Coulomb && mu_s > 0);
  }
};

template <class Mem>
struct PairForces {
  int npairs = 0;
  Vec3View<Mem> f0;  // force on p0 (p1 gets -f0)
  Vec3View<Mem> t0;  // torque on p0
  Vec3View<Mem> t1;  // torque on p1
  View1D<Mem> fn;    // normal spring force (> 0 repulsive)
  Vec3View<Mem> ft;  // tangential spring force on p0
};

template <class Exec>
PairForces<typename Exec::memory_space> make_pair_forces(int npairs) {
  using Mem = typename Exec::memory_space;
  PairForces<Mem> pf;
  pf.npairs = npairs;
  pf.f0 = Vec3View<Mem>("lfdem::pf_f0", npairs);
  pf.t0 = Vec3View<Mem>("lfdem::pf_t0", npairs);
  pf.t1 = Vec3View<Mem>("lfdem::pf_t1", npairs);
  pf.fn = View1D<Mem>("lfdem::pf_fn", npairs);
  pf.ft = Vec3View<Mem>("lfdem::pf_ft", npairs);
  return pf;
}

template <class Exec>
ContactHistory<typename Exec::memory_space> make_contact_history(int npairs, bool rolling) {
  using Mem = typename Exec::memory_space;
  ContactHistory<Mem> h;
  h.ut = Vec3View<Mem>("lfdem::hist_ut", npairs);
  h.ur = Vec3View<Mem>("lfdem::hist_ur", rolling ? npairs : 0);
  h.state = IView1D<Mem>("lfdem::hist_state", npairs);
  return h;
}

template <class Exec>
ContactHistory<typename Exec::memory_space> reattach_contact_history(
    const PairTable<typename Exec::memory_space>& old_pt,
    const ContactHistory<typename Exec::memory_space>& old_h,
    const PairTable<typename Exec::memory_space>& new_pt, int n, bool rolling) {
  using Mem = typename Exec::memory_space;
  ContactHistory<Mem> h = make_contact_history<Exec>(new_pt.npairs, rolling);
  const int nold = old_pt.npairs;
  if (new_pt.npairs == 0 || nold == 0 || old_h.state.extent(0) == 0) return h;
  auto op0 = old_pt.p0, op1 = old_pt.p1, np0 = new_pt.p0, np1 = new_pt.p1;
  auto out = old_h.ut, our = old_h.ur;
  auto ost = old_h.state;
  auto hut = h.ut, hur = h.ur;
  auto hst = h.state;
  const bool roll = rolling && our.extent(0) == (size_t)nold;
  const long long nn = n;
  // precondition of the binary search: old keys strictly increasing (true for NeighborList's
  // half list); one reduction per rebuild
  int unsorted = 0;
  Kokkos::parallel_reduce(
      "lfdem::reattach_check_sorted", Kokkos::RangePolicy<Exec>(1, nold),
      KOKKOS_LAMBDA(const int k, int& bad) {
        const long long a = (long long)op0(k - 1) * nn + op1(k - 1);
        const long long c = (long long)op0(k) * nn + op1(k);
        bad += c <= a ? 1 : 0;
      },
      unsorted);
  if (unsorted > 0)
    throw std::runtime_error("lfdem::reattach_contact_history: old pair table not sorted by (p0, p1)");
  Kokkos::parallel_for(
      "lfdem::reattach_contact_history", Kokkos::RangePolicy<Exec>(0, new_pt.npairs),
      KOKKOS_LAMBDA(const int k) {
        const long long key = (long long)np0(k) * nn + np1(k);
        int lo = 0, hi = nold - 1, q = -1;
        while (lo <= hi) {
          const int mid = lo + (hi - lo) / 2;
          const long long km = (long long)op0(mid) * nn + op1(mid);
          if (km == key) { q = mid; break; }
          if (km < key) lo = mid + 1; else hi = mid - 1;
        }
        if (q >= 0) {
          hst(k) = ost(q);
          for (int c = 0; c < 3; ++c) hut(k, c) = out(q, c);
          if (roll)
            for (int c = 0; c < 3; ++c) hur(k, c) = our(q, c);
        }
      });
  return h;
}

template <class Exec, int DIM>
void tangential_increment(const PairTable<typename Exec::memory_space>& pt,
                          const Particles<typename Exec::memory_space>& p,
                          const ContactHistory<typename Exec::memory_space>& hist,
                          const Vec3View<typename Exec::memory_space>& base_ut,
                          const Vec3View<typename Exec::memory_space>& base_ur, double dt,
                          double shear_rate, const Box& box, const ContactParams& cp) {
  if (pt.npairs == 0) return;
  auto p0 = pt.p0, p1 = pt.p1;
  auto nvec = pt.nvec;
  auto image = pt.image;
  auto vel = p.vel, om = p.omega;
  auto rad = p.radius;
  auto ut = hist.ut, ur = hist.ur;
  auto st = hist.state;
  auto but = base_ut, bur = base_ur;
  const bool roll = cp.rolling() && ur.extent(0) > 0 && bur.extent(0) > 0;
  const double dv = shear_rate * box.lz;  // velocity jump across the sheared boundary
  for_rows<Exec>(
      "lfdem::tangential_increment", pt.npairs,
      KOKKOS_LAMBDA(const int k) {
        // scalars, not arrays: on Kokkos::Serial this lambda is not inlined into the loop, and
        // arrays left in memory made each pair wait on a store-to-load forward (N = 500: 17 us
        // per call on Serial, 4 on OpenMP with one thread; perf/README.md "Session 19")
        const int s = st(k);
        if (s < 1) {  // state 0: no history
          ut(k, 0) = 0; ut(k, 1) = 0; ut(k, 2) = 0;
          if (roll) { ur(k, 0) = 0; ur(k, 1) = 0; ur(k, 2) = 0; }
          return;
        }
        double u0 = but(k, 0), u1 = but(k, 1), u2 = but(k, 2);
        const int i = p0(k), j = p1(k);
        const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
        if (s >= 2) {
          double wt[3];
          tangential_slip_velocity(vel, om, rad, i, j, n, image(k, 2) * dv, wt);
          u0 += wt[0] * dt;
          u1 += wt[1] * dt;
          u2 += wt[2] * dt;
        }
        ut(k, 0) = u0;
        ut(k, 1) = DIM == 2 ? 0.0 : u1;
        ut(k, 2) = u2;
        if (roll) {
          const double ared = rad(i) * rad(j) / (rad(i) + rad(j));
          const double dw0 = om(j, 0) - om(i, 0), dw1 = om(j, 1) - om(i, 1), dw2 = om(j, 2) - om(i, 2);
          // v_roll = 2 a_red (w1 - w0) x n
          const double r0 = bur(k, 0) + 2.0 * ared * (dw1 * n[2] - dw2 * n[1]) * dt;
          const double r1 = bur(k, 1) + 2.0 * ared * (dw2 * n[0] - dw0 * n[2]) * dt;
          const double r2 = bur(k, 2) + 2.0 * ared * (dw0 * n[1] - dw1 * n[0]) * dt;
          ur(k, 0) = r0;
          ur(k, 1) = DIM == 2 ? 0.0 : r1;
          ur(k, 2) = r2;
        }
      });
}

template <class Exec, int DIM>
void coulomb_update(const PairTable<typename Exec::memory_space>& pt,
                    const Particles<typename Exec::memory_space>& p,
                    const ContactHistory<typename Exec::memory_space>& hist,
                    const ContactParams& cp) {
  if (pt.npairs == 0) return;
  auto p0 = pt.p0, p1 = pt.p1;
  auto nvec = pt.nvec;
  auto xiv = pt.xi;
  auto rad = p.radius;
  auto ut = hist.ut, ur = hist.ur;
  auto st = hist.state;
  const bool roll = cp.rolling() && ur.extent(0) > 0;
  const int model = cp.friction == FrictionModel::None
                        ? 0
                        : (cp.friction == FrictionModel::Infinite ? 3 : (cp.mu_s > 0 ? 1 : 0));
  const double kn = cp.kn, kt = cp.kt, kr = cp.kr, mus = cp.mu_s, mud = cp.mu_d, mur = cp.mu_r;
  for_rows<Exec>(
      "lfdem::coulomb_update", pt.npairs,
      KOKKOS_LAMBDA(const int k) {
        const double xi = xiv(k);
        int s = st(k);
        if (xi > 0) {  // open: no contact, no history
          st(k) = 0;
          for (int c = 0; c < 3; ++c) ut(k, c) = 0;
          if (roll)
            for (int c = 0; c < 3; ++c) ur(k, c) = 0;
          return;
        }
        double u[3] = {ut(k, 0), ut(k, 1), ut(k, 2)};
        double ro[3] = {0, 0, 0};
        if (roll) { ro[0] = ur(k, 0); ro[1] = ur(k, 1); ro[2] = ur(k, 2); }
        if (s == 0) {  // activation
          u[0] = u[1] = u[2] = 0;
          ro[0] = ro[1] = ro[2] = 0;
          s = 2;
        }
        const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
        const double un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
        for (int c = 0; c < 3; ++c) u[c] -= un * n[c];
        const double rn = ro[0] * n[0] + ro[1] * n[1] + ro[2] * n[2];
        for (int c = 0; c < 3; ++c) ro[c] -= rn * n[c];
        if (DIM == 2) { u[1] = 0; ro[1] = 0; }
        const double abar = 0.5 * (rad(p0(k)) + rad(p1(k)));
        const double N = kn * abar * abar * (-xi);
        int snew;
        if (model == 0) {
          snew = 1;
          u[0] = u[1] = u[2] = 0;
        } else if (model == 3) {
          snew = 2;
        } else {
          const double thr = (s == 2 ? mus : mud) * N;
          const double ulen = kx::sqrt(u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
          const double ft = kt * abar * ulen;
          if (ft > thr) {
            snew = 3;
            const double scale = ulen > 0 ? mud * N / (kt * abar * ulen) : 0.0;
            for (int c = 0; c < 3; ++c) u[c] *= scale;
          } else {
            snew = 2;
          }
        }
        if (roll) {
          const double rlen = kx::sqrt(ro[0] * ro[0] + ro[1] * ro[1] + ro[2] * ro[2]);
          const double fr = kr * abar * rlen;
          const double cap = mur * N;
          if (fr > cap) {
            const double scale = rlen > 0 ? cap / (kr * abar * rlen) : 0.0;
            for (int c = 0; c < 3; ++c) ro[c] *= scale;
          }
          for (int c = 0; c < 3; ++c) ur(k, c) = ro[c];
        }
        st(k) = snew;
        for (int c = 0; c < 3; ++c) ut(k, c) = u[c];
      });
}

template <class Exec, int DIM>
void contact_spring_forces(const PairTable<typename Exec::memory_space>& pt,
                           const Particles<typename Exec::memory_space>& p,
                           const ContactHistory<typename Exec::memory_space>& hist,
                           const ContactParams& cp,
                           const PairForces<typename Exec::memory_space>& pf) {
  if (pt.npairs == 0) return;
  auto p0 = pt.p0, p1 = pt.p1;
  auto nvec = pt.nvec;
  auto xiv = pt.xi;
  auto rad = p.radius;
  auto ut = hist.ut, ur = hist.ur;
  auto st = hist.state;
  auto f0 = pf.f0, t0 = pf.t0, t1 = pf.t1, ftv = pf.ft;
  auto fnv = pf.fn;
  const bool roll = cp.rolling() && ur.extent(0) > 0;
  const double kn = cp.kn, kt = cp.kt, kr = cp.kr;
  for_rows<Exec>(
      "lfdem::contact_spring_forces", pt.npairs,
      KOKKOS_LAMBDA(const int k) {
        const int s = st(k);
        double f[3] = {0, 0, 0}, ta[3] = {0, 0, 0}, tb[3] = {0, 0, 0}, ft[3] = {0, 0, 0};
        double fn = 0;
        if (s >= 1) {
          const double a0 = rad(p0(k)), a1 = rad(p1(k));
          const double abar = 0.5 * (a0 + a1);
          const double n[3] = {nvec(k, 0), nvec(k, 1), nvec(k, 2)};
          fn = kn * abar * abar * (-xiv(k));
          if (s >= 2)
            for (int c = 0; c < 3; ++c) ft[c] = kt * abar * ut(k, c);
          const double nxt[3] = {n[1] * ft[2] - n[2] * ft[1], n[2] * ft[0] - n[0] * ft[2],
                                 n[0] * ft[1] - n[1] * ft[0]};
          for (int c = 0; c < 3; ++c) {
            f[c] = -fn * n[c] + ft[c];
            ta[c] = a0 * nxt[c];
            tb[c] = a1 * nxt[c];
          }
          if (roll) {
            const double fr[3] = {kr * abar * ur(k, 0), kr * abar * ur(k, 1), kr * abar * ur(k, 2)};
            const double nxr[3] = {n[1] * fr[2] - n[2] * fr[1], n[2] * fr[0] - n[0] * fr[2],
                                   n[0] * fr[1] - n[1] * fr[0]};
            for (int c = 0; c < 3; ++c) {
              ta[c] += a0 * nxr[c];
              tb[c] -= a1 * nxr[c];
            }
          }
          if (DIM == 2) {
            f[1] = 0; ft[1] = 0;
            ta[0] = ta[2] = 0; tb[0] = tb[2] = 0;
          }
        }
        fnv(k) = fn;
        for (int c = 0; c < 3; ++c) {
          f0(k, c) = f[c];
          t0(k, c) = ta[c];
          t1(k, c) = tb[c];
          ftv(k, c) = ft[c];
        }
      });
}

template <class Exec, int DIM>
void gather_pair_forces(const PairTable<typename Exec::memory_space>& pt,
                        const Vec3View<typename Exec::memory_space>& f0,
                        const Vec3View<typename Exec::memory_space>& t0,
                        const Vec3View<typename Exec::memory_space>& t1,
                        const Vec3View<typename Exec::memory_space>& force,
                        const Vec3View<typename Exec::memory_space>& torque, bool accumulate) {
  const int n = (int)force.extent(0);
  if (n == 0) return;
  auto off = pt.full_offsets;
  auto fp = pt.full_pairs;
  auto p0 = pt.p0;
  const bool has_off = off.extent(0) > 0 && pt.npairs > 0;
  const bool tq = torque.extent(0) > 0 && t0.extent(0) > 0 && t1.extent(0) > 0;
  auto F = f0;
  auto A = t0, B = t1;
  auto fo = force, to = torque;
  for_rows<Exec>(
      "lfdem::gather_pair_forces", n, KOKKOS_LAMBDA(const int i) {
        double f[3] = {0, 0, 0}, t[3] = {0, 0, 0};
        if (has_off) {
          for (int e = off(i); e < off(i + 1); ++e) {
            const int k = fp(e);
            if (p0(k) == i) {
              for (int c = 0; c < 3; ++c) f[c] += F(k, c);
              if (tq)
                for (int c = 0; c < 3; ++c) t[c] += A(k, c);
            } else {
              for (int c = 0; c < 3; ++c) f[c] -= F(k, c);
              if (tq)
                for (int c = 0; c < 3; ++c) t[c] += B(k, c);
            }
          }
        }
        if (accumulate) {
          for (int c = 0; c < 3; ++c) fo(i, c) += f[c];
          if (tq)
            for (int c = 0; c < 3; ++c) to(i, c) += t[c];
        } else {
          for (int c = 0; c < 3; ++c) fo(i, c) = f[c];
          if (tq)
            for (int c = 0; c < 3; ++c) to(i, c) = t[c];
        }
      });
}

struct ContactCounts {
  int contacts = 0, frictional = 0, sliding = 0;
};
template <class Exec>
ContactCounts count_contacts(const ContactHistory<typename Exec::memory_space>& hist, int npairs) {
  ContactCounts r;
  if (npairs == 0) return r;
  auto st = hist.state;
  int a = 0, b = 0, c = 0;
  count_rows<Exec>(
      "lfdem::count_contacts", npairs,
      KOKKOS_LAMBDA(const int k, int& x, int& y, int& z) {
        const int s = st(k);
        x += s >= 1 ? 1 : 0;
        y += s >= 2 ? 1 : 0;
        z += s == 3 ? 1 : 0;
      },
      a, b, c);
  r.contacts = a;
  r.frictional = b;
  r.sliding = c;
  return r;
}

// Explicit instantiations (kernels/instantiate.hpp): declared here, defined in contact.cpp.
#define LFDEM_CONTACT_SIGNATURES(X, E, D)                                                      \
  X template void tangential_increment<E, D>(                                                  \
      const PairTable<E::memory_space>&, const Particles<E::memory_space>&,                    \
      const ContactHistory<E::memory_space>&, const Vec3View<E::memory_space>&,                \
      const Vec3View<E::memory_space>&, double, double, const Box&, const ContactParams&);     \
  X template void coulomb_update<E, D>(const PairTable<E::memory_space>&,                      \
                                       const Particles<E::memory_space>&,                      \
                                       const ContactHistory<E::memory_space>&,                 \
                                       const ContactParams&);                                  \
  X template void contact_spring_forces<E, D>(                                                 \
      const PairTable<E::memory_space>&, const Particles<E::memory_space>&,                    \
      const ContactHistory<E::memory_space>&, const ContactParams&,                            \
      const PairForces<E::memory_space>&);                                                     \
  X template void gather_pair_forces<E, D>(                                                    \
      const PairTable<E::memory_space>&, const Vec3View<E::memory_space>&,                     \
      const Vec3View<E::memory_space>&, const Vec3View<E::memory_space>&,                      \
      const Vec3View<E::memory_space>&, const Vec3View<E::memory_space>&, bool);
LFDEM_INSTANTIATE(LFDEM_CONTACT_SIGNATURES, extern)

}  // namespace lfdem
