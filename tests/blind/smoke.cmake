# The blind test's smoke run (ctest label `blind`): three trials (two without an effect, one with
# a forced line), checking only that identify_blind runs and writes a valid report.
#   cmake -DBLIND=... -DIDENTIFY=... -DOUT=... -P smoke.cmake
file(REMOVE_RECURSE ${OUT})
execute_process(
  COMMAND ${BLIND} --set dev --trials 3 --jobs 2 --classes none,none,forced_line --diagnose-starts 8
          --identify ${IDENTIFY} --json -o ${OUT}
  OUTPUT_VARIABLE report RESULT_VARIABLE status)
if(NOT status EQUAL 0)
  message(FATAL_ERROR "identify_blind exited with ${status}:\n${report}")
endif()
string(JSON trials GET "${report}" trials)
string(JSON errors GET "${report}" errors)
string(JSON none_trials GET "${report}" by_class none trials)
string(JSON line_trials GET "${report}" by_class forced_line trials)
string(JSON alarms GET "${report}" false_alarms trials)
if(NOT trials EQUAL 3 OR NOT errors EQUAL 0 OR NOT none_trials EQUAL 2 OR NOT line_trials EQUAL 1 OR NOT alarms EQUAL 2)
  message(FATAL_ERROR "unexpected report: ${report}")
endif()
file(READ ${OUT}/answers.json answers)
string(JSON answer_count LENGTH "${answers}" answers)
if(NOT answer_count EQUAL 3)
  message(FATAL_ERROR "answers.json holds ${answer_count} answers, expected 3")
endif()
message(STATUS "identify_blind: 3 trials run, report and answers written")
