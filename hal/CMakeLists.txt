# Hardware abstraction: what the OS or board provides (time, CAN, logging).
add_library(auv_hal INTERFACE)
target_include_directories(auv_hal INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
