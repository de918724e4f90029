# One test program per stage of the library: tests/<stage>/*_test.cpp -> identify_<stage>_tests.
# tests/reference/ holds closed-form references shared by the stages' tests.
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(identify_test_support INTERFACE)
target_include_directories(identify_test_support INTERFACE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(identify_test_support INTERFACE identify_core GTest::gtest GTest::gtest_main Ceres::ceres)
# Tests read the project's own files from the source tree; ../shared is optional (skipped if absent).
target_compile_definitions(identify_test_support INTERFACE
  IDENTIFY_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  IDENTIFY_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
  IDENTIFY_BINARY="$<TARGET_FILE:identify>")

foreach(stage IN LISTS IDENTIFY_STAGES)
  file(GLOB stage_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${stage}/*_test.cpp)
  if(stage_tests)
    add_executable(identify_${stage}_tests ${stage_tests})
    target_link_libraries(identify_${stage}_tests PRIVATE identify_test_support)
    add_dependencies(identify_${stage}_tests identify)
    gtest_discover_tests(identify_${stage}_tests
      WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
      DISCOVERY_TIMEOUT 60
      PROPERTIES LABELS ${stage})
  endif()
endforeach()

if(IDENTIFY_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(IDENTIFY_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()

# The issue figures that take minutes (known truth over 50 noise seeds, 64 starts on the shipped
# data): their own program and label, so that `ctest -LE figures` is the quick run.
file(GLOB figure_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/figures/*_test.cpp)
if(figure_tests)
  add_executable(identify_figures_tests ${figure_tests})
  target_link_libraries(identify_figures_tests PRIVATE identify_test_support)
  gtest_discover_tests(identify_figures_tests
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
    DISCOVERY_TIMEOUT 60
    PROPERTIES LABELS "figures;fit" TIMEOUT 900)
endif()
