# cmake -DEXE=auv_fw -DARGS=a^b -DEXPECT_RC=N -DEXPECT=regex -P expect_refusal.cmake: runs the
# program and requires exit status N, stderr matching the regex, and that nothing started (no
# summary line of a loop, nothing on stdout).
cmake_minimum_required(VERSION 3.20)
string(REPLACE "^" ";" args "${ARGS}")
execute_process(COMMAND ${EXE} ${args} RESULT_VARIABLE rc OUTPUT_VARIABLE out ERROR_VARIABLE err
  TIMEOUT 20)
message(STATUS "exit ${rc}; stderr: ${err}")
if(NOT rc EQUAL EXPECT_RC)
  message(FATAL_ERROR "expected exit status ${EXPECT_RC}, got ${rc}\nstdout: ${out}")
endif()
if(NOT err MATCHES "${EXPECT}")
  message(FATAL_ERROR "stderr does not match: ${EXPECT}")
endif()
if(err MATCHES "auv_fw vehicle [0-9]+: mode=" OR NOT out STREQUAL "")
  message(FATAL_ERROR "the program started (summary line or output): ${out}")
endif()
