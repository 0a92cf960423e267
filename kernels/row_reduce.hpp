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
// On a thread inside run_host_tasks (kernels/host_tasks.hpp) both run inline: plain loops over
// the same chunks in order, i.e. Kokkos::Serial's arithmetic, without Kokkos dispatch.
// On a member of a host team (kernels/host_team.hpp) both run that member's share of the rows
// (chunks) and wait for the others; reduce_rows then adds every chunk's partial sums in chunk
// order on every member: Kokkos::Serial's arithmetic again, on any number of members.
// count_rows and scan_rows likewise (inline on a host-task thread; in a team each member's
// rows, the members' sums exchanged through the team's partials buffer, and a scan's second
// pass from the member's prefix, then the barrier), so that code made of these four loops can
// run inside run_host_team.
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

// On a host-task thread: the chunks of reduce_rows in order, each chunk's partial sums added to
// the results once (Kokkos Serial's arithmetic); on a host-team member the same sums from the
// members' chunks; returns false (nothing done) anywhere else.
namespace row_reduce_detail {
template <int CH, class F, class... S, std::size_t... I>
void inline_chunks(int n, const F& f, std::index_sequence<I...>, S&... s) {
  for (int r0 = 0; r0 < n; r0 += CH) {
    const int r1 = r0 + CH < n ? r0 + CH : n;
    double l[sizeof...(S)] = {};
    for (int r = r0; r < r1; ++r) f(r, l[I]...);
    ((s += l[I]), ...);
  }
}
// A team member's chunks into the shared partials, then every chunk's partials in order
template <int CH, class F, class... S, std::size_t... I>
void team_chunks(HostTeam& tm, int n, const F& f, std::index_sequence<I...>, S&... s) {
  constexpr int K = sizeof...(S);
  const int me = host_team_rank();
  const int items = (n + CH - 1) / CH;
  double* part = tm.partials(me, items * K);
  int cb, ce;
  tm.chunk_range(me, items, cb, ce);
  for (int it = cb; it < ce; ++it) {
    const int r0 = it * CH, r1 = r0 + CH < n ? r0 + CH : n;
    double l[K] = {};
    for (int r = r0; r < r1; ++r) f(r, l[I]...);
    ((part[it * K + I] = l[I]), ...);
  }
  tm.barrier(me);
  for (int it = 0; it < items; ++it) ((s += part[it * K + I]), ...);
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
template <class Exec, class F, class... S>
bool reduce_rows_inline(int n, const F& f, S&... s) {
  if constexpr (RowChunk<Exec>::host) {
    if (HostTeam* tm = current_host_team()) {
      row_reduce_detail::team_chunks<RowChunk<Exec>::rows>(*tm, n, f, std::index_sequence_for<S...>{}, s...);
      return true;
    }
    if (inline_dispatch()) {
      row_reduce_detail::inline_chunks<RowChunk<Exec>::rows>(n, f, std::index_sequence_for<S...>{}, s...);
      return true;
    }
  }
  return false;
}

template <class Exec, class F>
void reduce_rows(const char* label, int n, const F& f, double& s0) {
  constexpr int CH = RowChunk<Exec>::rows;
  const int items = (n + CH - 1) / CH;
  s0 = 0;
  if (reduce_rows_inline<Exec>(n, f, s0)) return;
  Kokkos::parallel_reduce(
      label, Kokkos::RangePolicy<Exec>(0, items),
      KOKKOS_LAMBDA(const int it, double& t0) {
        double l0 = 0;
        const int r0 = it * RowChunk<Exec>::rows;
        const int r1 = r0 + RowChunk<Exec>::rows < n ? r0 + RowChunk<Exec>::rows : n;
        for (int r = r0; r < r1; ++r) f(r, l0);
        t0 += l0;
      },
      s0);
}

template <class Exec, class F>
void reduce_rows(const char* label, int n, const F& f, double& s0, double& s1) {
  constexpr int CH = RowChunk<Exec>::rows;
  const int items = (n + CH - 1) / CH;
  s0 = s1 = 0;
  if (reduce_rows_inline<Exec>(n, f, s0, s1)) return;
  Kokkos::parallel_reduce(
      label, Kokkos::RangePolicy<Exec>(0, items),
      KOKKOS_LAMBDA(const int it, double& t0, double& t1) {
        double l0 = 0, l1 = 0;
        const int r0 = it * RowChunk<Exec>::rows;
        const int r1 = r0 + RowChunk<Exec>::rows < n ? r0 + RowChunk<Exec>::rows : n;
        for (int r = r0; r < r1; ++r) f(r, l0, l1);
        t0 += l0;
        t1 += l1;
      },
      s0, s1);
}

template <class Exec, class F>
void reduce_rows(const char* label, int n, const F& f, double& s0, double& s1, double& s2, double& s3) {
  constexpr int CH = RowChunk<Exec>::rows;
  const int items = (n + CH - 1) / CH;
  s0 = s1 = s2 = s3 = 0;
  if (reduce_rows_inline<Exec>(n, f, s0, s1, s2, s3)) return;
  Kokkos::parallel_reduce(
      label, Kokkos::RangePolicy<Exec>(0, items),
      KOKKOS_LAMBDA(const int it, double& t0, double& t1, double& t2, double& t3) {
        double l0 = 0, l1 = 0, l2 = 0, l3 = 0;
        const int r0 = it * RowChunk<Exec>::rows;
        const int r1 = r0 + RowChunk<Exec>::rows < n ? r0 + RowChunk<Exec>::rows : n;
        for (int r = r0; r < r1; ++r) f(r, l0, l1, l2, l3);
        t0 += l0;
        t1 += l1;
        t2 += l2;
        t3 += l3;
      },
      s0, s1, s2, s3);
}

// opens_host_team<Exec>(on): whether code made of these loops should run here as one host team
// of Exec's threads (run_host_team): asked for (on), a host space of several threads, and not
// already on a team member or a host-task thread (there the loops run as they are). The one
// rule of pcg_solve_team, BlockIC0::factor and ResistanceOperator::build.
template <class Exec>
bool opens_host_team(bool on) {
  if constexpr (RowChunk<Exec>::host)
    return on && Exec().concurrency() > 1 && current_host_team() == nullptr && !inline_dispatch();
  (void)on;
  return false;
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
