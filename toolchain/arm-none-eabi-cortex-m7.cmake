# Cross toolchain for the vehicle computer: Cortex-M7 with the FPv5 FPU, bare metal,
# newlib-nano. Selected by the `cortex-m7` preset (CMakePresets.json): the double-precision FPU
# (fpv5-d16). arm-none-eabi-cortex-m7-sp.cmake sets AUV_M7_FPU=fpv5-sp-d16 (single-precision
# FPU only, doubles in software) for the `cortex-m7-float` preset.
set(CMAKE_SYSTEM_NAME Generic)
set(CMAKE_SYSTEM_PROCESSOR arm)

set(CMAKE_C_COMPILER arm-none-eabi-gcc)
set(CMAKE_CXX_COMPILER arm-none-eabi-g++)
set(CMAKE_ASM_COMPILER arm-none-eabi-gcc)
set(CMAKE_OBJCOPY arm-none-eabi-objcopy)
set(CMAKE_NM arm-none-eabi-nm)
set(CMAKE_SIZE arm-none-eabi-size)
# No OS to run a test executable on while configuring.
set(CMAKE_TRY_COMPILE_TARGET_TYPE STATIC_LIBRARY)

if(NOT DEFINED AUV_M7_FPU)
  set(AUV_M7_FPU fpv5-d16)
endif()
set(AUV_CPU_FLAGS "-mcpu=cortex-m7 -mfpu=${AUV_M7_FPU} -mfloat-abi=hard -mthumb")
# The MCU's memory sized for its fleet rather than the simulator's maxima (docs/targets.md):
# the CAN decoder holds a reassembly session per id VehicleApp listens to, not 40 for any
# traffic (firmware/protocol/transfer.hpp); at most 4 neighbours per vehicle and trajectories
# of at most the MPC horizon, 10 samples (firmware/core/config.hpp; the paper's ring has
# in-degree 1); routes of at most 4 waypoints (firmware/reference/path.hpp: every ControllerConfig copy holds
# the compiled segments).
# A configuration beyond them is refused at start-up, a longer trajectory message
# dropped as out of range.
set(AUV_MCU_DEFINES "-DAUV_CAN_VEHICLE_DECODER=1 -DAUV_MAX_NEIGHBOURS=4 -DAUV_MAX_HORIZON=10 -DAUV_MAX_WAYPOINTS=4 -DAUV_MAX_MISSION_FLEET=4")
# -fstack-usage: a .su file of frame sizes per object, for the static stack bound
# (tests/target/step_report.py). -fno-tree-loop-distribute-patterns: the solver's small zero
# fills and copies (Eigen vectors and 5x5 matrices) stay inline stores instead of calls of
# newlib-nano's byte-wise memset / memcpy (docs/targets.md, Budgets).
set(AUV_CODEGEN_FLAGS "-ffunction-sections -fdata-sections -fstack-usage -fno-tree-loop-distribute-patterns")
set(CMAKE_C_FLAGS_INIT "${AUV_CPU_FLAGS} ${AUV_MCU_DEFINES} ${AUV_CODEGEN_FLAGS}")
set(CMAKE_CXX_FLAGS_INIT "${AUV_CPU_FLAGS} ${AUV_MCU_DEFINES} ${AUV_CODEGEN_FLAGS}")
# Our own reset handler (no crt0); newlib-nano for libm; unused sections dropped.
set(CMAKE_EXE_LINKER_FLAGS_INIT
    "${AUV_CPU_FLAGS} -nostartfiles --specs=nano.specs --specs=nosys.specs -Wl,--gc-sections")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)
