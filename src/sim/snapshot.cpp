// Host frames of SimImpl (src/sim/sim_impl.hpp): particles and contacts in the input order,
// velocities and forces in the input units.
#include "src/sim/sim_impl.hpp"

namespace lfdem {
namespace detail {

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
    auto st = springs_->history().state;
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
  auto hst = Kokkos::create_mirror_view_and_copy(Kokkos::HostSpace(), springs_->history().state);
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

#define LFDEM_SIM_SNAPSHOT_MEMBERS(X, E, D) X template void SimImpl<E, D>::snapshot(HostFrame&) const;
LFDEM_SIM_INSTANTIATE(LFDEM_SIM_SNAPSHOT_MEMBERS)

}  // namespace detail
}  // namespace lfdem
