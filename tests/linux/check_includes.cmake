# cmake -DSOURCE_DIR=... -P check_includes.cmake: no file under firmware/ or hal/ includes a
# sim_host/ header; no file under hal/ includes a firmware/ header (the HAL owns its types).
cmake_minimum_required(VERSION 3.20)
file(GLOB_RECURSE product LIST_DIRECTORIES false
  ${SOURCE_DIR}/firmware/*.hpp ${SOURCE_DIR}/firmware/*.cpp ${SOURCE_DIR}/firmware/*.h
  ${SOURCE_DIR}/firmware/*.c ${SOURCE_DIR}/hal/*.hpp ${SOURCE_DIR}/hal/*.cpp ${SOURCE_DIR}/hal/*.h
  ${SOURCE_DIR}/hal/*.c)
list(LENGTH product n)
if(n LESS 50)
  message(FATAL_ERROR "found only ${n} files under ${SOURCE_DIR}/firmware and hal")
endif()
set(bad "")
foreach(f ${product})
  file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]sim_host/")
  if(lines)
    list(APPEND bad "${f}: ${lines}")
  endif()
  if(f MATCHES "^${SOURCE_DIR}/hal/")
    file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*[\"<]firmware/")
    if(lines)
      list(APPEND bad "${f}: ${lines}")
    endif()
  endif()
endforeach()
if(bad)
  string(REPLACE ";" "\n  " bad "${bad}")
  message(FATAL_ERROR "dependencies must run sim_host -> firmware -> hal:\n  ${bad}")
endif()
message(STATUS "${n} files under firmware/ and hal/: none includes sim_host/, hal/ includes no firmware/")
