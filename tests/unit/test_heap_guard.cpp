// The heap guard itself: the no-heap proofs of the other tests hold only if an allocation
// inside NoHeapScope really aborts the process. Each case runs the allocation in a forked
// child and expects it to die by SIGABRT; outside a scope the same calls must work.
#include <sys/wait.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <csignal>
#include <cstdlib>
#include <memory>
#include <vector>

#include "tests/support/no_heap.hpp"

namespace {

// Runs `body` in a child process with stderr silenced; returns its wait status.
template <class Body>
int status_of_child(Body body) {
  const pid_t pid = fork();
  if (pid == 0) {
    std::FILE* null = std::freopen("/dev/null", "w", stderr);
    (void)null;
    body();
    std::_Exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return status;
}

bool aborted(int status) {
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGABRT;
}

// Opaque to the optimiser, so the allocations below are not elided.
void* volatile g_sink = nullptr;

}  // namespace

TEST_CASE("heap guard: malloc, calloc, realloc and free inside a scope abort") {
  REQUIRE(aborted(status_of_child([] {
    auv::test::NoHeapScope guard;
    g_sink = std::malloc(16);
  })));
  REQUIRE(aborted(status_of_child([] {
    auv::test::NoHeapScope guard;
    g_sink = std::calloc(4, 4);
  })));
  void* before = std::malloc(8);
  REQUIRE(aborted(status_of_child([before] {
    auv::test::NoHeapScope guard;
    g_sink = std::realloc(before, 64);
  })));
  REQUIRE(aborted(status_of_child([before] {
    auv::test::NoHeapScope guard;
    std::free(before);
  })));
  std::free(before);
}

TEST_CASE("heap guard: operator new and a growing std::vector inside a scope abort") {
  REQUIRE(aborted(status_of_child([] {
    auv::test::NoHeapScope guard;
    g_sink = new int(3);
  })));
  REQUIRE(aborted(status_of_child([] {
    std::vector<int> v;
    auv::test::NoHeapScope guard;
    v.push_back(1);
    g_sink = v.data();
  })));
}

TEST_CASE("heap guard: allocation outside a scope works and is counted") {
  const unsigned long n0 = auv::test::allocation_count();
  auto p = std::make_unique<int>(5);
  g_sink = p.get();
  REQUIRE(auv::test::allocation_count() > n0);
  { auv::test::NoHeapScope guard; }
  auto q = std::make_unique<int>(6);
  REQUIRE(*q == 6);
  // A child that stays inside the rules exits normally.
  const int ok = status_of_child([] {
    auv::test::NoHeapScope guard;
    volatile int x = 1;
    x = x + 1;
  });
  REQUIRE(WIFEXITED(ok));
  REQUIRE(WEXITSTATUS(ok) == 0);
}
