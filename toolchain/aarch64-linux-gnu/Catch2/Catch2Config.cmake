# Catch2 2.x for the arm64 cross build: the single header from the host's catch2 package
# (architecture-independent) and its main() compiled for the target, since Debian's
# libCatch2WithMain.a is built for the host. catch_discover_tests runs the test binaries
# through CMAKE_CROSSCOMPILING_EMULATOR.
if(NOT TARGET Catch2::Catch2WithMain)
  find_path(AUV_CATCH2_INCLUDE_DIR catch2/catch.hpp PATHS /usr/include NO_CMAKE_FIND_ROOT_PATH REQUIRED)
  add_library(Catch2::Catch2 INTERFACE IMPORTED)
  set_target_properties(Catch2::Catch2 PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${AUV_CATCH2_INCLUDE_DIR}")
  set(_auv_catch_main ${CMAKE_BINARY_DIR}/auv_catch2_main.cpp)
  file(WRITE ${_auv_catch_main} "#define CATCH_CONFIG_MAIN\n#include <catch2/catch.hpp>\n")
  add_library(auv_catch2_main STATIC ${_auv_catch_main})
  target_link_libraries(auv_catch2_main PUBLIC Catch2::Catch2)
  add_library(Catch2::Catch2WithMain ALIAS auv_catch2_main)
endif()
# include(Catch) finds Catch.cmake (catch_discover_tests) in the host package.
list(APPEND CMAKE_MODULE_PATH /usr/lib/cmake/Catch2)
set(Catch2_FOUND TRUE)
