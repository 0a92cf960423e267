# Benchmarks: each perf/bench_*.cpp is one executable. They print tables and write CSV; see perf/README.md.
file(GLOB LFDEM_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${LFDEM_BENCH_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE lfdem_core)
endforeach()
