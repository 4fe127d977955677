# The fault campaign (docs/faults.md): runs the vehicle firmware through the CAN SIL in-process.
add_library(auv_fault_campaign STATIC campaign.cpp)
target_link_libraries(auv_fault_campaign PUBLIC auv_can_host)
target_compile_options(auv_fault_campaign PRIVATE -Wall -Wextra -Werror -Wshadow)

add_executable(auv_faults faults_main.cpp)
target_link_libraries(auv_faults PRIVATE auv_fault_campaign CLI11::CLI11)
target_compile_options(auv_faults PRIVATE -Wall -Wextra -Werror)
