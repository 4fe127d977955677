# Cortex-M7 image: the core + a reset handler + the self-test main, linked for the MPS2 AN500.
add_executable(auv_baremetal.elf startup.cpp main.cpp)
target_link_libraries(auv_baremetal.elf PRIVATE auv_core auv_firmware_flags)
target_link_options(auv_baremetal.elf PRIVATE
  -T${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld -Wl,-Map=${CMAKE_CURRENT_BINARY_DIR}/auv_baremetal.map)
set_target_properties(auv_baremetal.elf PROPERTIES LINK_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/mps2_an500.ld)

# The proof that the core never allocates: the link must not contain malloc/free/new/guards.
add_custom_command(TARGET auv_baremetal.elf POST_BUILD
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:auv_baremetal.elf>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake
  COMMAND ${CMAKE_SIZE} $<TARGET_FILE:auv_baremetal.elf>
  VERBATIM)

enable_testing()
add_test(NAME baremetal_no_heap_symbols
  COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM} -DELF=$<TARGET_FILE:auv_baremetal.elf>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_symbols.cmake)
find_program(AUV_QEMU_ARM qemu-system-arm)
if(AUV_QEMU_ARM)
  add_test(NAME baremetal_selftest_qemu_mps2_an500
    COMMAND ${AUV_QEMU_ARM} -M mps2-an500 -nographic -semihosting -monitor none -serial none
            -kernel $<TARGET_FILE:auv_baremetal.elf>)
  set_tests_properties(baremetal_selftest_qemu_mps2_an500 PROPERTIES TIMEOUT 300
    PASS_REGULAR_EXPRESSION "position error after 60 s = [0-9]+ mm")
endif()
