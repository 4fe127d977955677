// Reset handler and vector table for the Cortex-M7 target: copy .data, clear .bss, paint the
// stack, enable the FPU, run static constructors, call main, report the exit code
// (semihosting on qemu).
#include <cstdint>

#include "firmware/baremetal/semihosting.hpp"
#include "firmware/baremetal/stack_paint.hpp"

extern "C" {
extern std::uint32_t _data_load, _data_start, _data_end, _bss_start, _bss_end, _stack_bottom,
    _stack_top;
extern void (*__init_array_start[])();
extern void (*__init_array_end[])();
int firmware_main();
void reset_handler();
void default_handler();
}

namespace {
using Handler = void (*)();
}

// Initial stack pointer, reset, NMI, HardFault, MemManage, BusFault, UsageFault.
extern "C" __attribute__((section(".vectors"), used))
const Handler g_vectors[7] = {reinterpret_cast<Handler>(&_stack_top),
                              reset_handler,
                              default_handler,
                              default_handler,
                              default_handler,
                              default_handler,
                              default_handler};

extern "C" void default_handler() {
  auv::baremetal::semihost_exit(99);
}

namespace auv::baremetal {

// Paints from the bottom of the stack up to 64 bytes below the current stack pointer (the
// caller's frame and this function's stay intact).
void paint_stack() {
  std::uint32_t* sp;
  __asm volatile("mov %0, sp" : "=r"(sp));
  for (std::uint32_t* p = &_stack_bottom; p < sp - 16; ++p) *p = kStackPaint;
}

std::uint32_t stack_high_water_bytes() {
  const std::uint32_t* p = &_stack_bottom;
  while (p < &_stack_top && *p == kStackPaint) ++p;
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&_stack_top) -
                                    reinterpret_cast<std::uintptr_t>(p));
}

std::uint32_t stack_reserved_bytes() {
  return static_cast<std::uint32_t>(reinterpret_cast<std::uintptr_t>(&_stack_top) -
                                    reinterpret_cast<std::uintptr_t>(&_stack_bottom));
}

}  // namespace auv::baremetal

extern "C" void reset_handler() {
  std::uint32_t* src = &_data_load;
  for (std::uint32_t* dst = &_data_start; dst < &_data_end;) *dst++ = *src++;
  for (std::uint32_t* dst = &_bss_start; dst < &_bss_end;) *dst++ = 0;
  auv::baremetal::paint_stack();
  // CPACR: full access to CP10 and CP11 (the FPU) before the first floating-point instruction.
  volatile std::uint32_t* const cpacr = reinterpret_cast<volatile std::uint32_t*>(0xE000ED88u);
  *cpacr = *cpacr | (0xFu << 20);
  __asm volatile("dsb\n isb" ::: "memory");
  for (void (**f)() = __init_array_start; f < __init_array_end; ++f) (*f)();
  auv::baremetal::semihost_exit(firmware_main());
}
