#pragma once
// Block incomplete Cholesky IC(0) of the resistance operator, as a CG preconditioner.
//
// Why: near jamming the block-Jacobi-preconditioned R_FU needs ~100-150 CG passes per step
// at cg_tol 1e-8 (kappa after block Jacobi ~150-200); an incomplete factorisation on the
// particle-block pattern of R cuts that by ~3x. The pattern is R's own: the
// per-particle diagonal blocks plus every active pair block (lubrication or dashpot); no
// fill-in. Particles are taken in index order.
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
// Execution policy: the factorisation and each column's triangular sweeps are sequential
// recurrences. For parallelism the rows are cut into chunks of chunk_rows() particles
// (default 16384, [solver].ic0_chunk; the Simulation's spatial order makes a chunk a band of
// z slabs) and the couplings between chunks are left out of the factor (block Jacobi over
// chunks, IC(0) inside). Measured on the 2D seed packing: 4096-particle chunks cost +33 % CG
// iterations at N = 32000 (8 chunks), 16384 a few percent (perf/README.md). Chunks are factored and swept as independent
// work items of Exec (with two columns and fewer chunks than threads, one item per chunk and
// column). The chunking depends on N only, never on the thread count, so every backend gives
// bitwise the same preconditioner. Right for OpenMP/Serial hosts; on a GPU the few work items
// would leave the device idle, so the Simulation's "auto" stays block Jacobi on CUDA.
//
// PUBLIC API:
//   BlockIC0<Exec, DIM> M;
//   bool ok = M.factor(R);                 // R: a built ResistanceOperator<Exec, DIM>
//   M.apply(r, z, ncols);                  // z = M^-1 r, first ncols columns
//   M.shift(); M.lower_blocks(); M.set_chunk_rows(r); M.chunks();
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

  double shift() const { return shift_; }
  int lower_blocks() const { return nnz_; }
  int n() const { return n_; }
  void set_chunk_rows(int r) { chunk_rows_ = r > 0 ? r : 1; }
  int chunk_rows() const { return chunk_rows_; }
  int chunks() const { return n_ > 0 ? (n_ + chunk_rows_ - 1) / chunk_rows_ : 0; }

  // the factor (valid after factor())
  IView1D<Mem> lo_offsets;  // n+1
  IView1D<Mem> lo_col;      // column particle of each lower block (ascending per row)
  IView1D<Mem> lo_pair;     // the pair it came from
  BlockView W, Dinv;

  // (public: nvcc forbids extended lambdas in private member functions)
  void build_pattern(const ResistanceOperator<Exec, DIM>& R);
  bool numeric(const ResistanceOperator<Exec, DIM>& R, double alpha);
  // Private per-column scratch (columns apart, unlike MultiVec): with one work item per chunk
  // and column, the sweeps write here instead of into z, whose interleaved columns would put
  // both threads on the same cache lines (false sharing); z is filled row-parallel afterwards.
  using Scratch = Kokkos::View<double**, Kokkos::LayoutLeft, Mem>;
  template <class ZV>
  void sweeps(const MultiVec<Mem>& r, const ZV& z, int ncols, int ngroups) const;

 private:
  int n_ = 0, nnz_ = 0, chunk_rows_ = 16384;
  double shift_ = 0;
  Scratch t_;   // backward-sweep accumulator
  Scratch zs_;  // the sweeps' output when the two columns are swept by different work items
  Kokkos::View<double* [2], Mem> dots_;  // r.z per chunk and column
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
