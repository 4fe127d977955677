# auv_fw: the vehicle program on Linux (host / vehicle computer). Links the core (with the
# vehicle configuration reader), the HAL's Linux backends and the Linux loop pieces below; no
# simulator library (tests/CMakeLists.txt checks its link line).
find_package(CLI11 REQUIRED)
add_executable(auv_fw auv_fw_main.cpp)
target_link_libraries(auv_fw PRIVATE auv_linux_rt auv_hal_linux auv_core CLI11::CLI11)
target_compile_options(auv_fw PRIVATE -Wall -Wextra -Werror -Wshadow)

# The Linux vehicle loop's pieces (real-time scheduling, absolute-deadline schedule, SIGTERM
# flag, systemd notification and watchdog, the configuration file reader): OS headers only.
add_library(auv_linux_rt STATIC rt_loop.cpp stop_signal.cpp sd_notify.cpp config_file.cpp
  can_interface_check.cpp)
target_link_libraries(auv_linux_rt PUBLIC auv_core)
target_compile_options(auv_linux_rt PRIVATE -Wall -Wextra -Werror -Wshadow -fno-exceptions -fno-rtti)
