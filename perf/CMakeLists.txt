# Benchmarks: each perf/bench_*.cpp is one executable. They print tables and write CSV; see perf/README.md.
file(GLOB LFDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${LFDEM_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lfdem_core lfdem_analysis)
endforeach()
# Kokkos Tools library counting deep-copy bytes between memory spaces per profiling region
# (plain C++, no Kokkos link; loaded with KOKKOS_PROFILE_LIBRARY / KOKKOS_TOOLS_LIBS).
add_library(kp_copy_counter MODULE ${CMAKE_CURRENT_SOURCE_DIR}/tools/kp_copy_counter.cpp)
# Kokkos Tools library timing every parallel region by label (regions per step, thread scaling)
add_library(kp_kernel_timer MODULE ${CMAKE_CURRENT_SOURCE_DIR}/tools/kp_kernel_timer.cpp)
