#pragma once
// Sums over rows with the partial sums kept in registers on host backends.
//
// Kokkos hands a reduction functor its thread's partial sum by reference, so with one row per
// work item the compiler stores it to the reduction buffer and reloads it after every row: a
// store-to-load chain per row that cost 20-30 % of the operator apply (perf annotate of the
// 2D N = 128000 apply). Host backends therefore give each work item a chunk of rows and add the
// chunk's sums once; GPUs keep one row per work item (coalesced loads). Chunks depend on the row
// count only, so a chunk's partial sum is the same on every host backend and thread count
// (only the order in which Kokkos joins the chunks varies).
//
//   reduce_rows<Exec>(label, n, f, s0)               f(int row, double& a0)
//   reduce_rows<Exec>(label, n, f, s0, s1)           f(int row, double& a0, double& a1)
//   reduce_rows<Exec>(label, n, f, s0, s1, s2, s3)   f(int row, double& a0, ..., double& a3)
// f adds its row's contributions to the a's (a KOKKOS_LAMBDA or functor, not a generic lambda).
//   for_rows<Exec>(label, n, f)                      f(int row), a parallel_for over rows
//   count_rows<Exec>(label, n, f, c0 [, c1, c2])     int sums, f(int row, int& a0, ...): a
//                                                    parallel_reduce (integers: any order
//                                                    gives the same sums)
//   scan_rows<Exec>(label, n, f, total)              f(int row, int& upd, bool final), Kokkos
//                                                    parallel_scan's contract (exclusive prefix
//                                                    in upd on the final pass); total = the sum
//   fold_rows<Exec>(label, n, f, fold_max(m), fold_min(g), fold_sum(c), ...)
//                                                    f(int row, double& a0, double& a1, ...):
//                                                    maxima, minima and sums (one to five) of
//                                                    doubles over rows, each a starting at its
//                                                    operation's identity (Kokkos'
//                                                    reduction_identity: -DBL_MAX for a max,
//                                                    +DBL_MAX for a min, 0 for a sum): the
//                                                    results of Kokkos' Max/Min/Sum reducers.
//                                                    Maxima and minima are exact, so the same on
//                                                    every backend and thread count; so are
//                                                    counts kept in doubles (f adds 1). Chunked
//                                                    like reduce_rows: with one pair per Kokkos
//                                                    work item and five reducer references, the
//                                                    per-item store and reload of each value
//                                                    made lfdem::contact_stats as slow on two
//                                                    threads as on one (N = 500: 12.4 against
//                                                    11.3 us per call).
// On a thread inside run_host_tasks (kernels/host_tasks.hpp) for_rows and reduce_rows run
// inline: plain loops over the same chunks in order, i.e. Kokkos::Serial's arithmetic, without
// Kokkos dispatch. On a member of a host team (kernels/host_team.hpp) both run that member's
// share of the rows (chunks) and wait for the others; reduce_rows then adds every chunk's
// partial sums in chunk order on every member: Kokkos::Serial's arithmetic again, on any
// number of members.
// count_rows and scan_rows likewise (inline on a host-task thread; in a team each member's
// rows, the members' sums exchanged through the team's partials buffer, and a scan's second
// pass from the member's prefix, then the barrier), so that code made of these four loops can
// run inside run_host_team. fold_rows likewise: inline in chunk order, or in a team each
// member's chunks, then every member joins all chunks' values in chunk order.
#include <Kokkos_Core.hpp>

#include <utility>

#include "kernels/host_tasks.hpp"
#include "kernels/host_team.hpp"

namespace lfdem {

template <class Exec>
struct RowChunk {
  static constexpr bool host = Kokkos::SpaceAccessibility<Exec, Kokkos::HostSpace>::accessible;
  static constexpr int rows = host ? 64 : 1;
};

// for_rows<Exec>(label, n, f): f(row) for every row; inline on a host-task thread
template <class Exec, class F>
void for_rows(const char* label, int n, const F& f) {
  if constexpr (RowChunk<Exec>::host) {
    if (HostTeam* tm = current_host_team()) {
      const int me = host_team_rank();
      int b, e;
      tm->row_range(me, n, b, e);
      for (int r = b; r < e; ++r) f(r);
      tm->barrier(me);
      return;
    }
    if (inline_dispatch()) {
      for (int r = 0; r < n; ++r) f(r);
      return;
    }
  }
  Kokkos::parallel_for(label, Kokkos::RangePolicy<Exec>(0, n), f);
}

// fold_rows (see the top of this file): the operations, and a reference to each result
namespace fold_ops {
struct Max {
  static KOKKOS_INLINE_FUNCTION double identity() { return Kokkos::reduction_identity<double>::max(); }
  static KOKKOS_INLINE_FUNCTION void join(double& a, double b) {
    if (b > a) a = b;
  }
  static Kokkos::Max<double> reducer(double& r) { return Kokkos::Max<double>(r); }
};
struct Min {
  static KOKKOS_INLINE_FUNCTION double identity() { return Kokkos::reduction_identity<double>::min(); }
  static KOKKOS_INLINE_FUNCTION void join(double& a, double b) {
    if (b < a) a = b;
  }
  static Kokkos::Min<double> reducer(double& r) { return Kokkos::Min<double>(r); }
};
struct Sum {
  static KOKKOS_INLINE_FUNCTION double identity() { return 0.0; }
  static KOKKOS_INLINE_FUNCTION void join(double& a, double b) { a += b; }
  static Kokkos::Sum<double> reducer(double& r) { return Kokkos::Sum<double>(r); }
};
}  // namespace fold_ops
template <class Op>
struct FoldRef {
  double& r;
};
inline FoldRef<fold_ops::Max> fold_max(double& r) { return {r}; }
inline FoldRef<fold_ops::Min> fold_min(double& r) { return {r}; }
inline FoldRef<fold_ops::Sum> fold_sum(double& r) { return {r}; }

// The chunks of reduce_rows and fold_rows: a Kokkos work item's (FoldChunk), all in order on a
// host-task thread (Kokkos::Serial's arithmetic), or a team member's share and then all in
// order on every member.
namespace row_reduce_detail {
// One chunk of CH rows folded from the identities, then joined into t (a Kokkos work item)
template <class>
using FoldValue = double;
template <int CH, class F, class... Op>
struct FoldChunk {
  F f;
  int n;
  // not a template: Kokkos deduces a single result's type from this signature
  KOKKOS_INLINE_FUNCTION void operator()(const int it, FoldValue<Op>&... t) const {
    run(it, std::index_sequence_for<Op...>{}, t...);
  }
  template <std::size_t... I>
  KOKKOS_INLINE_FUNCTION void run(const int it, std::index_sequence<I...>, FoldValue<Op>&... t) const {
    double l[sizeof...(Op)] = {Op::identity()...};
    const int r0 = it * CH, r1 = r0 + CH < n ? r0 + CH : n;
    for (int r = r0; r < r1; ++r) f(r, l[I]...);
    (Op::join(t, l[I]), ...);
  }
};
// Every chunk folded in order (a host-task thread: Kokkos::Serial's order)
template <int CH, class F, class... Op, std::size_t... I>
void fold_inline(int n, const F& f, std::index_sequence<I...>, FoldRef<Op>... r) {
  for (int r0 = 0; r0 < n; r0 += CH) {
    const int r1 = r0 + CH < n ? r0 + CH : n;
    double l[sizeof...(Op)] = {Op::identity()...};
    for (int q = r0; q < r1; ++q) f(q, l[I]...);
    (Op::join(r.r, l[I]), ...);
  }
}
// A team member's chunks into the shared partials; then every member folds all chunks in order
template <int CH, class F, class... Op, std::size_t... I>
void fold_team(HostTeam& tm, int n, const F& f, std::index_sequence<I...>, FoldRef<Op>... r) {
  constexpr int K = sizeof...(Op);
  const int me = host_team_rank();
  const int items = (n + CH - 1) / CH;
  double* part = tm.partials(me, items * K);
  int cb, ce;
  tm.chunk_range(me, items, cb, ce);
  for (int it = cb; it < ce; ++it) {
    const int r0 = it * CH, r1 = r0 + CH < n ? r0 + CH : n;
    double l[K] = {Op::identity()...};
    for (int q = r0; q < r1; ++q) f(q, l[I]...);
    ((part[it * K + I] = l[I]), ...);
  }
  tm.barrier(me);
  for (int it = 0; it < items; ++it) (Op::join(r.r, part[it * K + I]), ...);
}
// A team member's rows' integer sums, exchanged: every member gets the same totals
template <class F, class... S, std::size_t... I>
void team_counts(HostTeam& tm, int n, const F& f, std::index_sequence<I...>, S&... s) {
  constexpr int K = sizeof...(S);
  const int me = host_team_rank(), nt = tm.size();
  int b, e;
  tm.row_range(me, n, b, e);
  int l[K] = {};
  for (int r = b; r < e; ++r) f(r, l[I]...);
  double* part = tm.partials(me, nt * K);  // small integers: exact in doubles
  ((part[me * K + I] = l[I]), ...);
  tm.barrier(me);
  for (int m = 0; m < nt; ++m) ((s += (int)part[m * K + I]), ...);
}
}  // namespace row_reduce_detail
// The chunks in a team or inline on a host-task thread; false (nothing done) anywhere else
template <class Exec, class F, class... Op>
bool fold_on_host(int n, const F& f, FoldRef<Op>... r) {
  if constexpr (RowChunk<Exec>::host) {
    if (HostTeam* tm = current_host_team()) {
      row_reduce_detail::fold_team<RowChunk<Exec>::rows>(*tm, n, f, std::index_sequence_for<Op...>{}, r...);
      return true;
    }
    if (inline_dispatch()) {
      row_reduce_detail::fold_inline<RowChunk<Exec>::rows>(n, f, std::index_sequence_for<Op...>{}, r...);
      return true;
    }
  }
  return false;
}

// reduce_rows<Exec>(label, n, f, s0 [, s1 [, s2, s3]]): see the top of this file
template <class Exec, class F, class... S>
void reduce_rows(const char* label, int n, const F& f, S&... s) {
  static_assert(sizeof...(S) == 1 || sizeof...(S) == 2 || sizeof...(S) == 4, "reduce_rows: 1, 2 or 4 sums");
  constexpr int CH = RowChunk<Exec>::rows;
  ((s = 0), ...);
  if (fold_on_host<Exec>(n, f, FoldRef<fold_ops::Sum>{s}...)) return;
  const int items = (n + CH - 1) / CH;
  Kokkos::parallel_reduce(label, Kokkos::RangePolicy<Exec>(0, items),
                          row_reduce_detail::FoldChunk<CH, F, decltype((void)s, fold_ops::Sum())...>{f, n},
                          Kokkos::Sum<double>(s)...);
}

// opens_host_team<Exec>(on): whether code made of these loops should run here as one host team
// of Exec's threads (run_host_team): asked for (on), a host space of several threads, and not
// already on a team member or a host-task thread (there the loops run as they are). The one
// rule of pcg_solve_team, BlockIC0::factor and ResistanceOperator::build.
// may_open_host_team<Exec>(on): the same without "several threads": where code made of these
// loops may run as a team of Exec's threads, one included (run_host_team(1, f): the loops
// inline in chunk order, View copies untracked; SimImpl::in_team)
template <class Exec>
bool may_open_host_team(bool on) {
  if constexpr (RowChunk<Exec>::host) return on && current_host_team() == nullptr && !inline_dispatch();
  (void)on;
  return false;
}
template <class Exec>
bool opens_host_team(bool on) {
  return may_open_host_team<Exec>(on) && Exec().concurrency() > 1;
}

// fold_rows<Exec>(label, n, f, fold_max(m), ...): see the top of this file
template <class Exec, class F, class... Op>
void fold_rows(const char* label, int n, const F& f, FoldRef<Op>... r) {
  static_assert(sizeof...(Op) >= 1 && sizeof...(Op) <= 5, "fold_rows: one to five results");
  constexpr int CH = RowChunk<Exec>::rows;
  ((r.r = Op::identity()), ...);
  if (fold_on_host<Exec>(n, f, r...)) return;
  const int items = (n + CH - 1) / CH;
  Kokkos::parallel_reduce(label, Kokkos::RangePolicy<Exec>(0, items),
                          row_reduce_detail::FoldChunk<CH, F, Op...>{f, n}, Op::reducer(r.r)...);
}

// count_rows<Exec>(label, n, f, c...): integer sums over rows (see the top of this file)
template <class Exec, class F, class... S>
void count_rows(const char* label, int n, const F& f, S&... s) {
  static_assert(sizeof...(S) >= 1 && sizeof...(S) <= 3, "count_rows: one to three sums");
  ((s = 0), ...);
  if constexpr (RowChunk<Exec>::host) {
    if (HostTeam* tm = current_host_team()) {
      row_reduce_detail::team_counts(*tm, n, f, std::index_sequence_for<S...>{}, s...);
      return;
    }
    if (inline_dispatch()) {
      for (int r = 0; r < n; ++r) f(r, s...);
      return;
    }
  }
  Kokkos::parallel_reduce(label, Kokkos::RangePolicy<Exec>(0, n), f, s...);
}

// scan_rows<Exec>(label, n, f, total): an exclusive scan over rows (see the top of this file)
template <class Exec, class F>
void scan_rows(const char* label, int n, const F& f, int& total) {
  total = 0;
  if constexpr (RowChunk<Exec>::host) {
    if (HostTeam* tm = current_host_team()) {
      const int me = host_team_rank(), nt = tm->size();
      int b, e;
      tm->row_range(me, n, b, e);
      int local = 0;
      for (int r = b; r < e; ++r) f(r, local, false);
      double* part = tm->partials(me, nt);
      part[me] = local;
      tm->barrier(me);
      int upd = 0;
      for (int m = 0; m < nt; ++m) {
        if (m == me) upd = total;
        total += (int)part[m];
      }
      for (int r = b; r < e; ++r) f(r, upd, true);
      tm->barrier(me);  // the final pass's writes, seen by every member's next loop
      return;
    }
    if (inline_dispatch()) {
      for (int r = 0; r < n; ++r) f(r, total, true);
      return;
    }
  }
  Kokkos::parallel_scan(label, Kokkos::RangePolicy<Exec>(0, n), f, total);
}

}  // namespace lfdem
