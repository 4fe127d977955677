# libFuzzer targets (clang only): configure with the host-fuzz preset, which instruments every
# library for coverage and builds with ASan + UBSan; run with tests/fuzz/run.sh. Seed corpora
# are in tests/fuzz/corpus/<target>/.
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "AUV_BUILD_FUZZ needs clang and libFuzzer: cmake --preset host-fuzz")
endif()

# The bit packer is left out of the coverage instrumentation (reasons in coverage_ignore.txt).
set_source_files_properties(
  ${PROJECT_SOURCE_DIR}/firmware/protocol/signal_codec.cpp TARGET_DIRECTORY auv_core
  PROPERTIES COMPILE_OPTIONS -fsanitize-coverage-ignorelist=${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignore.txt
             OBJECT_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/coverage_ignore.txt)

set(AUV_FUZZ_TARGETS decoder reassembly vehicle_app vehicle_app_mpc candump scenario vehicle_config
                     mission)
set(AUV_FUZZ_LIBS_decoder auv_core)
set(AUV_FUZZ_LIBS_reassembly auv_core)
set(AUV_FUZZ_LIBS_vehicle_app auv_can_host)
set(AUV_FUZZ_LIBS_vehicle_app_mpc auv_can_host)
set(AUV_FUZZ_LIBS_candump auv_can_host)
set(AUV_FUZZ_LIBS_scenario auv_sim)
set(AUV_FUZZ_LIBS_vehicle_config auv_core)
set(AUV_FUZZ_LIBS_mission auv_sim)
foreach(t ${AUV_FUZZ_TARGETS})
  if(t STREQUAL "vehicle_app_mpc")  # the same harness, with the MPC schemes
    add_executable(fuzz_${t} fuzz_vehicle_app.cpp)
    target_compile_definitions(fuzz_${t} PRIVATE AUV_FUZZ_APP_MPC=1)
  else()
    add_executable(fuzz_${t} fuzz_${t}.cpp)
  endif()
  target_link_libraries(fuzz_${t} PRIVATE ${AUV_FUZZ_LIBS_${t}})
  target_compile_options(fuzz_${t} PRIVATE -Wall -Wextra -Werror)
  target_compile_definitions(fuzz_${t} PRIVATE AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_link_options(fuzz_${t} PRIVATE -fsanitize=fuzzer)
endforeach()
list(TRANSFORM AUV_FUZZ_TARGETS PREPEND fuzz_ OUTPUT_VARIABLE AUV_FUZZ_EXES)
add_custom_target(fuzz DEPENDS ${AUV_FUZZ_EXES})
