# Cortex-M7 images, linked for the MPS2 AN500 (what qemu-system-arm emulates; docs/targets.md):
#   auv_baremetal.elf       VehicleApp with scheme (a) over the bare-metal HAL, replaying the
#                           paper scenario's frames for AUV 1 and checking its commands
#   auv_baremetal_caps.elf  the same with every solver tolerance zero: each solve at its caps
# Each gets .bin and .hex next to it (for a flasher), a map file, and stack-usage files.
# Stack reservation: the measured high-water mark (painted, in qemu; the static worst case from
# reset agrees within 100 B) plus the margin the RAM budget counts (25 %, at least 4 KiB),
# rounded up to 1 KiB; step_report.py fails if the reservation falls below that.
if(AUV_REAL_FLOAT)
  set(AUV_REPLAY_SCALAR float)
  set(AUV_STACK_BYTES 12288)
else()
  set(AUV_REPLAY_SCALAR double)
  set(AUV_STACK_BYTES 17408)
endif()
# The recording (sim_host/tools/record_replay) as a byte array, generated at build time.
set(AUV_REPLAY_BIN ${PROJECT_SOURCE_DIR}/tests/target/replay/paper_replay_${AUV_REPLAY_SCALAR}.bin)
set(AUV_REPLAY_DATA ${CMAKE_CURRENT_BINARY_DIR}/replay_recording.cpp)
add_custom_command(OUTPUT ${AUV_REPLAY_DATA}
  COMMAND ${CMAKE_COMMAND} -DIN=${AUV_REPLAY_BIN} -DOUT=${AUV_REPLAY_DATA}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/bin_to_cpp.cmake
  DEPENDS ${AUV_REPLAY_BIN} ${CMAKE_CURRENT_SOURCE_DIR}/bin_to_cpp.cmake
  COMMENT "replay recording ${AUV_REPLAY_BIN}" VERBATIM)

function(auv_baremetal_image name)
  add_executable(${name}.elf startup.cpp main.cpp replay_config.cpp ${AUV_REPLAY_DATA})
  target_link_libraries(${name}.elf PRIVATE auv_core auv_hal auv_firmware_flags)
  target_link_options(${name}.elf PRIVATE
    -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld -Wl,--defsym=_stack_size=${AUV_STACK_BYTES}
    -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/${name}.map)
  set_target_properties(${name}.elf PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)
  # The proof that the image never allocates: the link must not contain malloc/free/new/guards.
  add_custom_command(TARGET ${name}.elf POST_BUILD
    COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:${name}.elf>
            -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake
    COMMAND ${CMAKE_OBJCOPY} -O binary $<TARGET_FILE:${name}.elf> ${CMAKE_CURRENT_BINARY_DIR}/${name}.bin
    COMMAND ${CMAKE_OBJCOPY} -O ihex $<TARGET_FILE:${name}.elf> ${CMAKE_CURRENT_BINARY_DIR}/${name}.hex
    COMMAND ${CMAKE_SIZE} $<TARGET_FILE:${name}.elf>
    VERBATIM)
endfunction()

auv_baremetal_image(auv_baremetal)
auv_baremetal_image(auv_baremetal_caps)
target_compile_definitions(auv_baremetal_caps.elf PRIVATE AUV_SOLVER_AT_CAPS=1)

# The qemu TCG plugin that counts instructions per step: a host shared object, built with the
# host C compiler (this project is cross-compiled, so not as a CMake target of it).
find_program(AUV_HOST_CC NAMES gcc cc)
set(AUV_PLUGIN_DIR ${PROJECT_SOURCE_DIR}/tests/target/qemu_plugin)
set(AUV_PLUGIN ${CMAKE_CURRENT_BINARY_DIR}/libauv_step_count.so)
if(AUV_HOST_CC)
  add_custom_command(OUTPUT ${AUV_PLUGIN}
    COMMAND ${AUV_HOST_CC} -shared -fPIC -O2 -Wall -Wextra -Werror -o ${AUV_PLUGIN}
            ${AUV_PLUGIN_DIR}/step_count_plugin.c
    DEPENDS ${AUV_PLUGIN_DIR}/step_count_plugin.c ${AUV_PLUGIN_DIR}/qemu_plugin_api.h
    COMMENT "qemu plugin libauv_step_count.so (host)" VERBATIM)
  add_custom_target(auv_step_count_plugin ALL DEPENDS ${AUV_PLUGIN})
endif()

enable_testing()
add_test(NAME baremetal_no_heap_symbols
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:auv_baremetal.elf>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)

# Budgets (docs/targets.md): worst / median instructions of a control step of scheme (a),
# flash, RAM (data + bss + measured stack high-water + margin).
# The worst-step budget also holds for the cold-start worst case (the caps image).
if(AUV_REAL_FLOAT)
  set(AUV_WORST_BUDGET 2000000)
  set(AUV_BUDGET_ARGS --median-budget 800000 --ram-budget 65536)
else()
  set(AUV_WORST_BUDGET 2600000)
  set(AUV_BUDGET_ARGS --ram-budget 98304)
endif()
# Enforced by default: the RAM budget (met by both builds, docs/targets.md).
set(AUV_RAM_ENFORCE "--enforce-ram" CACHE STRING
  "--enforce-ram: fail the target tests above the RAM budget (empty: report only)")
# No double arithmetic in a float step (software helpers or DP VFP instructions): met (the wire
# codec checks ranges and carries integers without doubles), enforced by default.
set(AUV_FLOAT_CLEAN_ENFORCE "--enforce-float-clean" CACHE STRING
  "--enforce-float-clean: fail a float build with double arithmetic in a step (empty: report only)")
# Instruction budgets (docs/targets.md): worst step on the paper replay and at the caps, and
# the float build's median step, met by both builds, enforced by default.
set(AUV_STEP_ENFORCE "--enforce-steps" CACHE STRING
  "--enforce-steps: fail the target tests above the instruction budgets (empty: report only)")
set(AUV_REPLAY_STEP_ENFORCE ${AUV_STEP_ENFORCE})
set(AUV_CAPS_STEP_ENFORCE ${AUV_STEP_ENFORCE})

find_program(AUV_QEMU_ARM qemu-system-arm)
find_program(AUV_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(AUV_ARM_OBJDUMP NAMES arm-none-eabi-objdump)
if(AUV_QEMU_ARM AND AUV_PYTHON3 AND AUV_HOST_CC AND AUV_ARM_OBJDUMP)
  set(AUV_REPORT ${PROJECT_SOURCE_DIR}/tests/target/step_report.py)
  foreach(variant auv_baremetal auv_baremetal_caps)
    if(variant STREQUAL auv_baremetal)
      set(test_name baremetal_replay_qemu_mps2_an500)
      set(extra ${AUV_BUDGET_ARGS} ${AUV_RAM_ENFORCE} ${AUV_FLOAT_CLEAN_ENFORCE}
                ${AUV_REPLAY_STEP_ENFORCE})
    else()
      set(test_name baremetal_solver_caps_qemu_mps2_an500)
      set(extra --caps ${AUV_FLOAT_CLEAN_ENFORCE} ${AUV_CAPS_STEP_ENFORCE})
    endif()
    add_test(NAME ${test_name}
      COMMAND ${AUV_PYTHON3} ${AUV_REPORT}
              --elf $<TARGET_FILE:${variant}.elf>
              --map ${CMAKE_CURRENT_BINARY_DIR}/${variant}.map
              --qemu ${AUV_QEMU_ARM} --plugin ${AUV_PLUGIN}
              --nm ${CMAKE_NM} --objdump ${AUV_ARM_OBJDUMP}
              --su-dir ${CMAKE_BINARY_DIR}
              --flash-budget 262144 --table-symbol _ZN3auv6replay10kRecordingE
              --out ${CMAKE_CURRENT_BINARY_DIR}/${variant}.steps
              --precision ${AUV_REPLAY_SCALAR} --worst-budget ${AUV_WORST_BUDGET}
              ${extra})
    set_tests_properties(${test_name} PROPERTIES TIMEOUT 600)
  endforeach()
endif()
