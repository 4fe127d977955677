# SIL over CAN: the simulator as a bus participant, the vehicle files it configures the
# firmware with, and the host library the CAN tests link (protocol tools + HAL Linux backends +
# firmware application).
add_library(auv_can_host STATIC can_sil_runner.cpp firmware_processes.cpp vehicle_file.cpp)
target_link_libraries(auv_can_host PUBLIC auv_sim auv_dbc auv_hal_linux auv_canhub_server)
target_compile_options(auv_can_host PRIVATE -Wall -Wextra -Werror -Wshadow)

find_package(CLI11 REQUIRED)
add_executable(auv_can_sil can_sil_main.cpp)
target_link_libraries(auv_can_sil PRIVATE auv_can_host CLI11::CLI11 pthread)
target_compile_options(auv_can_sil PRIVATE -Wall -Wextra -Werror)

add_executable(auv_cansend cansend_main.cpp)
target_link_libraries(auv_cansend PRIVATE auv_can_host)
target_compile_options(auv_cansend PRIVATE -Wall -Wextra -Werror)
