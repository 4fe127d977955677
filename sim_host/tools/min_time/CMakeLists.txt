# The in-box limit (min_time.hpp): offline minimum-time OCP per vehicle, solved with IPOPT.
# Host-only, double builds only (IPOPT is double), built when pkg-config finds ipopt.
find_package(PkgConfig)
if(PkgConfig_FOUND AND NOT AUV_REAL_FLOAT)
  pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)
endif()
if(IPOPT_FOUND)
  add_library(auv_min_time_lib STATIC min_time.cpp)
  target_link_libraries(auv_min_time_lib PUBLIC auv_sim PkgConfig::IPOPT)
  target_compile_options(auv_min_time_lib PRIVATE -Wall -Wextra -Werror -Wshadow)
  add_executable(auv_min_time min_time_main.cpp)
  target_link_libraries(auv_min_time PRIVATE auv_min_time_lib CLI11::CLI11)
  target_compile_options(auv_min_time PRIVATE -Wall -Wextra -Werror)
endif()
