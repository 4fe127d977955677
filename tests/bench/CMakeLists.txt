# Timing suite (Google Benchmark): one executable per tests/bench/bench_<area>.cpp. Not run by
# ctest (no timed tests); the figures go into docs/ with the exact command.
find_package(benchmark REQUIRED)
file(GLOB AUV_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${AUV_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE auv_core benchmark::benchmark_main)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
endforeach()
