# Host tools: DBC generator (from the message catalogue) and the userspace CAN hub.
add_library(auv_dbc STATIC dbc/dbc_writer.cpp)
target_link_libraries(auv_dbc PUBLIC auv_core)
target_compile_options(auv_dbc PRIVATE -Wall -Wextra -Werror -Wshadow)

add_executable(auv_dbc_gen dbc/dbc_gen_main.cpp)
target_link_libraries(auv_dbc_gen PRIVATE auv_dbc)

add_library(auv_canhub_server STATIC can_hub/hub_server.cpp)
target_link_libraries(auv_canhub_server PUBLIC auv_hal_linux)
target_compile_options(auv_canhub_server PRIVATE -Wall -Wextra -Werror -Wshadow)

add_executable(auv_canhub can_hub/can_hub_main.cpp)
target_link_libraries(auv_canhub PRIVATE auv_canhub_server)
target_compile_options(auv_canhub PRIVATE -Wall -Wextra -Werror)

# Records one vehicle's SIL frames and commands for the Cortex-M7 replay image.
add_executable(auv_record_replay record_replay/record_replay_main.cpp
  ${PROJECT_SOURCE_DIR}/firmware/baremetal/replay_config.cpp)
target_link_libraries(auv_record_replay PRIVATE auv_can_host CLI11::CLI11)
target_compile_options(auv_record_replay PRIVATE -Wall -Wextra -Werror -Wshadow)
# The recording the Cortex-M7 image embeds must be what this build's SIL produces now.
if(AUV_REAL_FLOAT)
  set(AUV_REPLAY_SCALAR float)
else()
  set(AUV_REPLAY_SCALAR double)
endif()
add_test(NAME record_replay_up_to_date
  COMMAND auv_record_replay -s ${PROJECT_SOURCE_DIR}/sim_host/scenarios/paper.toml
          --scheme hierarchical_dlmpc --vehicle 1 --seconds 20
          --check ${PROJECT_SOURCE_DIR}/tests/target/replay/paper_replay_${AUV_REPLAY_SCALAR}.bin)

# Worst-case bus load of the fleet from the encoder; the tables in docs/protocol.md must be
# what it prints now.
add_executable(auv_bus_load bus_load/bus_load_main.cpp)
target_link_libraries(auv_bus_load PRIVATE auv_core CLI11::CLI11)
target_compile_options(auv_bus_load PRIVATE -Wall -Wextra -Werror -Wshadow)
add_test(NAME bus_load_table_up_to_date
  COMMAND auv_bus_load --check ${PROJECT_SOURCE_DIR}/docs/protocol.md)

add_subdirectory(min_time)
