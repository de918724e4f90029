# One test program per stage of the library: tests/<stage>/*_test.cpp -> identify_<stage>_tests,
# linked with that stage's library (which brings the stages before it) and the later stages its
# tests also drive. tests/reference/ holds closed-form references shared by the stages' tests,
# tests/support/ the fixtures (known machines, synthetic FRFs, in-process CLI runs).
find_package(GTest REQUIRED)
include(GoogleTest)

add_library(identify_test_support INTERFACE)
target_include_directories(identify_test_support INTERFACE ${CMAKE_SOURCE_DIR}/tests ${CMAKE_SOURCE_DIR}/src)
# Ceres: the derivative tests check the analytic Jacobians against ceres::Jet as well as differences.
target_link_libraries(identify_test_support INTERFACE GTest::gtest GTest::gtest_main Ceres::ceres)
# Tests read the project's own files from the source tree; ../shared is optional (skipped if absent).
target_compile_definitions(identify_test_support INTERFACE
  IDENTIFY_SOURCE_DIR="${CMAKE_SOURCE_DIR}"
  IDENTIFY_SHARED_DIR="${CMAKE_SOURCE_DIR}/../shared"
  IDENTIFY_BINARY="$<TARGET_FILE:identify>")

# identify_stage_tests(NAME DIR [LINKS stage ...] [LABELS label ...] [TIMEOUT s] [LONG gtest-filter]
#                      [RUNS_BINARY] [NO_UNITY])
# LONG: the tests (a GoogleTest filter, patterns joined by ':') that spend their time repeating
# code shorter tests of the program already run, or in a program outside (Chromium, MBDyn): they
# get the label `long` as well, and the sanitizer run leaves them to the release run as it leaves
# the figures (ten to thirty times slower under the sanitizers, and no path of their own).
function(identify_stage_tests name dir)
  cmake_parse_arguments(T "RUNS_BINARY;NO_UNITY" "TIMEOUT;LONG" "LINKS;LABELS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*_test.cpp)
  add_executable(identify_${name}_tests ${sources})
  set(links)
  foreach(stage IN LISTS T_LINKS)
    list(APPEND links identify_${stage})
  endforeach()
  target_link_libraries(identify_${name}_tests PRIVATE ${links} identify_test_support)
  # Under the sanitizers the tests' own code at -O1: their time goes into the library (at -O2),
  # and the instrumented test units compile in 60 % of the time.
  if(IDENTIFY_SANITIZE)
    target_compile_options(identify_${name}_tests PRIVATE -O1)
  endif()
  # Test files compiled a few to a unit: they share GoogleTest, the fixtures and most of their
  # templates, and nothing waits on one test file's rebuild (anonymous namespaces of one stage's
  # test files must not reuse a name).
  if(NOT T_NO_UNITY)
    set_target_properties(identify_${name}_tests PROPERTIES UNITY_BUILD ON UNITY_BUILD_BATCH_SIZE 8)
  endif()
  # The first test program precompiles the common headers with GoogleTest's; the others reuse it.
  if(name STREQUAL "common")
    identify_use_pch(identify_common_tests HEADERS <gtest/gtest.h>)
  elseif(IDENTIFY_PCH)
    target_precompile_headers(identify_${name}_tests REUSE_FROM identify_common_tests)
  endif()
  if(T_RUNS_BINARY)
    add_dependencies(identify_${name}_tests identify)
  endif()
  if(NOT T_LABELS)
    set(T_LABELS ${name})
  endif()
  set(properties LABELS "${T_LABELS}")
  if(T_TIMEOUT)
    list(APPEND properties TIMEOUT ${T_TIMEOUT})
  endif()
  if(T_LONG)
    gtest_discover_tests(identify_${name}_tests
      WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
      DISCOVERY_TIMEOUT 60
      TEST_FILTER "-${T_LONG}"
      PROPERTIES ${properties})
    gtest_discover_tests(identify_${name}_tests
      WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
      DISCOVERY_TIMEOUT 60
      TEST_FILTER "${T_LONG}"
      TEST_LIST identify_${name}_long_tests
      PROPERTIES ${properties})
    # The label `long` beside the stage's, set once the discovered names are known (a list of
    # labels does not pass through gtest_discover_tests' PROPERTIES).
    set(label_script ${CMAKE_CURRENT_BINARY_DIR}/identify_${name}_long_labels.cmake)
    file(WRITE ${label_script}
      "foreach(t IN LISTS identify_${name}_long_tests)\n"
      "  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${T_LABELS};long\")\n"
      "endforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES ${label_script})
  else()
    gtest_discover_tests(identify_${name}_tests
      WORKING_DIRECTORY ${CMAKE_SOURCE_DIR}
      DISCOVERY_TIMEOUT 60
      PROPERTIES ${properties})
  endif()
endfunction()

identify_stage_tests(common      common      LINKS common)
identify_stage_tests(model       model       LINKS model modal)  # the README's example goes as far as the poles
identify_stage_tests(dynamics    dynamics    LINKS dynamics)
identify_stage_tests(modal       modal       LINKS modal)
identify_stage_tests(measurement measurement LINKS measurement)
identify_stage_tests(estimation  estimation  LINKS estimation)
identify_stage_tests(fit         fit         LINKS fit LONG "FitDeterminism.*")
identify_stage_tests(simulate    simulate    LINKS simulate)
identify_stage_tests(stability   stability   LINKS stability cli  # the command's tests run the main job
  LONG "SemiDiscretization.Converges*:PublishedBenchmark.*Boundary*")
identify_stage_tests(compare     compare     LINKS compare LONG "Compare.OnData*:Figures/ShippedData.*")
identify_stage_tests(diagnose    diagnose    LINKS diagnose report
  LONG "Diagnose.ExtraSaddle*:Diagnose.ReferenceMachine*:BlindTest.EveryClass*")
identify_stage_tests(export      export      LINKS export)
identify_stage_tests(report      report      LINKS report cli RUNS_BINARY LONG "BrowserTest.*")
identify_stage_tests(cli         cli         LINKS cli RUNS_BINARY LONG "MbdynRun.*")
# The acceptance figures that take minutes (known truth over 50 noise seeds, 64 starts on the
# shipped data): their own program and label, so that `ctest -LE figures` is the quick run.
# Compiled one file to a unit: merged, GCC 12 reports a false -Warray-bounds in std::filesystem.
if(IDENTIFY_BUILD_FIGURE_TESTS)
  identify_stage_tests(figures   figures     LINKS diagnose report LABELS figures TIMEOUT 900 NO_UNITY)
endif()

# The independent blind test of the diagnosis (tests/blind/): its own program, identify_blind,
# that treats `identify` as a black box (it shares no code with src/diagnose); not run by ctest
# but for one smoke run (label `blind`) and the unit tests of its interval and model edits.
add_library(identify_blind_lib STATIC blind/model_edits.cpp blind/trial.cpp blind/score.cpp)
target_include_directories(identify_blind_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(identify_blind_lib PUBLIC nlohmann_json::nlohmann_json fmt::fmt Eigen3::Eigen)
add_executable(identify_blind blind/withheld_effects.cpp)
target_link_libraries(identify_blind PRIVATE identify_blind_lib CLI11::CLI11 Threads::Threads)
add_executable(identify_blind_tests blind/blind_test.cpp)
target_link_libraries(identify_blind_tests PRIVATE identify_blind_lib GTest::gtest GTest::gtest_main)
target_compile_definitions(identify_blind_tests PRIVATE
  IDENTIFY_SOURCE_DIR="${CMAKE_SOURCE_DIR}" IDENTIFY_BINARY="$<TARGET_FILE:identify>")
add_dependencies(identify_blind_tests identify)
add_dependencies(identify_blind identify)
gtest_discover_tests(identify_blind_tests WORKING_DIRECTORY ${CMAKE_SOURCE_DIR} DISCOVERY_TIMEOUT 60
  PROPERTIES LABELS blind)
# The smoke run diagnoses three virtual tests: under the sanitizers (ten to thirty times slower)
# it could not keep its minute, and it adds nothing there that the unit tests do not run.
if(NOT IDENTIFY_SANITIZE)
  add_test(NAME BlindSmoke.TwoNoneOneForcedLine
    COMMAND ${CMAKE_COMMAND} -DBLIND=$<TARGET_FILE:identify_blind> -DIDENTIFY=$<TARGET_FILE:identify>
            -DOUT=${CMAKE_CURRENT_BINARY_DIR}/blind_smoke -P ${CMAKE_CURRENT_SOURCE_DIR}/blind/smoke.cmake
    WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties(BlindSmoke.TwoNoneOneForcedLine PROPERTIES LABELS blind TIMEOUT 60)
endif()

# The layering the README describes: a stage includes only the headers of the stages it links.
get_property(stage_links GLOBAL PROPERTY IDENTIFY_STAGE_LINKS)
string(REPLACE ";" " " stage_links "${stage_links}")
add_test(NAME Layering.EveryStageIncludesOnlyTheStagesItLinks
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${CMAKE_SOURCE_DIR} "-DSTAGE_LINKS=${stage_links}"
          -P ${CMAKE_CURRENT_SOURCE_DIR}/layering.cmake)
set_tests_properties(Layering.EveryStageIncludesOnlyTheStagesItLinks PROPERTIES LABELS layering)

if(IDENTIFY_BUILD_BENCHMARKS)
  add_subdirectory(benchmarks)
endif()
if(IDENTIFY_BUILD_FUZZERS)
  add_subdirectory(fuzz)
endif()
