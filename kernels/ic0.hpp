#pragma once
// Block incomplete Cholesky IC(0) of the resistance operator, as a CG preconditioner.
//
// Why: near jamming the block-Jacobi-preconditioned R_FU needs ~100-150 CG passes per step
// at cg_tol 1e-8 (kappa after block Jacobi ~150-200); an incomplete factorisation on the
// particle-block pattern of R cuts that by ~3x. The pattern is R's own: the
// per-particle diagonal blocks plus every active pair block (lubrication or dashpot); no
// fill-in. Particles are taken in the elimination order below (index order with one domain).
//
// Factorisation (left-looking, "LDL^T with the lower blocks kept"):  M = (D + W) D^-1 (D + W^T)
//   for i = 0 .. n-1, for k in lower(i) ascending:
//     W_ik = A_ik - sum_{m in lower(i) & lower(k), m < k} W_im D_m^-1 W_km^T
//   D_i = A_ii - sum_{k in lower(i)} W_ik D_k^-1 W_ik^T
// Solve M z = r: forward  u_i = D_i^-1 (r_i - sum_k W_ik u_k);
//                backward z_i = u_i - D_i^-1 sum_{j > i} W_ji^T z_j.
// If a pivot block D_i is not positive definite (IC(0) of a non-M-matrix can break down),
// the factorisation is redone for A + alpha diag(A) with alpha = 1e-3, 1e-2, 1e-1, 1 (a
// Manteuffel shift); if all fail, factor() returns false and the caller falls back to block
// Jacobi for that solve. shift() reports the alpha used.
//
// Execution policy (domains and a separator): the factorisation and the sweeps are sequential
// recurrences in the elimination order, so for parallelism the particles are split into m
// domains, contiguous index ranges (the Simulation's spatial order makes a domain a band of z
// slabs), m = the largest power of two <= 64 with at least chunk_rows() particles per domain
// ([solver].ic0_chunk, default 1000: N = 2000 gives 2 domains, N < 2000 one). A particle with
// an active pair into a lower-numbered domain belongs to the separator, so no pair joins the
// interiors of two domains. The elimination order is every domain's interior (by index), then
// the separator (by index): the factor of that symmetric permutation of R, with every coupling
// kept (nothing is dropped between domains, unlike a block-Jacobi split). The domains' rows are
// factored and swept as independent work items of Exec, the separator's in one work item
// between the forward and the backward sweeps of the domains. With N = 2000 in the 2D seed
// state the separator is ~6 % of the particles (perf/README.md "IC(0) domains"). The domains
// depend on N and ic0_chunk only, never on the thread count, so every host backend and thread
// count gives bitwise the same preconditioner. With one domain and two columns on more than one
// thread, each column is swept by its own work item. Right for OpenMP/Serial hosts; on a GPU
// the few work items would leave the device idle, so the Simulation's "auto" stays block
// Jacobi on CUDA.
//
// PUBLIC API:
//   BlockIC0<Exec, DIM> M;
//   bool ok = M.factor(R);                 // R: a built ResistanceOperator<Exec, DIM>
//   M.apply(r, z, ncols);                  // z = M^-1 r, first ncols columns
//   M.shift(); M.lower_blocks(); M.set_chunk_rows(r); M.chunks() (the domains m);
//   M.separator_size(); M.set_team(on) (factor() as one host team on a multi-threaded host:
//   its loops are for_rows / scan_rows / count_rows, kernels/row_reduce.hpp)
//   M2.share_factor(M);                    // M2 = M's factor (views shared) with scratch of its
//                                          // own, so that M and M2 can sweep different columns
//                                          // on two host threads at once (kernels/host_tasks.hpp)
#include "kernels/resistance.hpp"
#include "kernels/instantiate.hpp"

namespace lfdem {

template <class Exec, int DIM>
class BlockIC0 {
 public:
  using Mem = typename Exec::memory_space;
  static constexpr int ND = DimTraits<DIM>::ndof;
  using BlockView = typename ResistanceOperator<Exec, DIM>::BlockView;

  bool factor(const ResistanceOperator<Exec, DIM>& R);
  void apply(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const;
  // the same, also returning rz[c] = r(:,c) . z(:,c) (CG's r.z, summed in the sweep's order)
  void apply_dot(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols, double rz[2]) const;

  void share_factor(const BlockIC0& f);

  double shift() const { return shift_; }
  void set_local_pivots(bool on) { local_pivots_ = on; }
  int local_pivots() const { return local_fixed_; }
  int lower_blocks() const { return nnz_; }
  int n() const { return n_; }
  void set_chunk_rows(int r) { chunk_rows_ = r > 0 ? r : 1; }
  // factor() on a host of several threads as one host team (default), or as Kokkos regions;
  // the same factor either way
  void set_team(bool on) { team_ = on; }
  int chunk_rows() const { return chunk_rows_; }
  int chunks() const { return n_ > 0 ? m_ : 0; }
  int separator_size() const { return nsep_; }
  static constexpr int kMaxDomains = 64;
  static int domains_for(int n, int chunk_rows);  // m for n particles (see above)

  // the factor (valid after factor())
  IView1D<Mem> lo_offsets;  // n+1
  IView1D<Mem> lo_col;      // column particle of each lower block (ascending per row)
  IView1D<Mem> lo_pair;     // the pair it came from
  BlockView W, Dinv;
  IView1D<Mem> sep;       // 1 for a separator particle (with several domains)
  IView1D<Mem> sep_list;  // the separator particles, ascending (first separator_size())

  // (public: nvcc forbids extended lambdas in private member functions)
  void reserve(const ResistanceOperator<Exec, DIM>& R);
  bool build_pattern(const ResistanceOperator<Exec, DIM>& R, int& nsep, int& nnz);
  bool numeric(const ResistanceOperator<Exec, DIM>& R, double alpha, int nnz, int nsep, int& fixed);
  // one factorisation at shift alpha on the pattern of the last factor() (tests)
  bool numeric(const ResistanceOperator<Exec, DIM>& R, double alpha) {
    int fixed = 0;
    const bool ok = numeric(R, alpha, nnz_, nsep_, fixed);
    local_fixed_ = fixed;
    return ok;
  }
  // Private per-column scratch (columns apart, unlike MultiVec): with one work item per chunk
  // and column, the sweeps write here instead of into z, whose interleaved columns would put
  // both threads on the same cache lines (false sharing); z is filled row-parallel afterwards.
  using Scratch = Kokkos::View<double**, Kokkos::LayoutLeft, Mem>;
  template <class ZV>
  void sweeps(const MultiVec<Mem>& r, const ZV& z, int ncols, int ngroups) const;
  void sweeps_domains(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const;

 private:
  int n_ = 0, nnz_ = 0, chunk_rows_ = 1000, m_ = 1, nsep_ = 0;
  double shift_ = 0;
  bool local_pivots_ = true, team_ = true;
  int local_fixed_ = 0;  // pivots replaced in the last factorisation
  void size_sweep_scratch();
  Scratch t_;   // backward-sweep accumulator
  Scratch zs_;  // the sweeps' output when the two columns are swept by different work items
  Kokkos::View<double* [2], Mem> dots_;  // r.z per domain and column
  typename Kokkos::View<double* [2], Mem>::HostMirror dots_host_;  // kept: no allocation per CG iteration
};

// z = M^-1 r where M is R's preconditioner of choice: used by pcg_solve as "op".
template <class Exec, int DIM>
struct IC0PreconditionedOperator {
  using Mem = typename Exec::memory_space;
  const ResistanceOperator<Exec, DIM>& R;
  const BlockIC0<Exec, DIM>& M;
  void apply(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int ncols) const { R.apply(x, y, ncols); }
  void apply_dot(const MultiVec<Mem>& x, const MultiVec<Mem>& y, int ncols, double xy[2]) const {
    R.apply_dot(x, y, ncols, xy);
  }
  void precondition(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols) const {
    M.apply(r, z, ncols);
  }
  void precondition_dot(const MultiVec<Mem>& r, const MultiVec<Mem>& z, int ncols, double rz[2]) const {
    M.apply_dot(r, z, ncols, rz);
  }
};

#define LFDEM_IC0_SIGNATURES(X, E, D) X template class BlockIC0<E, D>;
LFDEM_INSTANTIATE(LFDEM_IC0_SIGNATURES, extern)

}  // namespace lfdem
