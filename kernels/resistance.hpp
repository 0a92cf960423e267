#pragma once
// The resistance operator R_FU = Stokes drag + pairwise lubrication (xi > 0, r < r_lub) +
// contact dashpots (contacts), applied matrix-free (docs/physics.md §4.2-4.6, §5.2, §7).
//
// PUBLIC API. Mem = typename Exec::memory_space, ND = DimTraits<DIM>::ndof.
//   HydroSettings hs;   lub model, delta, lub_max_gap, sd, dashpot coefficients c_n, c_t, switches
//   ResistanceOperator<Exec, DIM> R;
//     R.build(particles, pairs, contact_state, hs)  pair blocks (once per velocity evaluation)
//         into pair-aligned Views + per-particle diagonal blocks and their inverses (block
//         Jacobi). contact_state may be an empty view: then "contact" means xi <= 0.
//     R.apply(x, y, ncols)       y = R x for the first ncols columns (gather over the full CSR:
//                                deterministic, no atomics)
//     R.precondition(r, z, ncols)  z = D^-1 r (per-particle block inverse)
//     R.apply_dot / R.precondition_dot  the same, also returning x.y per column (fused for CG)
//     R.has_pair_blocks()        false: R is block diagonal (no lubrication, no dashpot active)
//     R.hydro_rhs(b, col, accumulate[, which])   column col (+)= R_FE:E^ - R_dash . U^inf at unit
//                                rate; which = RhsLubrication | RhsDashpot (default both) picks
//                                the lubrication (R_FE:E^) or the dashpot (-R_dash . U^inf) part
//     R.assemble()               the same operator as a KokkosSparse::CrsMatrix (for spmv)
//   Small dense SPD helpers: spd_cholesky<N>, spd_inverse<N> (hand-written, tested).
//
// Unknown layout per particle p (rows p*ND + k of a MultiVec):
//   3D: (U_x, U_y, U_z, W_x, W_y, W_z);   2D monolayer: (U_x, U_z, W_y)   (docs/physics.md §4.6).
// Pair blocks (p0 < p1): d0 adds to p0's diagonal block, d1 to p1's, off is the block at
// (row p1, column p0); its transpose sits at (p0, p1).
#include "kernels/lubrication.hpp"
#include "kernels/types.hpp"  // Kokkos_Core before any Kokkos Kernels header
#include "kernels/instantiate.hpp"

#include <KokkosSparse_CrsMatrix.hpp>
#include <string>

namespace lfdem {

enum PairKind : int { PairNone = 0, PairLub = 1, PairDashpot = 2 };
// parts of the rate-proportional right-hand side (hydro_rhs): the flow-driven lubrication force
// R_FE:E^ and the dashpots' -R_dash . U^inf
enum RhsPart : unsigned { RhsLubrication = 1u, RhsDashpot = 2u, RhsAll = 3u };

struct HydroSettings {
  int lub_model = 2;          // 0 none, 1 normal (X^A, X^G, X^M only), 2 tangential
  double delta = 1e-3;        // gap regularisation
  double lub_max_gap = 0.5;   // xi_max
  double sd = 1.0;            // Stokes drag coefficient
  double dash_cn = 0.0;       // dashpot normal coefficient (4 kn t_n or 1/delta); 0 = none
  double dash_ct = 0.0;       // dashpot tangential coefficient (ln(1/delta) or 6 kt t_t)
  bool approx_dashpot_torque = false;  // LF_DEM's approximate -R_dash U_inf torque
  bool ym_in_su = false;               // Y^M instead of Y^H in R_SU (stresslet)
  bool dashpots() const { return dash_cn > 0 || dash_ct > 0; }
};

// ---------------------------------------------------------------------------------------------
// Small dense SPD algebra (row-major N x N arrays).
template <int N>
KOKKOS_INLINE_FUNCTION bool spd_cholesky(const double A[N][N], double L[N][N]) {
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) L[i][j] = 0;
  for (int j = 0; j < N; ++j) {
    double s = A[j][j];
    for (int k = 0; k < j; ++k) s -= L[j][k] * L[j][k];
    if (!(s > 0)) return false;
    const double d = kx::sqrt(s);
    L[j][j] = d;
    for (int i = j + 1; i < N; ++i) {
      double t = A[i][j];
      for (int k = 0; k < j; ++k) t -= L[i][k] * L[j][k];
      L[i][j] = t / d;
    }
  }
  return true;
}

// Ainv = A^-1 through the Cholesky factor. Returns false if A is not positive definite.
template <int N>
KOKKOS_INLINE_FUNCTION bool spd_inverse(const double A[N][N], double Ainv[N][N]) {
  double L[N][N];
  if (!spd_cholesky<N>(A, L)) return false;
  // Linv (lower triangular)
  double Li[N][N];
  for (int i = 0; i < N; ++i)
    for (int j = 0; j < N; ++j) Li[i][j] = 0;
  for (int j = 0; j < N; ++j) {
    Li[j][j] = 1.0 / L[j][j];
    for (int i = j + 1; i < N; ++i) {
      double s = 0;
      for (int k = j; k < i; ++k) s -= L[i][k] * Li[k][j];
      Li[i][j] = s / L[i][i];
    }
  }
  // A^-1 = Linv^T Linv
  for (int i = 0; i < N; ++i)
    for (int j = 0; j <= i; ++j) {
      double s = 0;
      for (int k = i; k < N; ++k) s += Li[k][i] * Li[k][j];
      Ainv[i][j] = s;
      Ainv[j][i] = s;
    }
  return true;
}

// ---------------------------------------------------------------------------------------------
// DOF packing helpers.
template <int DIM, class V>
KOKKOS_INLINE_FUNCTION void load_uw(const V& x, int i, int c, double u[3], double w[3]) {
  if (DIM == 3) {
    const int r = 6 * i;
    u[0] = x(r, c); u[1] = x(r + 1, c); u[2] = x(r + 2, c);
    w[0] = x(r + 3, c); w[1] = x(r + 4, c); w[2] = x(r + 5, c);
  } else {
    const int r = 3 * i;
    u[0] = x(r, c); u[1] = 0; u[2] = x(r + 1, c);
    w[0] = 0; w[1] = x(r + 2, c); w[2] = 0;
  }
}
// pack a (force, torque) pair into ND components
template <int DIM>
KOKKOS_INLINE_FUNCTION void pack_ft(const double f[3], const double t[3], double* out) {
  if (DIM == 3) {
    out[0] = f[0]; out[1] = f[1]; out[2] = f[2]; out[3] = t[0]; out[4] = t[1]; out[5] = t[2];
  } else {
    out[0] = f[0]; out[1] = f[2]; out[2] = t[1];
  }
}
template <int DIM>
KOKKOS_INLINE_FUNCTION void unpack_ft(const double* in, double f[3], double t[3]) {
  if (DIM == 3) {
    f[0] = in[0]; f[1] = in[1]; f[2] = in[2]; t[0] = in[3]; t[1] = in[4]; t[2] = in[5];
  } else {
    f[0] = in[0]; f[1] = 0; f[2] = in[1]; t[0] = 0; t[1] = in[2]; t[2] = 0;
  }
}

// One pair block M (rows: dofs of particle alpha, columns: dofs of particle beta) from the
// scalar functions: A = XA nn + YA (I - nn); torque on alpha from U_beta = YB_ab eps_ijk n_k;
// force on alpha from W_beta = (B^{beta alpha})^T, i.e. YB_ba; C = YC (I - nn). (docs/physics.md §4.6)
template <int DIM, class BV>
KOKKOS_INLINE_FUNCTION void fill_pair_block(const BV& M, int k, double XA, double YA, double YBab,
                                            double YBba, double YC, const double n[3]) {
  if (DIM == 3) {
    const double E[3][3] = {{0, n[2], -n[1]}, {-n[2], 0, n[0]}, {n[1], -n[0], 0}};
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) {
        const double nn = n[a] * n[b];
        const double id = a == b ? 1.0 : 0.0;
        M(k, a, b) = XA * nn + YA * (id - nn);
        M(k, 3 + a, 3 + b) = YC * (id - nn);
        M(k, 3 + a, b) = YBab * E[a][b];
        M(k, a, 3 + b) = -YBba * E[a][b];
      }
  } else {
    const double m[2] = {n[0], n[2]};
    const double t[2] = {-n[2], n[0]};
    for (int a = 0; a < 2; ++a)
      for (int b = 0; b < 2; ++b) {
        const double nn = m[a] * m[b];
        M(k, a, b) = XA * nn + YA * ((a == b ? 1.0 : 0.0) - nn);
      }
    for (int b = 0; b < 2; ++b) {
      M(k, 2, b) = YBab * t[b];
      M(k, b, 2) = YBba * t[b];
    }
    M(k, 2, 2) = YC;
  }
}

// ---------------------------------------------------------------------------------------------
template <class Exec, int DIM>
class ResistanceOperator {
 public:
  static_assert(DIM == 2 || DIM == 3, "DIM must be 2 or 3");
  using exec_space = Exec;
  using Mem = typename Exec::memory_space;
  using device_type = Kokkos::Device<Exec, Mem>;
  static constexpr int ND = DimTraits<DIM>::ndof;
  using BlockView = Kokkos::View<double* [ND][ND], Kokkos::LayoutRight, Mem>;
  using Crs = KokkosSparse::CrsMatrix<double, int, device_type, void, int>;

  // Build every block for the current geometry. Pairs: lubrication for xi > 0 and
  // dist < r_lub (skin pairs beyond it get nothing); dashpot for contacts (state >= 1, or
  // xi <= 0 when contact_state is empty) when hs.dashpots().
  void build(const Particles<Mem>& p, const PairTable<Mem>& pt, const IView1D<Mem>& contact_state,
             const HydroSettings& hs);

  void apply(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int ncols) const;
  // y = R x and xy[c] = x(:,c) . y(:,c) in the same pass (CG's p.Ap)
  void apply_dot(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int ncols, double xy[2]) const;
  template <int NC>  // (public: nvcc forbids extended lambdas in private member functions)
  void apply_dot_nc(const MultiVec<Mem>& x, const MultiVec<Mem>& y, double xy[2]) const;
  void precondition(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const;
  // z = D^-1 r and rz[c] = r(:,c) . z(:,c) in the same pass (CG's r.z)
  void precondition_dot(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols, double rz[2]) const;
  // b(:, col) (+)= R_FE:E^ - R_dash . U^inf(E^), unit shear rate (docs/physics.md §4.7, §5.2)
  void hydro_rhs(const MultiVec<Mem>& b, int col, bool accumulate, unsigned which = RhsAll) const;
  Crs assemble() const;

  bool has_pair_blocks() const { return n_active_ > 0; }
  int active_pairs() const { return n_active_; }
  int lubricated_pairs() const { return n_lub_; }
  int dashpot_pairs() const { return n_dash_; }
  int failed_diagonal_inversions() const { return n_bad_diag_; }
  int n() const { return n_; }
  int npairs() const { return npairs_; }
  const HydroSettings& settings() const { return hs_; }

  // pair-aligned data (valid after build)
  IView1D<Mem> kind;   // PairKind per pair
  View1D<Mem> sx, sy;  // c_X, c_Y (lubrication) or c_n, c_t (dashpot); 0 otherwise
  BlockView d0, d1, off;
  BlockView diag, dinv;  // per particle
  // Row-ordered copy of the active off-diagonal blocks (CSR: rowoff, n+1): entry e of row i
  // holds the block (row i, column rownbr(e)) -- off or its transpose -- in full-list order,
  // so that the apply streams through memory instead of jumping to pair k.
  IView1D<Mem> rowoff, rownbr;
  BlockView rowblk;
  // The size-ratio coefficients of the resistance functions (lub::resistance_coeffs and
  // lub::strain_coeffs of a pair's two radii), pair k's at entry coef_index(k), computed when
  // build() first sees a pair table (PairTable::generation) and kept until the next rebuild;
  // every step recomputed them per pair and kernel (~10 divisions each: 8-9 % of a step at
  // N = 500, perf/README.md "Per-step kernels at N = 500"). With at most kMaxRadiusClasses
  // distinct radii (mono-, bi-, tridisperse) one entry per ordered pair of radii, index
  // (class of p0) m + (class of p1): one entry per pair, 288 bytes read every step, was over
  // 40 % of the pair data (N = 2000, perf/README.md "Session 18"); a new table finds its
  // pairs' radii among those of the last on the device, and counts the distinct radii on the
  // host only when one is missing. Otherwise one entry per pair. The same expressions of the
  // same radii: the same bits.
  static constexpr int kMaxRadiusClasses = 16;
  // the largest number of distinct radii kept as a table (default kMaxRadiusClasses; tests set
  // 0 to take the per-pair path); the next build recomputes the coefficients
  void set_max_radius_classes(int m) {
    max_radius_classes_ = m;
    coef_generation_ = 0;
    radius_values_ = View1D<Mem>();
    per_pair_n_ = -1;
  }
  Kokkos::View<lub::ResistanceCoeffs*, Mem> rcoef;
  Kokkos::View<lub::StrainCoeffs*, Mem> scoef;
  IView1D<Mem> coef_index;
  PairTable<Mem> pt;     // shallow copy of the table used by the last build
  Particles<Mem> parts;  // shallow copy

 private:
  HydroSettings hs_;
  int n_ = 0, npairs_ = 0, n_active_ = 0, n_lub_ = 0, n_dash_ = 0, n_bad_diag_ = 0;
  long long coef_generation_ = 0;  // the pair table rcoef/scoef hold (0: none)
  int max_radius_classes_ = kMaxRadiusClasses;
  // the distinct radii of the table path (empty: none yet, or per pair); per_pair_n_: the
  // particle count whose radii were last found polydisperse (-1: none), whose next tables go
  // per pair without counting the radii again (radii that become few in place would only be
  // slower, never wrong)
  View1D<Mem> radius_values_;
  int per_pair_n_ = -1;

 public:
  // rcoef/scoef for this table, unless they already hold it (public: nvcc lambdas)
  void refresh_coeffs(const Particles<Mem>& p, const PairTable<Mem>& table);
  // coef_index from radius_values_; false if a pair's radius is not among them
  bool index_pairs(const Particles<Mem>& p, const PairTable<Mem>& table);
  void size_coeffs(int entries);  // rcoef/scoef of that many entries
  // build()'s two phases (public: nvcc lambdas): the pair blocks, their counts and the row
  // copy's offsets; then the diagonal blocks, their inverses and the row copy. Loops of
  // kernels/row_reduce.hpp only, no allocation: build() runs them as one host team
  void build_pairs(const IView1D<Mem>& contact_state, int& na, int& nl, int& nd, int& nrow_entries);
  void build_diag(int& bad);
  // build() on a host of several threads as one host team (default), or as Kokkos regions;
  // the same blocks either way
  void set_team(bool on) { team_ = on; }

 private:
  bool team_ = true;
};

#define LFDEM_RESISTANCE_SIGNATURES(X, E, D) X template class ResistanceOperator<E, D>;
LFDEM_INSTANTIATE(LFDEM_RESISTANCE_SIGNATURES, extern)

}  // namespace lfdem
