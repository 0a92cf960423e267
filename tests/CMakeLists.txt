find_package(Catch2 3 REQUIRED)
include(Catch)
file(GLOB LFDEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${LFDEM_TEST_GLOB})
add_executable(lfdem_tests test_main.cpp ${LFDEM_TEST_SOURCES})
target_link_libraries(lfdem_tests PRIVATE lfdem_core Catch2::Catch2)
target_compile_definitions(lfdem_tests PRIVATE
  LFDEM_SHARED_DIR="${LFDEM_SHARED_DIR}" LFDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Tests that need the `lfdem` binary find it here.
if(TARGET lfdem)
  add_dependencies(lfdem_tests lfdem)
  target_compile_definitions(lfdem_tests PRIVATE LFDEM_BINARY="$<TARGET_FILE:lfdem>")
endif()
catch_discover_tests(lfdem_tests
  PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;OMP_PROC_BIND=false;KOKKOS_NUM_THREADS=2"
  DISCOVERY_MODE PRE_TEST)
# The binary as users run it (env -i: no OMP_* / KOKKOS_* variables): stdout holds only the
# machine-readable output (JSON of `rigidity --json`, TOML of `scene --print`, nothing from
# `convert`), on a shared rigidity case and on a case of our own (tests/data).
if(TARGET lfdem)
  add_test(NAME cli_clean_stdout
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/clean_stdout.sh $<TARGET_FILE:lfdem>
            ${CMAKE_CURRENT_BINARY_DIR}/clean_stdout_scratch
            ${LFDEM_SHARED_DIR}/cases/rigidity/packLE200_a.txt
            ${CMAKE_CURRENT_SOURCE_DIR}/data/rigidity/square_braced_box.txt)
endif()
