add_library(pfem STATIC)
target_include_directories(pfem PUBLIC ${CMAKE_SOURCE_DIR}/src ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(pfem PUBLIC Eigen3::Eigen CGAL::CGAL nlohmann_json::nlohmann_json fmt::fmt
  OpenMP::OpenMP_CXX PkgConfig::CAIRO ${SUITESPARSE_LIBS} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES})
if(PLPLOT_FOUND)
  target_link_libraries(pfem PUBLIC PkgConfig::PLPLOT)
  target_compile_definitions(pfem PUBLIC PFEM_HAVE_PLPLOT=1)
endif()
target_compile_options(pfem PRIVATE -Wall -Wextra -Wno-unused-parameter)
# Each stage of the loop lists its own sources.
foreach(stage common io model geometry contact transfer fem material solver analysis driver)
  add_subdirectory(${stage})
endforeach()
