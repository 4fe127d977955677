find_package(Catch2 REQUIRED)
include(Catch)

# Heap guard: every test binary links malloc/calloc/realloc/free wrapped and operator
# new/delete replaced, so that code run inside auv::test::NoHeapScope aborts on any allocation.
# An OBJECT library: its object file is part of every link, whatever the optimisation level
# (from a static archive the linker would pull it only if an earlier object needed it).
add_library(auv_no_heap OBJECT support/no_heap.cpp)
target_include_directories(auv_no_heap PUBLIC ${PROJECT_SOURCE_DIR})
target_compile_options(auv_no_heap PRIVATE -Wall -Wextra -Werror)
target_link_options(auv_no_heap INTERFACE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=free)

# Catch2 and Eigen are most of a test file's compile time (≈ 7 s and 7 s of each file's
# compile on the 2-core CI machine, 36 files per preset): compiled once into a precompiled
# header every unit test reuses. Same flags as the tests; a test whose definitions made the
# header invalid would still build (GCC then includes the headers as text).
add_library(auv_test_pch OBJECT support/pch_anchor.cpp)
target_link_libraries(auv_test_pch PRIVATE auv_eigen Catch2::Catch2)
target_compile_options(auv_test_pch PRIVATE -Wall -Wextra -Werror)
target_precompile_headers(auv_test_pch PRIVATE <catch2/catch.hpp> <Eigen/Core> <Eigen/LU>)

# What each unit test links: the smallest library that holds the code it tests. A test not
# listed links the whole host stack (auv_can_host).
set(AUV_TEST_LIBS_test_angles auv_core)
set(AUV_TEST_LIBS_test_model auv_core)
set(AUV_TEST_LIBS_test_reference auv_core)
set(AUV_TEST_LIBS_test_path auv_core)
set(AUV_TEST_LIBS_test_offset_schedule auv_core)
set(AUV_TEST_LIBS_test_mission_upload auv_core)
set(AUV_TEST_LIBS_test_virtual_laws auv_core)
set(AUV_TEST_LIBS_test_hal auv_hal_linux auv_canhub_server)
set(AUV_TEST_LIBS_test_protocol auv_dbc)
set(AUV_TEST_LIBS_test_bus_replay auv_hal)
set(AUV_TEST_LIBS_test_faults auv_fault_campaign)
foreach(t astasmc cli closed_loop compare conventional_dlmpc dlmpc harder_sea heap_guard observer
          paper_config plant scenario mission_scenario in_box_limit)
  set(AUV_TEST_LIBS_test_${t} auv_sim)
endforeach()
# Tests that run the auv_sil executable.
set(AUV_TESTS_USING_SIL_EXE test_cli test_observer test_scenario)

# One executable per test file (tests/unit/test_<area>.cpp; tests/hal/test_bus_<backend>.cpp for
# a HAL backend built apart from the Linux ones), so areas stay independent.
file(GLOB AUV_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp
     ${CMAKE_CURRENT_SOURCE_DIR}/hal/test_*.cpp)
foreach(src ${AUV_UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  if(DEFINED AUV_TEST_LIBS_${name})
    set(libs ${AUV_TEST_LIBS_${name}})
  else()
    set(libs auv_can_host)
  endif()
  target_link_libraries(${name} PRIVATE ${libs} auv_no_heap Catch2::Catch2WithMain)
  # The Linux vehicle loop's pieces and the configuration file reader.
  target_link_libraries(${name} PRIVATE auv_linux_rt)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  target_precompile_headers(${name} REUSE_FROM auv_test_pch)
  target_compile_definitions(${name} PRIVATE AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  if(NOT DEFINED AUV_TEST_LIBS_${name} OR name IN_LIST AUV_TESTS_USING_SIL_EXE)
    target_compile_definitions(${name} PRIVATE AUV_SIL_EXE="$<TARGET_FILE:auv_sil>")
    add_dependencies(${name} auv_sil)
  endif()
  # --warn NoTests: a test whose name the discovery split (a ';' in a Catch2 name is a CMake list
  # separator) matches no case and must fail, not pass having run nothing.
  catch_discover_tests(${name} TEST_PREFIX "${name}:" EXTRA_ARGS --warn NoTests PROPERTIES LABELS
                       unit)
endforeach()

# auv_can_sil refuses a bad --inject argument with a message (no uncaught exception).
foreach(spec "x@123#00" "@123#00" "nan@123#00" "-1@123#00" "1@12345")
  string(MAKE_C_IDENTIFIER "${spec}" tag)
  add_test(NAME cli:can_sil_bad_inject_${tag}
    COMMAND auv_can_sil -s ${PROJECT_SOURCE_DIR}/sim_host/scenarios/paper.toml --duration 1 -q
            --inject ${spec})
  set_tests_properties(cli:can_sil_bad_inject_${tag} PROPERTIES
    PASS_REGULAR_EXPRESSION "error: --inject [^ ]+: expected T@FRAME")
endforeach()

# Multi-process SIL over CAN on the userspace bus: works on kernels without CAN.
# (The SocketCAN variant runs inside the VM: scripts/vcan_vm/run.sh.)
add_test(NAME can_sil_multiprocess_hub_fd
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/can/multiprocess_sil.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} hub:ctest_fd_${AUV_REAL_FLOAT})
add_test(NAME can_sil_multiprocess_hub_classic
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/can/multiprocess_sil.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} hub:ctest_classic_${AUV_REAL_FLOAT} --classic)
set_tests_properties(can_sil_multiprocess_hub_fd can_sil_multiprocess_hub_classic
  PROPERTIES LABELS "can;multiprocess" TIMEOUT 120)
# A mission uploaded over CAN between processes gives the in-process closed loop.
add_test(NAME can_sil_mission_upload_hub
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/can/mission_sil.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} hub:ctest_mission_${AUV_REAL_FLOAT})
set_tests_properties(can_sil_mission_upload_hub PROPERTIES LABELS "can;multiprocess" TIMEOUT 180)
# Node faults between processes: killed, stopped, restarted, and a firmware hung from outside.
add_test(NAME can_sil_node_faults_hub
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/can/node_faults_sil.sh ${PROJECT_BINARY_DIR}
          ${PROJECT_SOURCE_DIR} ctest_nodes_${AUV_REAL_FLOAT})
set_tests_properties(can_sil_node_faults_hub PROPERTIES LABELS "can;multiprocess" TIMEOUT 120)

# The vehicle program: link line, include direction, refusals, lifecycle (tests/linux/).
add_subdirectory(linux)

# The same multi-process SIL over real SocketCAN (vcan0) in a qemu VM booting Debian's stock
# kernel, plus can-utils checks (scripts/vcan_vm/). Needs qemu-system-x86, busybox-static, cpio
# and apt access to linux-image-*-amd64; 30-60 s. Off by default: -DAUV_VCAN_VM_TEST=ON.
option(AUV_VCAN_VM_TEST "Register the vcan0-in-a-VM test (scripts/vcan_vm/run.sh)" OFF)
if(AUV_VCAN_VM_TEST)
  add_test(NAME can_sil_vcan_vm
    COMMAND bash ${PROJECT_SOURCE_DIR}/scripts/vcan_vm/run.sh
            --workdir ${PROJECT_BINARY_DIR}/vcan_vm --
            bash scripts/vcan_vm/guest_check.sh ${PROJECT_BINARY_DIR}
    WORKING_DIRECTORY ${PROJECT_SOURCE_DIR})
  set_tests_properties(can_sil_vcan_vm PROPERTIES LABELS "can;vm" TIMEOUT 900)
endif()

# IPOPT cross-check of the DLMPC solver: test-only dependency, double builds only.
find_package(PkgConfig)
if(PkgConfig_FOUND AND NOT AUV_REAL_FLOAT)
  pkg_check_modules(IPOPT IMPORTED_TARGET ipopt)
  if(IPOPT_FOUND)
    add_executable(test_ipopt_agreement ipopt/test_ipopt_agreement.cpp)
    target_link_libraries(test_ipopt_agreement PRIVATE auv_sim auv_no_heap Catch2::Catch2WithMain
                          PkgConfig::IPOPT)
    target_compile_definitions(test_ipopt_agreement PRIVATE AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
    # One ctest entry per layer: the two IPOPT sweeps run in parallel under ctest -j.
    catch_discover_tests(test_ipopt_agreement TEST_PREFIX "test_ipopt_agreement:"
                         EXTRA_ARGS --warn NoTests PROPERTIES LABELS ipopt)
  endif()
endif()
# The in-box limit (sim_host/tools/min_time), on a small case.
if(TARGET auv_min_time_lib)
  add_executable(test_min_time ipopt/test_min_time.cpp)
  target_link_libraries(test_min_time PRIVATE auv_min_time_lib Catch2::Catch2WithMain)
  target_compile_options(test_min_time PRIVATE -Wall -Wextra -Werror)
  target_compile_definitions(test_min_time PRIVATE AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_test(NAME test_min_time COMMAND test_min_time)
  set_tests_properties(test_min_time PROPERTIES LABELS ipopt)
endif()

# libFuzzer targets (tests/fuzz), clang only: cmake --preset host-fuzz.
option(AUV_BUILD_FUZZ "Build the libFuzzer targets in tests/fuzz (clang)" OFF)
if(AUV_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# Timing suite (Google Benchmark), not part of ctest: figures go to docs/ (tests/bench/).
if(AUV_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# Float against double for scheme (a): needs a float build's auv_sil, e.g.
#   cmake -B build -DAUV_FLOAT_COMPARE_DIR=$PWD/build-float   (after building build-float)
set(AUV_FLOAT_COMPARE_DIR "" CACHE PATH "Float build directory for the float/double agreement test")
if(AUV_FLOAT_COMPARE_DIR AND NOT AUV_REAL_FLOAT)
  add_test(NAME float_double_agreement
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/scripts/compare_float_double.py
            $<TARGET_FILE:auv_sil> ${AUV_FLOAT_COMPARE_DIR}/sim_host/auv_sil
            ${PROJECT_SOURCE_DIR}/sim_host/scenarios/paper_dlmpc.toml
            ${CMAKE_CURRENT_BINARY_DIR}/float_double)
  set_tests_properties(float_double_agreement PROPERTIES LABELS float)
endif()
