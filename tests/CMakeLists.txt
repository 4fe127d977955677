find_package(Catch2 REQUIRED)
include(Catch)

# Heap guard: every test binary links malloc/calloc/realloc/free wrapped and operator
# new/delete replaced, so that code run inside auv::test::NoHeapScope aborts on any allocation.
add_library(auv_no_heap STATIC support/no_heap.cpp)
target_include_directories(auv_no_heap PUBLIC ${PROJECT_SOURCE_DIR})
target_link_options(auv_no_heap INTERFACE
  -Wl,--wrap=malloc -Wl,--wrap=calloc -Wl,--wrap=realloc -Wl,--wrap=free)

# One executable per unit-test file (tests/unit/test_<area>.cpp), so areas stay independent.
file(GLOB AUV_UNIT_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/test_*.cpp)
foreach(src ${AUV_UNIT_TESTS})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE auv_sim auv_no_heap Catch2::Catch2WithMain)
  target_compile_options(${name} PRIVATE -Wall -Wextra -Werror)
  target_compile_definitions(${name} PRIVATE
    AUV_SOURCE_DIR="${PROJECT_SOURCE_DIR}" AUV_SIL_EXE="$<TARGET_FILE:auv_sil>")
  add_dependencies(${name} auv_sil)
  catch_discover_tests(${name} TEST_PREFIX "${name}:" PROPERTIES LABELS unit)
endforeach()

# Timing (Google Benchmark), tests/bench/.
if(AUV_BUILD_BENCH)
  add_subdirectory(bench)
endif()
