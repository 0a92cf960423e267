cmake_minimum_required(VERSION 3.16)
project(lfdem-kokkos VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(LFDEM_BUILD_TESTS "Build the Catch2 test suite" ON)
# shared/ (paper, spec, rigidity cases, LF_DEM reference) sits beside the checkout.
set(LFDEM_SHARED_DIR "${PROJECT_SOURCE_DIR}/../shared" CACHE PATH "Location of the shared/ folder")
option(LFDEM_BUILD_PERF "Build the perf/ benchmarks" ON)
# During parallel development a build directory can restrict which test files it compiles.
set(LFDEM_TEST_GLOB "test_*.cpp" CACHE STRING "Glob (in tests/) of the test sources to build")

# Dependencies: any Kokkos >= 3.4 (3.4 from scripts/setup.sh, or a site 4.x/5.x via Kokkos_ROOT).
find_package(Kokkos 3.4 REQUIRED CONFIG)
find_package(KokkosKernels REQUIRED CONFIG)
find_package(HDF5 REQUIRED COMPONENTS C)
find_package(tomlplusplus 3 QUIET CONFIG)
if(NOT tomlplusplus_FOUND)
  find_path(TOMLPP_INCLUDE_DIR toml++/toml.h REQUIRED)
  add_library(tomlplusplus_hdr INTERFACE)
  target_include_directories(tomlplusplus_hdr INTERFACE ${TOMLPP_INCLUDE_DIR})
  add_library(tomlplusplus::tomlplusplus ALIAS tomlplusplus_hdr)
endif()

message(STATUS "lfdem: Kokkos ${Kokkos_VERSION}, devices: ${Kokkos_DEVICES}")

# kernels/: Kokkos kernels. Mostly templates on <ExecSpace, DIM>; the .cpp files hold
# explicit instantiations so device code is compiled once.
file(GLOB LFDEM_KERNEL_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/kernels/*.cpp
     ${PROJECT_SOURCE_DIR}/kernels/terms/*.cpp)
add_library(lfdem_kernels STATIC ${LFDEM_KERNEL_SOURCES})
target_include_directories(lfdem_kernels PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(lfdem_kernels PUBLIC Kokkos::kokkos Kokkos::kokkoskernels)

# src/io/: the Kokkos-free I/O layer (one HDF5 layer, the trajectory writer and the one
# trajectory reader, the observables registry, XDMF, file guards), used by the engine, the
# analyses and the converter. Depends on src/core/ headers and HDF5 only.
file(GLOB LFDEM_IO_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/io/*.cpp)
add_library(lfdem_io STATIC ${LFDEM_IO_SOURCES})
target_include_directories(lfdem_io PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(lfdem_io PUBLIC ${HDF5_C_LIBRARIES})

# analysis/: host-side graph and statistics analyses.
file(GLOB LFDEM_ANALYSIS_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/analysis/*.cpp)
list(REMOVE_ITEM LFDEM_ANALYSIS_SOURCES ${PROJECT_SOURCE_DIR}/analysis/version.cpp)
add_library(lfdem_analysis STATIC ${LFDEM_ANALYSIS_SOURCES} ${PROJECT_SOURCE_DIR}/analysis/version.cpp)
target_include_directories(lfdem_analysis PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(lfdem_analysis PUBLIC lfdem_io)

# src/: host side (scenes, state, driver, I/O, the run/convert commands); src/app/: the
# commands that also use the analyses (sweep, sweep collect) and main.cpp, the `lfdem` program.
# Layers: src/core/ (headers) <- lfdem_io (src/io/) and lfdem_kernels <- lfdem_core (src/);
# lfdem_io <- lfdem_analysis (analysis/); both <- lfdem_app (src/app/) <- lfdem. lfdem_core does
# not link the analyses, and the analyses link neither Kokkos nor the engine.
file(GLOB LFDEM_CORE_SOURCES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/src/*.cpp ${PROJECT_SOURCE_DIR}/src/sim/*.cpp)
list(REMOVE_ITEM LFDEM_CORE_SOURCES ${PROJECT_SOURCE_DIR}/src/version.cpp)
list(REMOVE_DUPLICATES LFDEM_CORE_SOURCES)
# Host-only sources (no kernels). toml++ does not compile as CUDA, so with nvcc_wrapper these
# are compiled by its host compiler (`--host-only`).
set(LFDEM_HOST_ONLY_SOURCES ${PROJECT_SOURCE_DIR}/src/scene.cpp ${PROJECT_SOURCE_DIR}/src/app/sweep.cpp
    ${PROJECT_SOURCE_DIR}/src/app/sweep_collect.cpp)
if("CUDA" IN_LIST Kokkos_DEVICES AND CMAKE_CXX_COMPILER MATCHES "nvcc_wrapper")
  set_source_files_properties(${LFDEM_HOST_ONLY_SOURCES} PROPERTIES COMPILE_OPTIONS "--host-only")
endif()
# the version string only where it is used (a quoted -D through nvcc_wrapper --host-only breaks)
set_source_files_properties(${PROJECT_SOURCE_DIR}/src/version.cpp PROPERTIES
  COMPILE_DEFINITIONS "LFDEM_VERSION_STRING=\"${PROJECT_VERSION}\"")
add_library(lfdem_core STATIC ${LFDEM_CORE_SOURCES} ${PROJECT_SOURCE_DIR}/src/version.cpp)
target_include_directories(lfdem_core PUBLIC ${PROJECT_SOURCE_DIR} ${HDF5_INCLUDE_DIRS})
target_link_libraries(lfdem_core PUBLIC lfdem_io lfdem_kernels tomlplusplus::tomlplusplus)

add_library(lfdem_app STATIC ${PROJECT_SOURCE_DIR}/src/app/sweep.cpp ${PROJECT_SOURCE_DIR}/src/app/sweep_collect.cpp)
target_link_libraries(lfdem_app PUBLIC lfdem_core lfdem_analysis)

add_executable(lfdem ${PROJECT_SOURCE_DIR}/src/app/main.cpp)
target_link_libraries(lfdem PRIVATE lfdem_app)

# `cmake --install build [--prefix DIR]`: bin/lfdem, the plotting scripts and the preset scenes
include(GNUInstallDirs)
if(TARGET lfdem)
  install(TARGETS lfdem RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
endif()
install(DIRECTORY ${PROJECT_SOURCE_DIR}/analysis/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lfdem-kokkos/analysis
        FILES_MATCHING PATTERN "*.py" PATTERN "__pycache__" EXCLUDE)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/scenes/ DESTINATION ${CMAKE_INSTALL_DATADIR}/lfdem-kokkos/scenes)

if(LFDEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LFDEM_BUILD_PERF)
  add_subdirectory(perf)
endif()
