# The product: the heap-free controller core, plus the entry points for each target.

# Flags every firmware translation unit is built with (the design card's list and a few more).
add_library(auv_firmware_flags INTERFACE)
target_compile_options(auv_firmware_flags INTERFACE
  -Wall -Wextra -Werror -Wshadow -Wdouble-promotion -Wfloat-conversion -Wpedantic
  -Wnon-virtual-dtor -Wcast-align -Wmissing-declarations -Wundef
  -fno-exceptions -fno-rtti -fno-threadsafe-statics)

# The core: everything in firmware/ except the per-target entry points (linux/, baremetal/).
file(GLOB_RECURSE AUV_CORE_SOURCES CONFIGURE_DEPENDS
  ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
list(FILTER AUV_CORE_SOURCES EXCLUDE REGEX "/firmware/(linux|baremetal)/")

add_library(auv_core STATIC ${AUV_CORE_SOURCES})
target_include_directories(auv_core PUBLIC ${PROJECT_SOURCE_DIR})
# The flags are PRIVATE (host tools include the headers with their own flags); the scalar choice
# is PUBLIC because it changes every type in the headers.
target_link_libraries(auv_core PUBLIC auv_eigen PRIVATE auv_firmware_flags)
if(AUV_REAL_FLOAT)
  target_compile_definitions(auv_core PUBLIC AUV_REAL_FLOAT=1)
endif()

# The control schemes compiled in (firmware/control/scheme.hpp): "all", or a list of scheme
# names; backstepping (every scheme's fallback) is always in. PUBLIC: it changes the size of
# FormationController and VehicleApp.
set(AUV_SCHEMES "all" CACHE STRING
  "Schemes compiled into the firmware: all, or a ;-list of hierarchical_dlmpc, conventional_dlmpc, astasmc")
if(AUV_SCHEMES STREQUAL "all")
  set(auv_scheme_mask 15)
else()
  set(auv_scheme_mask 1)
  foreach(scheme IN LISTS AUV_SCHEMES)
    if(scheme STREQUAL "backstepping")
    elseif(scheme STREQUAL "hierarchical_dlmpc")
      math(EXPR auv_scheme_mask "${auv_scheme_mask} | 2")
    elseif(scheme STREQUAL "conventional_dlmpc")
      math(EXPR auv_scheme_mask "${auv_scheme_mask} | 4")
    elseif(scheme STREQUAL "astasmc")
      math(EXPR auv_scheme_mask "${auv_scheme_mask} | 8")
    else()
      message(FATAL_ERROR "AUV_SCHEMES: unknown scheme '${scheme}' (expected all, or a list of "
        "backstepping, hierarchical_dlmpc, conventional_dlmpc, astasmc)")
    endif()
  endforeach()
endif()
target_compile_definitions(auv_core PUBLIC AUV_SCHEME_MASK=${auv_scheme_mask})

if(CMAKE_SYSTEM_NAME STREQUAL "Generic")
  add_subdirectory(baremetal)
endif()

# The Linux entry point (auv_fw), host builds only.
if(AUV_BUILD_HOST)
  add_subdirectory(linux)
endif()
