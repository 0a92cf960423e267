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
# The Kokkos Tools library of perf/ (tested by test_core_kptool.cpp) where perf/ is built.
if(LFDEM_BUILD_PERF)
  add_dependencies(lfdem_tests kp_copy_counter)
  # on its one source only: a target-wide definition would recompile every test file
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/test_core_kptool.cpp APPEND PROPERTY
    COMPILE_DEFINITIONS "LFDEM_KP_COPY_COUNTER=\"$<TARGET_FILE:kp_copy_counter>\"")
  target_link_libraries(lfdem_tests PRIVATE ${CMAKE_DL_LIBS})
endif()
catch_discover_tests(lfdem_tests
  PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;OMP_PROC_BIND=false;KOKKOS_NUM_THREADS=2"
  DISCOVERY_MODE PRE_TEST)
