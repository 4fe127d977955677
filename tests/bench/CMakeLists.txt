# Google Benchmark timing suite: one executable per tests/bench/bench_<area>.cpp. Not run by
# ctest (timings are not tests); figures go into docs/ with the exact command.
find_package(benchmark REQUIRED)
file(GLOB AUV_BENCHES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bench_*.cpp)
foreach(src ${AUV_BENCHES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE auv_sim benchmark::benchmark_main)
  if(TARGET auv_can_host)
    target_link_libraries(${name} PRIVATE auv_can_host)  # bench_can: protocol and app period
  endif()
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  target_compile_definitions(${name} PRIVATE AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endforeach()
