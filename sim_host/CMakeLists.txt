# Host simulator: the truth (plant, disturbance, sensors), scenarios, the lockstep SIL runner
# and the metrics. May use the heap; never linked into the vehicle firmware.
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)

file(GLOB_RECURSE AUV_SIM_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/plant/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/runner/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/metrics/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/output/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/compare/*.cpp)
add_library(auv_sim STATIC ${AUV_SIM_SOURCES})
target_link_libraries(auv_sim PUBLIC auv_core tomlplusplus::tomlplusplus)
target_compile_options(auv_sim PRIVATE -Wall -Wextra -Werror -Wshadow)

add_executable(auv_sil app/auv_sil_main.cpp)
target_link_libraries(auv_sil PRIVATE auv_sim CLI11::CLI11)
target_compile_options(auv_sil PRIVATE -Wall -Wextra -Werror)

# Figure 4: the observers compared on one scenario (docs/observer.md).
add_executable(auv_observers app/auv_observers_main.cpp)
target_link_libraries(auv_observers PRIVATE auv_sim CLI11::CLI11)
target_compile_options(auv_observers PRIVATE -Wall -Wextra -Werror)
target_compile_definitions(auv_observers PRIVATE AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# `auv_sil compare` finds scripts/plot_results.py in the source tree by default.
target_compile_definitions(auv_sil PRIVATE AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
