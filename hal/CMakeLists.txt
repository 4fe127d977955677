# Hardware abstraction: what the OS or board provides (time, CAN, logging).
# Interfaces and the heap-free backends (in-memory bus, lockstep clock, bare-metal stub) are
# headers, usable from the core and the target build. The HAL owns its types (hal/can_frame.hpp)
# and depends on nothing of the core: the core uses the HAL, never the other way.
add_library(auv_hal INTERFACE)
target_include_directories(auv_hal INTERFACE ${PROJECT_SOURCE_DIR})

# Linux backends (SocketCAN, userspace hub bus, clocks, logging, candump -l log files): host /
# Linux targets only.
if(AUV_BUILD_HOST)
  add_library(auv_hal_linux STATIC linux/socket_io.cpp linux/socketcan_bus.cpp linux/hub_bus.cpp
    linux/candump_log.cpp)
  target_link_libraries(auv_hal_linux PUBLIC auv_hal)
  target_compile_options(auv_hal_linux PRIVATE -Wall -Wextra -Werror -Wshadow)
endif()
