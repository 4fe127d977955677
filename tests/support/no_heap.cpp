#include "tests/support/no_heap.hpp"

#include <unistd.h>

#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <new>

extern "C" {
void* __real_malloc(std::size_t);
void* __real_calloc(std::size_t, std::size_t);
void* __real_realloc(void*, std::size_t);
void __real_free(void*);
}

namespace {

volatile int g_depth = 0;
unsigned long g_count = 0;

[[noreturn]] void die(const char* what) {
  // write(2): no stdio, which could allocate.
  const char msg[] = "\n*** heap use inside NoHeapScope: ";
  (void)!write(2, msg, sizeof msg - 1);
  std::size_t n = 0;
  while (what[n] != '\0') ++n;
  (void)!write(2, what, n);
  (void)!write(2, " ***\n", 5);
  std::abort();
}

}  // namespace

extern "C" {
void* __wrap_malloc(std::size_t n) {
  if (g_depth > 0) die("malloc");
  ++g_count;
  return __real_malloc(n);
}
void* __wrap_calloc(std::size_t a, std::size_t b) {
  if (g_depth > 0) die("calloc");
  ++g_count;
  return __real_calloc(a, b);
}
void* __wrap_realloc(void* p, std::size_t n) {
  if (g_depth > 0) die("realloc");
  ++g_count;
  return __real_realloc(p, n);
}
void __wrap_free(void* p) {
  if (g_depth > 0 && p != nullptr) die("free");
  __real_free(p);
}
}

void* operator new(std::size_t n) {
  if (g_depth > 0) die("operator new");
  ++g_count;
  void* p = __real_malloc(n == 0 ? 1 : n);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t n) {
  return operator new(n);
}
void* operator new(std::size_t n, const std::nothrow_t&) noexcept {
  if (g_depth > 0) die("operator new(nothrow)");
  ++g_count;
  return __real_malloc(n == 0 ? 1 : n);
}
void* operator new[](std::size_t n, const std::nothrow_t& t) noexcept {
  return operator new(n, t);
}
void operator delete(void* p) noexcept {
  if (g_depth > 0 && p != nullptr) die("operator delete");
  __real_free(p);
}
void operator delete[](void* p) noexcept {
  operator delete(p);
}
void operator delete(void* p, std::size_t) noexcept {
  operator delete(p);
}
void operator delete[](void* p, std::size_t) noexcept {
  operator delete(p);
}

namespace auv::test {

NoHeapScope::NoHeapScope() {
  g_depth = g_depth + 1;
}
NoHeapScope::~NoHeapScope() {
  g_depth = g_depth - 1;
}
unsigned long allocation_count() {
  return g_count;
}

}  // namespace auv::test
