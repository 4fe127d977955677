# SIL over CAN (issue 6): candump logs, the simulator as a bus participant, and the host
# library the CAN tests link (protocol tools + HAL Linux backends + firmware application).
add_library(auv_can_host STATIC candump_log.cpp host_bus.cpp can_sil_runner.cpp)
target_link_libraries(auv_can_host PUBLIC auv_sim auv_dbc auv_hal_linux)
target_compile_options(auv_can_host PRIVATE -Wall -Wextra -Werror -Wshadow)
