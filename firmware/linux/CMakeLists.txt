# auv_fw: the vehicle program on Linux (host / vehicle computer). Uses OS headers, the HAL's
# Linux backends and the host scenario loader for its parameter upload.
find_package(CLI11 REQUIRED)
add_executable(auv_fw auv_fw_main.cpp)
target_link_libraries(auv_fw PRIVATE auv_can_host CLI11::CLI11)
target_compile_options(auv_fw PRIVATE -Wall -Wextra -Werror -Wshadow)
