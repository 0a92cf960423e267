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
catch_discover_tests(lfdem_tests
  PROPERTIES ENVIRONMENT "OMP_NUM_THREADS=2;OMP_PROC_BIND=false;KOKKOS_NUM_THREADS=2"
  DISCOVERY_MODE PRE_TEST)

# End to end on a real single-node Slurm cluster on localhost (scripts/slurm-local.sh): a 4-point
# `lfdem sweep --slurm --submit` must equal the same sweep run locally. Skipped (77) only where
# slurm-wlm is not installed; scripts/setup.sh installs it.
if(TARGET lfdem)
  add_test(NAME sweep_slurm
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/sweep_slurm.sh $<TARGET_FILE:lfdem> ${PROJECT_SOURCE_DIR}
            ${CMAKE_CURRENT_BINARY_DIR}/sweep_slurm)
  set_tests_properties(sweep_slurm PROPERTIES LABELS slurm SKIP_RETURN_CODE 77 TIMEOUT 900 RUN_SERIAL TRUE)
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
endif()

# The plotting scripts (analysis/plot_*.py) on synthetic trajectories, ANALYSIS.h5 files and a
# synthetic sweep folder (sweep.h5 in collect's layout), with Debian's /usr/bin/python3
# (matplotlib, numpy, h5py from scripts/setup.sh). Skipped (77) where those modules are missing.
if(TARGET lfdem)
  add_test(NAME plot_selftest
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/analysis/plot_selftest.py --lfdem $<TARGET_FILE:lfdem>)
  set_tests_properties(plot_selftest PROPERTIES LABELS plots SKIP_RETURN_CODE 77 TIMEOUT 900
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
  set_tests_properties(viz_runs PROPERTIES FIXTURES_SETUP viz_runs LABELS viz TIMEOUT 300)
  add_test(NAME viz_mdanalysis
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/viz/check_mdanalysis.py ${LFDEM_VIZ_DIR})
  add_test(NAME viz_paraview
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viz/run_paraview.sh ${LFDEM_VIZ_DIR})
  add_test(NAME viz_movie
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/viz/check_movie.sh ${PROJECT_SOURCE_DIR} ${LFDEM_VIZ_DIR})
  set_tests_properties(viz_mdanalysis viz_paraview viz_movie PROPERTIES
    FIXTURES_REQUIRED viz_runs LABELS viz TIMEOUT 300)
endif()

# Docs check: every ```sh block of README.md and docs/ runs as written (shortened only by the
# substitutions listed in tests/docs_check.py), every other command line is checked against its
# command's --help.
if(TARGET lfdem)
  add_test(NAME docs_check
    COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/docs_check.py --lfdem $<TARGET_FILE:lfdem>
            --source ${PROJECT_SOURCE_DIR})
  set_tests_properties(docs_check PROPERTIES LABELS docs TIMEOUT 900)
endif()
