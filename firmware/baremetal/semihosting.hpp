// Minimal Arm semihosting (no newlib stdio, which would allocate): print a string and exit
// with a status code. Under qemu -semihosting these reach the host's stdout and exit code.
#pragma once

#include <cstdint>

namespace auv::baremetal {

inline int semihost_call(int op, const void* arg) {
  register int r0 __asm("r0") = op;
  register const void* r1 __asm("r1") = arg;
  __asm volatile("bkpt 0xAB" : "+r"(r0) : "r"(r1) : "memory");
  return r0;
}

inline void semihost_print(const char* s) {
  semihost_call(0x04, s);
}  // SYS_WRITE0

[[noreturn]] inline void semihost_exit(int code) {
  // SYS_EXIT_EXTENDED (0x20) with ADP_Stopped_ApplicationExit and the status code.
  const std::uint32_t block[2] = {0x20026u, static_cast<std::uint32_t>(code)};
  semihost_call(0x20, block);
  for (;;) {
  }
}

// Formats a non-negative integer into buf (at least 12 chars); returns buf.
inline char* format_uint(std::uint32_t v, char* buf) {
  char tmp[12];
  int n = 0;
  do {
    tmp[n++] = static_cast<char>('0' + v % 10);
    v /= 10;
  } while (v != 0 && n < 11);
  for (int i = 0; i < n; ++i) buf[i] = tmp[n - 1 - i];
  buf[n] = '\0';
  return buf;
}

}  // namespace auv::baremetal

// The image's application entry, called by the reset handler (C++ forbids calling main).
extern "C" int firmware_main();
