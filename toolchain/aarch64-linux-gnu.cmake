# Cross toolchain for an arm64 Linux vehicle computer (Raspberry Pi 4/5, Jetson class):
# Debian's g++-aarch64-linux-gnu, glibc from libc6-dev-arm64-cross. Selected by the
# `linux-arm64` preset (CMakePresets.json). Tests and tools run under qemu user emulation
# (qemu-user: qemu-aarch64 with the cross sysroot as its library prefix).
set(CMAKE_SYSTEM_NAME Linux)
set(CMAKE_SYSTEM_PROCESSOR aarch64)

set(CMAKE_C_COMPILER aarch64-linux-gnu-gcc)
set(CMAKE_CXX_COMPILER aarch64-linux-gnu-g++)
set(AUV_AARCH64_SYSROOT /usr/aarch64-linux-gnu)
set(CMAKE_FIND_ROOT_PATH ${AUV_AARCH64_SYSROOT})
set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L ${AUV_AARCH64_SYSROOT})

# libstdc++ and libgcc linked in: the binaries need only the vehicle's libc6 (the package's
# one dependency), whatever g++ the vehicle's distribution ships.
set(CMAKE_EXE_LINKER_FLAGS_INIT "-static-libstdc++ -static-libgcc")

set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE ONLY)

# Header-only dependencies are architecture-independent: use the host's headers through small
# package files instead of arm64 builds of their libraries (no multiarch needed):
#   toml++ in header-only mode (Debian's package builds it as a shared library),
#   Catch2 2.x's main compiled here for arm64 (Debian's libCatch2WithMain.a is amd64),
#   CLI11 (header-only, arch: all).
set(tomlplusplus_DIR ${CMAKE_CURRENT_LIST_DIR}/aarch64-linux-gnu/tomlplusplus)
set(Catch2_DIR ${CMAKE_CURRENT_LIST_DIR}/aarch64-linux-gnu/Catch2)
set(CLI11_DIR /usr/share/cmake/CLI11)
# pkg-config must not find the host's (amd64) libraries, e.g. IPOPT for the cross-check test.
set(ENV{PKG_CONFIG_LIBDIR} ${AUV_AARCH64_SYSROOT}/lib/pkgconfig)
