// Heap guard for tests: inside a NoHeapScope, any call to malloc, calloc, realloc, free,
// operator new or operator delete aborts the test binary with a message. The wrappers are
// linked into every test binary (see tests/CMakeLists.txt), so "the core never allocates" is
// checked at run time on the real code paths, in Release builds too.
#pragma once

namespace auv::test {

class NoHeapScope {
 public:
  NoHeapScope();
  ~NoHeapScope();
  NoHeapScope(const NoHeapScope&) = delete;
  NoHeapScope& operator=(const NoHeapScope&) = delete;
};

// Number of allocations seen since the process started (outside and inside scopes).
unsigned long allocation_count();

}  // namespace auv::test
