cmake_minimum_required(VERSION 3.20)
project(auv_formation VERSION 0.1.0 LANGUAGES C CXX)

# Scalar type of the controller core: double by default, float for single-precision FPUs.
option(AUV_REAL_FLOAT "Build the controller core with float instead of double" OFF)
# Host parts (HAL backends for Linux, simulator, tests, benchmarks). Off for the vehicle target.
option(AUV_BUILD_HOST "Build the host simulator, Linux HAL, tests and benchmarks" ON)
option(AUV_BUILD_BENCH "Build the Google Benchmark timing suite (tests/bench)" ON)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

# Eigen is header-only; locate it by path so the cross build (whose find root is the target
# sysroot) sees the same headers as the host build.
find_path(AUV_EIGEN3_INCLUDE_DIR Eigen/Core
  PATHS /usr/include/eigen3 /usr/local/include/eigen3
  NO_CMAKE_FIND_ROOT_PATH REQUIRED)
add_library(auv_eigen INTERFACE)
target_include_directories(auv_eigen SYSTEM INTERFACE ${AUV_EIGEN3_INCLUDE_DIR})
# Fixed-size types only: no Eigen code path may reach the heap or thread-safe statics.
# Products of fixed-size matrices up to 10x10 (scheme (b)'s 10-state OCP) stay on the
# coefficient-based path: the GEMM kernel would pull in malloc and static blocking caches.
target_compile_definitions(auv_eigen INTERFACE EIGEN_DONT_PARALLELIZE EIGEN_MPL2_ONLY
  EIGEN_GEMM_TO_COEFFBASED_THRESHOLD=64)

if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  enable_testing()  # the bare-metal image's symbol check and qemu self-test
endif()
add_subdirectory(firmware)
add_subdirectory(hal)
if(AUV_BUILD_HOST)
  enable_testing()
  add_subdirectory(sim_host)
  add_subdirectory(tests)
endif()
