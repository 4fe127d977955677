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
