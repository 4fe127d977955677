# Host simulator: the truth (plant, disturbance, sensors), scenarios, the lockstep SIL runner
# and the metrics. May use the heap; never linked into the vehicle firmware.
find_package(tomlplusplus REQUIRED)
find_package(CLI11 REQUIRED)

file(GLOB_RECURSE AUV_SIM_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/plant/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/scenario/*.cpp
  ${CMAKE_CURRENT_SOURCE_DIR}/faults/fault_plan.cpp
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

# End-to-end checks of the command line: bad scheme names are rejected with the
# field and the known names; a small Monte Carlo campaign runs in parallel processes and merges.
if(AUV_BUILD_HOST)
  set(AUV_SCENARIOS ${CMAKE_CURRENT_SOURCE_DIR}/scenarios)
  add_test(NAME cli:run_unknown_scheme
    COMMAND auv_sil run -s ${AUV_SCENARIOS}/paper.toml --scheme fancy_mpc -o ${CMAKE_BINARY_DIR}/cli_out)
  set_tests_properties(cli:run_unknown_scheme PROPERTIES
    PASS_REGULAR_EXPRESSION "field 'scenario.scheme': unknown scheme \"fancy_mpc\"; expected one of: backstepping, hierarchical_dlmpc, conventional_dlmpc, astasmc")
  add_test(NAME cli:compare_unknown_scheme
    COMMAND auv_sil compare -s ${AUV_SCENARIOS}/paper.toml --schemes fancy_mpc --no-plots)
  set_tests_properties(cli:compare_unknown_scheme PROPERTIES
    PASS_REGULAR_EXPRESSION "--schemes: unknown scheme \"fancy_mpc\"")
  add_test(NAME cli:montecarlo
    COMMAND auv_sil montecarlo -s ${AUV_SCENARIOS}/harder_sea.toml --seeds 3 -j 2 --duration 20
            --only c,backstepping --folder ${CMAKE_BINARY_DIR}/cli_mc -q)
  set_tests_properties(cli:montecarlo PROPERTIES FIXTURES_SETUP cli_mc)
  add_test(NAME cli:merge COMMAND auv_sil merge ${CMAKE_BINARY_DIR}/cli_mc)
  set_tests_properties(cli:merge PROPERTIES FIXTURES_REQUIRED cli_mc
    PASS_REGULAR_EXPRESSION "Monte Carlo over 3 seeds")
endif()

add_subdirectory(can_sil)
add_subdirectory(faults)

# Host tools: the DBC generator (from the firmware's message catalogue) and the userspace CAN hub.
add_subdirectory(tools)
