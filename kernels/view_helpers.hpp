#pragma once
// View helpers (as ArborX's kokkos_ext): copies of a view without zero-filling first.
//   clone(v, label)              a new view of v's extents (uninitialised), then deep_copy(v)
//   copy_into(dst, v, label)     dst = a copy of v, reallocating dst (uninitialised) only when
//                                its extents differ: persistent buffers copied into every step
#include <Kokkos_Core.hpp>

#include <string>

namespace lfdem {

template <class View>
View clone(const View& v, const char* label) {
  View c(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), v.layout());
  Kokkos::deep_copy(c, v);
  return c;
}

template <class View>
void copy_into(View& dst, const View& v, const char* label) {
  bool same = true;
  for (unsigned r = 0; r < View::rank && same; ++r) same = dst.extent(r) == v.extent(r);
  if (!same) dst = View(Kokkos::view_alloc(Kokkos::WithoutInitializing, std::string(label)), v.layout());
  Kokkos::deep_copy(dst, v);
}

}  // namespace lfdem
