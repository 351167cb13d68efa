cmake_minimum_required(VERSION 3.20)
project(pfem VERSION 0.1.0 LANGUAGES CXX)

# Default to an optimised build, but let the user choose (no forced build type).
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

option(PFEM_BUILD_TESTS "Build unit and validation tests" ON)
option(PFEM_TESTS_UNIT_ONLY "Build the unit tests only (no validation or example tests)" OFF)
option(PFEM_BUILD_BENCH "Build benchmarks" ON)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CGAL REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(fmt REQUIRED)
find_package(OpenMP REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(CAIRO REQUIRED IMPORTED_TARGET cairo)
pkg_check_modules(PLPLOT IMPORTED_TARGET plplot)

# SuiteSparse 5.x on Debian ships no CMake config: locate the libraries directly.
find_path(SUITESPARSE_INCLUDE_DIR cholmod.h PATH_SUFFIXES suitesparse REQUIRED)
foreach(lib cholmod umfpack amd colamd camd ccolamd suitesparseconfig)
  find_library(SS_${lib}_LIB ${lib} REQUIRED)
  list(APPEND SUITESPARSE_LIBS ${SS_${lib}_LIB})
endforeach()
find_package(BLAS REQUIRED)
find_package(LAPACK REQUIRED)

add_subdirectory(src/pfem)
add_subdirectory(app)

if(PFEM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(PFEM_BUILD_BENCH)
  add_subdirectory(bench)
endif()
