# The vehicle program (firmware/linux/auv_fw) as a whole: what it links, what it includes, and
# how it refuses a bad start (clear error, non-zero exit, nothing started).

# auv_fw links no simulator library: its link line (CMake's link.txt) must name the core and the
# Linux HAL, and nothing built under sim_host/.
add_test(NAME vehicle:auv_fw_links_no_simulator
  COMMAND ${CMAKE_COMMAND}
          -DLINK_TXT=${PROJECT_BINARY_DIR}/firmware/linux/CMakeFiles/auv_fw.dir/link.txt
          -DLINK_LIBRARIES=$<JOIN:$<TARGET_PROPERTY:auv_fw,LINK_LIBRARIES>,^>
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_link.cmake)

# Dependencies run one way: nothing under firmware/ or hal/ includes the simulator, and the HAL
# includes nothing of the core.
add_test(NAME vehicle:no_simulator_includes
  COMMAND ${CMAKE_COMMAND} -DSOURCE_DIR=${PROJECT_SOURCE_DIR}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/check_includes.cmake)

# Bad starts: each runs auv_fw and requires the exit status, the message on stderr and that the
# loop never ran (no summary line, no READY=1).
set(cfg ${CMAKE_CURRENT_SOURCE_DIR}/configs)
function(auv_fw_refuses name rc regex)
  add_test(NAME vehicle:refuses_${name}
    COMMAND ${CMAKE_COMMAND} -DEXE=$<TARGET_FILE:auv_fw> -DARGS=${ARGN} -DEXPECT_RC=${rc}
            -DEXPECT=${regex} -P ${CMAKE_CURRENT_SOURCE_DIR}/expect_refusal.cmake)
endfunction()
auv_fw_refuses(missing_file 2 "auv_fw: error: /nonexistent/vehicle.toml: cannot open"
  --config^/nonexistent/vehicle.toml)
auv_fw_refuses(unknown_key 2
  "auv_fw: error: [^ ]*unknown_key.toml:4: field 'can.bitrat': unknown key; expected one of: interface"
  --config^${cfg}/unknown_key.toml)
auv_fw_refuses(out_of_range 2
  "auv_fw: error: [^ ]*out_of_range.toml:3: field 'vehicle.number': expected an integer in \\[1, 16\\], got 40"
  --config^${cfg}/out_of_range.toml)
auv_fw_refuses(bad_cross_field 2
  "auv_fw: error: [^ ]*bad_cross_field.toml:[0-9]+: field 'observer.beta3': expected beta3 < 2 alpha1 beta1 beta2"
  --config^${cfg}/bad_cross_field.toml)
auv_fw_refuses(bad_flag 109 "--bogus" --config^${cfg}/missing_interface.toml^--bogus)
auv_fw_refuses(missing_interface 3
  "auv_fw: error: [^ ]*missing_interface.toml: can.interface: no interface 'auvnope0' on this machine"
  --config^${cfg}/missing_interface.toml)
auv_fw_refuses(missing_interface_check 3
  "auv_fw: error: [^ ]*missing_interface.toml: can.interface: no interface 'auvnope0'"
  --config^${cfg}/missing_interface.toml^--check)
auv_fw_refuses(not_a_can_interface 3 "auv_fw: error: --bus socketcan:lo: can.interface: 'lo' is not a CAN interface"
  --config^${cfg}/missing_interface.toml^--bus^socketcan:lo)
set_tests_properties(vehicle:auv_fw_links_no_simulator vehicle:no_simulator_includes
  vehicle:refuses_missing_file vehicle:refuses_unknown_key vehicle:refuses_out_of_range
  vehicle:refuses_bad_cross_field vehicle:refuses_bad_flag vehicle:refuses_missing_interface
  vehicle:refuses_missing_interface_check vehicle:refuses_not_a_can_interface
  PROPERTIES LABELS vehicle)

# The running program over the userspace bus: READY=1, watchdog kicks after steps, SIGTERM ->
# a zero force command, STOPPING=1 and exit 0.
add_test(NAME vehicle:auv_fw_lifecycle
  COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/lifecycle.py $<TARGET_FILE:auv_fw>
          $<TARGET_FILE:auv_canhub> $<TARGET_FILE:auv_can_sil>
          ${PROJECT_SOURCE_DIR}/sim_host/scenarios/paper.toml)
set_tests_properties(vehicle:auv_fw_lifecycle PROPERTIES LABELS vehicle TIMEOUT 60)
