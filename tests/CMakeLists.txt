find_package(GTest REQUIRED)
include(GoogleTest)

# pfem_unit_test(NAME src...): one gtest executable; each TEST becomes a ctest test labelled "unit".
function(pfem_unit_test name)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE pfem GTest::gtest_main)
  gtest_discover_tests(${name} PROPERTIES LABELS unit DISCOVERY_TIMEOUT 60)
endfunction()

# pfem_validation_test(NAME src): one executable, registered as the single ctest test
# validation.NAME with label "validation"; it writes its numbers under build/validation/NAME/.
function(pfem_validation_test name)
  add_executable(validation_${name} ${ARGN})
  target_include_directories(validation_${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/validation)
  target_link_libraries(validation_${name} PRIVATE pfem GTest::gtest_main)
  target_compile_definitions(validation_${name} PRIVATE
    PFEM_VALIDATION_OUT="${CMAKE_BINARY_DIR}/validation/${name}"
    PFEM_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
  add_test(NAME validation.${name} COMMAND validation_${name})
  set_tests_properties(validation.${name} PROPERTIES LABELS validation TIMEOUT 1200)
endfunction()

add_subdirectory(unit)
# PFEM_TESTS_UNIT_ONLY: the unit tests alone (scripts/run_tests.sh builds them so in Debug, with
# the assertions on; the validation runs would take far too long there).
if(PFEM_TESTS_UNIT_ONLY)
  return()
endif()
add_subdirectory(validation)

# Every bundled example case must pass `pfem check` (matpoint files are material-point cases,
# read by `pfem matpoint`; test_material_point covers them). Label "examples".
file(GLOB_RECURSE pfem_example_cases CONFIGURE_DEPENDS RELATIVE ${CMAKE_SOURCE_DIR}/examples
     ${CMAKE_SOURCE_DIR}/examples/*.json)
foreach(rel ${pfem_example_cases})
  if(rel MATCHES "^matpoint/")
    continue()
  endif()
  string(REPLACE "/" "." test_name "${rel}")
  add_test(NAME example_check.${test_name}
           COMMAND pfem_cli check ${CMAKE_SOURCE_DIR}/examples/${rel})
  set_tests_properties(example_check.${test_name} PROPERTIES LABELS examples TIMEOUT 120)
endforeach()
