# libFuzzer targets of the readers that take files from outside (IDENTIFY_BUILD_FUZZERS; the `fuzz`
# preset: clang with AddressSanitizer and UndefinedBehaviorSanitizer):
#   frf_csv_fuzzer     measurement/frf_csv     (frf-csv/1)
#   uff58_fuzzer       measurement/uff58       (universal file datasets 58 / 58b)
#   model_json_fuzzer  model/model_io          (identify-model/1), then M, B, K and the poles
# The checks each target makes are in fuzz_targets.hpp. The stages the readers need are compiled
# again here with coverage instrumentation (-fsanitize=fuzzer-no-link) and with assertions on
# (Eigen's index checks included); run the targets with run_fuzzers.sh SECONDS. The kept corpus
# (corpus/<target>/) and the inputs that once broke a reader (regressions/<target>/) are replayed
# by the unit test tests/cli/fuzz_replay_test.cpp in every build.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "IDENTIFY_BUILD_FUZZERS needs clang (libFuzzer); use the fuzz preset")
endif()

set(IDENTIFY_FUZZ_SANITIZERS -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer)

# What the readers use: common, model, dynamics, modal, and the readers of measurement (not the
# estimators, which would only dilute the coverage figures).
set(fuzz_sources)
foreach(stage common model dynamics modal)
  file(GLOB stage_sources CONFIGURE_DEPENDS ${CMAKE_SOURCE_DIR}/src/${stage}/*.cpp)
  list(APPEND fuzz_sources ${stage_sources})
endforeach()
foreach(reader frf_csv frf_data frf_file uff58)
  list(APPEND fuzz_sources ${CMAKE_SOURCE_DIR}/src/measurement/${reader}.cpp)
endforeach()

add_library(identify_fuzz_readers STATIC ${fuzz_sources})
target_include_directories(identify_fuzz_readers PUBLIC ${CMAKE_SOURCE_DIR}/include ${CMAKE_SOURCE_DIR}/src)
target_link_libraries(identify_fuzz_readers PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json fmt::fmt)
# -UNDEBUG after the build type's -DNDEBUG: asserts are the contracts between stages.
target_compile_options(identify_fuzz_readers PUBLIC -fsanitize=fuzzer-no-link ${IDENTIFY_FUZZ_SANITIZERS} -UNDEBUG)

set(IDENTIFY_FUZZERS frf_csv uff58 model_json)
foreach(target IN LISTS IDENTIFY_FUZZERS)
  add_executable(${target}_fuzzer ${CMAKE_CURRENT_SOURCE_DIR}/${target}_fuzzer.cpp)
  target_include_directories(${target}_fuzzer PRIVATE ${CMAKE_SOURCE_DIR}/tests)
  target_link_libraries(${target}_fuzzer PRIVATE identify_fuzz_readers)
  target_link_options(${target}_fuzzer PRIVATE -fsanitize=fuzzer ${IDENTIFY_FUZZ_SANITIZERS})
  list(APPEND fuzzer_targets ${target}_fuzzer)
endforeach()
add_custom_target(fuzzers DEPENDS ${fuzzer_targets})
