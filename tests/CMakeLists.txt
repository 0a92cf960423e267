find_package(Catch2 3 REQUIRED)
include(Catch)
file(GLOB LFDEM_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${LFDEM_TEST_GLOB})
add_executable(lfdem_tests test_main.cpp ${LFDEM_TEST_SOURCES})
target_link_libraries(lfdem_tests PRIVATE lfdem_app Catch2::Catch2)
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

# ---------------------------------------------------------------------------------------------
# Backend configurations (as Cabana_add_tests does): every test is written once; ctest runs the
# engine tests once per backend configuration of this build and the others once.
#   serial                      Kokkos::Serial (SimParams::backend "serial"; the OpenMP pool on 1 thread)
#   openmp1 openmp2 openmp4     the default execution space where it is OpenMP, on 1, 2, 4 threads
#   cuda (hip, sycl)            the default execution space where it is a device (2 host threads)
# Which tests run where, by Catch2 tag:
#   [per_backend]   a BACKEND_TEST_CASE (tests/test_backend.hpp), written against the backend under
#                   test: kernels and Simulation runs. In every configuration.
#   [heavy]         a [per_backend] test too slow for four configurations within CI's budget (the
#                   [stiff] parameter sweeps; measured times in tests/test_stiff_cases.cpp): only
#                   in HEAVY_IN, serial and the ONCE configuration. The other thread counts run
#                   the same kernels in the light tests.
#   anything else   once, in the ONCE configuration (openmp2, or the device one), labelled `once`
#                   as well: what does not depend on the backend (I/O, scenes, CLI, analysis,
#                   sweeps, faults, host-only geometry and coefficients, the Kokkos Tools
#                   library) and the [backend] tests, which compare Kokkos::Serial with the
#                   default space inside one test. The add_test tests further down (Slurm, CLI
#                   stdout, plots, viz, docs) run once too (label `once`).
# A ctest name starts with its configuration ("openmp4: ..."), which is also a label, beside
# `per_backend` or `once`: ctest -L serial, ctest -L openmp4, ctest -L once.
# The test gets its configuration in LFDEM_TEST_BACKEND, and OMP_NUM_THREADS = KOKKOS_NUM_THREADS
# = the thread count (environment variables that Kokkos 3.4 to 5 honour); the test "the backend
# under test runs with the requested thread count" checks Kokkos' concurrency against it.
# The properties are set by an include file per configuration (tests/backend_properties.cmake.in):
# catch_discover_tests' PROPERTIES flattens lists (of several ENVIRONMENT entries only the first
# would arrive, the others would become property names). EXTRA_ARGS --name CONFIG (Catch2's name
# of the run, shown in its reports) keeps the configurations' discovery files apart:
# catch_discover_tests names them by a hash of TEST_SPEC and EXTRA_ARGS.
function(lfdem_add_backend_tests TARGET)
  cmake_parse_arguments(A "" "ONCE" "CONFIGS;HEAVY_IN" ${ARGN})
  foreach(c IN LISTS A_CONFIGS)
    set(threads 2)
    if(c STREQUAL "serial")
      set(threads 1)
    elseif(c MATCHES "^openmp([0-9]+)$")
      set(threads ${CMAKE_MATCH_1})
    endif()
    # hidden tests ([.long]) only when named; [heavy] only where HEAVY_IN says
    set(spec_per_backend "[per_backend]~[.]")
    if(NOT c IN_LIST A_HEAVY_IN)
      set(spec_per_backend "[per_backend]~[heavy]~[.]")
    endif()
    set(spec_once "~[per_backend]")
    set(env "LFDEM_TEST_BACKEND=${c};OMP_NUM_THREADS=${threads};KOKKOS_NUM_THREADS=${threads};OMP_PROC_BIND=false")
    set(kinds per_backend)
    if(c STREQUAL A_ONCE)
      list(APPEND kinds once)
    endif()
    foreach(kind IN LISTS kinds)
      set(PREFIX "${c}: ")
      set(LIST_VAR ${TARGET}_${c}_${kind})
      set(ENV "${env}")
      set(LABELS "${c};${kind}")
      catch_discover_tests(${TARGET} TEST_SPEC "${spec_${kind}}" EXTRA_ARGS --name "${c}" TEST_PREFIX "${PREFIX}"
        TEST_LIST ${LIST_VAR} DISCOVERY_MODE PRE_TEST)
      set(props "${CMAKE_CURRENT_BINARY_DIR}/${LIST_VAR}_properties.cmake")
      configure_file(${CMAKE_CURRENT_SOURCE_DIR}/backend_properties.cmake.in "${props}" @ONLY)
      set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${props}")
    endforeach()
  endforeach()
endfunction()

# This build's configurations: serial where Kokkos has Serial; openmp1, 2, 4 where the default
# space is OpenMP, else the device (Kokkos' default: a device backend before OpenMP).
set(LFDEM_TEST_CONFIGS)
if("SERIAL" IN_LIST Kokkos_DEVICES)
  list(APPEND LFDEM_TEST_CONFIGS serial)
endif()
set(LFDEM_TEST_ONCE "")
foreach(dev CUDA HIP SYCL)
  if(NOT LFDEM_TEST_ONCE AND dev IN_LIST Kokkos_DEVICES)
    string(TOLOWER ${dev} LFDEM_TEST_ONCE)
  endif()
endforeach()
if(LFDEM_TEST_ONCE)
  list(APPEND LFDEM_TEST_CONFIGS ${LFDEM_TEST_ONCE})
elseif("OPENMP" IN_LIST Kokkos_DEVICES)
  list(APPEND LFDEM_TEST_CONFIGS openmp1 openmp2 openmp4)
  set(LFDEM_TEST_ONCE openmp2)
else()
  set(LFDEM_TEST_ONCE serial)
endif()
lfdem_add_backend_tests(lfdem_tests CONFIGS ${LFDEM_TEST_CONFIGS} ONCE ${LFDEM_TEST_ONCE}
                        HEAVY_IN serial ${LFDEM_TEST_ONCE})

# End to end on a real single-node Slurm cluster on localhost (scripts/slurm-local.sh): a 4-point
# `lfdem sweep --slurm --submit` must equal the same sweep run locally. Skipped (77) only where
# slurm-wlm is not installed; scripts/setup.sh installs it.
if(TARGET lfdem)
  add_test(NAME sweep_slurm
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/sweep_slurm.sh $<TARGET_FILE:lfdem> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/sweep_slurm)
  set_tests_properties(sweep_slurm PROPERTIES LABELS "slurm;once" SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
endif()

# The binary as users run it (env -i: no OMP_* / KOKKOS_* variables): stdout holds only the
# machine-readable output (JSON of `rigidity --json`, TOML of `scene --print`, nothing from
# `convert`), on a shared rigidity case and on a case of our own (tests/data).
if(TARGET lfdem)
  add_test(NAME cli_clean_stdout
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/clean_stdout.sh $<TARGET_FILE:lfdem>
            ${CMAKE_CURRENT_BINARY_DIR}/clean_stdout_scratch
            ${LFDEM_SHARED_DIR}/cases/rigidity/packLE200_a.txt
            ${CMAKE_CURRENT_SOURCE_DIR}/data/rigidity/square_braced_box.txt)
  set_tests_properties(cli_clean_stdout PROPERTIES LABELS once)
endif()

# The plotting scripts (analysis/plot_*.py) on synthetic trajectories, ANALYSIS.h5 files and a
# synthetic sweep folder (sweep.h5 in collect's layout), with Debian's /usr/bin/python3
# (matplotlib, numpy, h5py from scripts/setup.sh). Skipped (77) where those modules are missing.
if(TARGET lfdem)
  add_test(NAME plot_selftest
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/analysis/plot_selftest.py --lfdem $<TARGET_FILE:lfdem>)
  set_tests_properties(plot_selftest PROPERTIES LABELS "plots;once" SKIP_RETURN_CODE 77 TIMEOUT 900
                       ENVIRONMENT "OMP_NUM_THREADS=1;MPLBACKEND=Agg")
endif()

# Viewing trajectories in other tools (tests/viz/): tiny 2D and 3D runs (fixture), then
# MDAnalysis reads them, ParaView (pvbatch under xvfb-run) opens the XDMF files and renders a
# frame to PNG, analysis/plot_movie.py writes an MP4 and a GIF. A missing tool (installed by
# scripts/setup.sh) is a failure naming the Debian package.
if(TARGET lfdem)
  set(LFDEM_VIZ_DIR ${CMAKE_CURRENT_BINARY_DIR}/viz)
  add_test(NAME viz_runs
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viz/make_runs.sh $<TARGET_FILE:lfdem> ${PROJECT_SOURCE_DIR} ${LFDEM_VIZ_DIR})
  set_tests_properties(viz_runs PROPERTIES FIXTURES_SETUP viz_runs LABELS "viz;once" TIMEOUT 300)
  add_test(NAME viz_mdanalysis
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/viz/check_mdanalysis.py ${LFDEM_VIZ_DIR})
  add_test(NAME viz_paraview
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viz/run_paraview.sh ${LFDEM_VIZ_DIR})
  add_test(NAME viz_movie
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viz/check_movie.sh ${PROJECT_SOURCE_DIR} ${LFDEM_VIZ_DIR})
  set_tests_properties(viz_mdanalysis viz_paraview viz_movie PROPERTIES
    FIXTURES_REQUIRED viz_runs LABELS "viz;once" TIMEOUT 300)
endif()

# Docs check: every ```sh block of README.md and docs/ runs as written (shortened only by the
# substitutions listed in tests/docs_check.py), every other command line is checked against its
# command's --help.
if(TARGET lfdem)
  add_test(NAME docs_check
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_check.py --lfdem $<TARGET_FILE:lfdem>
            --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs_check PROPERTIES LABELS "docs;once" TIMEOUT 900)
endif()
