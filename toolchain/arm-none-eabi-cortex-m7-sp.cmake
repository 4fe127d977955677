# Cortex-M7 whose FPU has single precision only (FPv5-SP-D16, e.g. STM32F7x5/F7x6): float
# arithmetic in hardware, any double operation becomes a libgcc call. Used with AUV_REAL_FLOAT
# by the `cortex-m7-float` preset.
set(AUV_M7_FPU fpv5-sp-d16)
include(${CMAKE_CURRENT_LIST_DIR}/arm-none-eabi-cortex-m7.cmake)
