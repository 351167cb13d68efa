add_library(pfem STATIC)
target_include_directories(pfem PUBLIC ${CMAKE_SOURCE_DIR}/src ${SUITESPARSE_INCLUDE_DIR})
target_link_libraries(pfem PUBLIC Eigen3::Eigen CGAL::CGAL nlohmann_json::nlohmann_json fmt::fmt
  OpenMP::OpenMP_CXX PkgConfig::CAIRO ${SUITESPARSE_LIBS} ${LAPACK_LIBRARIES} ${BLAS_LIBRARIES})
if(PLPLOT_FOUND)
  target_link_libraries(pfem PUBLIC PkgConfig::PLPLOT)
  target_compile_definitions(pfem PUBLIC PFEM_HAVE_PLPLOT=1)
endif()
target_compile_options(pfem PRIVATE -Wall -Wextra -Wno-unused-parameter)
# A registry's models: adds <prefix><name>.cpp for each name and writes <file>, which declares
# `<Type> <name><suffix>();` for each and defines <macro> as the list of their calls (included
# by the registry's .cpp; see common/registry.hpp).
function(pfem_registry file type prefix suffix macro)
  set(declarations "")
  set(calls "")
  foreach(name ${ARGN})
    target_sources(pfem PRIVATE ${prefix}${name}.cpp)
    string(APPEND declarations "${type} ${name}${suffix}();\n")
    list(APPEND calls "${name}${suffix}()")
  endforeach()
  list(JOIN calls ", " calls)
  file(CONFIGURE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/${file}
    CONTENT "${declarations}#define ${macro} ${calls}\n")
  target_include_directories(pfem PRIVATE ${CMAKE_CURRENT_BINARY_DIR})
endfunction()
# Each stage of the loop lists its own sources.
foreach(stage common config io model geometry contact transfer fem material solver analysis driver)
  add_subdirectory(${stage})
endforeach()
