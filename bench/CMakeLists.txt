# Benchmarks (plain programs, built with -DPFEM_BUILD_BENCH=ON; not registered with ctest).
add_executable(bench_increment bench_increment.cpp)
target_link_libraries(bench_increment PRIVATE pfem CLI11::CLI11)
# METIS (a CHOLMOD dependency) for the particle-graph ordering experiment; optional.
find_path(PFEM_BENCH_METIS_INCLUDE metis.h)
find_library(PFEM_BENCH_METIS_LIB metis)
if(PFEM_BENCH_METIS_INCLUDE AND PFEM_BENCH_METIS_LIB)
  target_include_directories(bench_increment PRIVATE ${PFEM_BENCH_METIS_INCLUDE})
  target_link_libraries(bench_increment PRIVATE ${PFEM_BENCH_METIS_LIB})
  target_compile_definitions(bench_increment PRIVATE PFEM_BENCH_HAVE_METIS=1)
endif()
