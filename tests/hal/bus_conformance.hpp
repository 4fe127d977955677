// The HAL bus contract as one conformance suite, run over every backend. A backend joins with a
// fixture that puts (at least) two nodes on one bus, and one line:
//
//   struct MyFixture {
//     using Bus = ...;                          // the backend's bus type (hal/bus_contract.hpp)
//     static constexpr bool kFd = true;         // the backend carries CAN FD frames
//     Bus& node(std::size_t k);                 // k = 0, 1: two nodes on the same bus
//     std::uint64_t deadline(std::uint64_t us); // an absolute deadline `us` from now
//     std::uint64_t stamp_floor();              // a lower bound of the stamps of frames sent now
//   };
//   AUV_BUS_CONTRACT_TESTS(MyFixture, "my backend", "[hal]")
//
// The fixture's constructor brings the bus up (and waits until both nodes hear each other);
// its destructor takes it down. What every backend must do:
//   - a valid classic or FD frame sent on one node reaches the other, unchanged, in send order,
//     stamped with its receive time; never back to the sender;
//   - receive on an empty bus returns kTimeout (by the deadline);
//   - acceptance filters (id & mask) pass only matching frames; no filters pass everything;
//   - an invalid length is refused with kError and counted in stats().tx_error;
//   - stats() counts what was sent and received.
#pragma once

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>

#include "hal/bus_contract.hpp"
#include "hal/can_bus.hpp"

namespace auv::hal_contract {

inline can::CanFrame test_frame(std::uint32_t id, std::uint8_t len, std::uint8_t fill, bool fd) {
  can::CanFrame f;
  f.id = id;
  f.fd = fd;
  f.len = len;
  for (std::size_t k = 0; k < len && k < f.data.size(); ++k) {
    f.data[k] = static_cast<std::uint8_t>(fill + k);
  }
  return f;
}

template <class F, class Bus = typename F::Bus>
void delivery(F& fx, Bus& a, Bus& b) {
  const std::uint64_t floor = fx.stamp_floor();
  const can::CanFrame sent[] = {test_frame(0x101, 8, 10, false), test_frame(0x102, 0, 0, false),
                                test_frame(0x103, 64, 20, true), test_frame(0x104, 12, 30, true),
                                test_frame(0x105, 3, 40, false)};
  std::size_t count = 0;
  for (const can::CanFrame& f : sent) {
    if (f.fd && !F::kFd) continue;
    REQUIRE(a.send(f, fx.deadline(100000)) == hal::SendResult::kSent);
    ++count;
  }
  std::size_t got = 0;
  for (const can::CanFrame& f : sent) {
    if (f.fd && !F::kFd) continue;
    can::CanFrame r;
    INFO("frame id " << f.id);
    REQUIRE(b.receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
    REQUIRE(r.id == f.id);
    REQUIRE(r.fd == f.fd);
    REQUIRE(r.extended == f.extended);
    REQUIRE(r.len == f.len);
    REQUIRE(std::memcmp(r.data.data(), f.data.data(), f.len) == 0);
    REQUIRE(r.stamp_us >= floor);
    ++got;
  }
  REQUIRE(got == count);
  can::CanFrame r;
  REQUIRE(a.receive(&r, fx.deadline(50000)) == hal::RecvResult::kTimeout);  // not echoed
  REQUIRE(b.receive(&r, fx.deadline(50000)) == hal::RecvResult::kTimeout);  // nothing extra
}

template <class F, class Bus = typename F::Bus>
void empty_bus_times_out(F& fx, Bus& a, Bus& b) {
  can::CanFrame r;
  REQUIRE(a.receive(&r, fx.deadline(20000)) == hal::RecvResult::kTimeout);
  REQUIRE(b.receive(&r, 0) == hal::RecvResult::kTimeout);
}

template <class F, class Bus = typename F::Bus>
void filters(F& fx, Bus& a, Bus& b) {
  const hal::CanFilter only_0x2x0[] = {{0x200, 0x70F}, {0x310, 0x7FF}};
  REQUIRE(b.set_filters(only_0x2x0, 2));
  for (std::uint32_t id : {0x100u, 0x200u, 0x201u, 0x2F0u, 0x310u, 0x311u}) {
    REQUIRE(a.send(test_frame(id, 1, 0, false), fx.deadline(100000)) == hal::SendResult::kSent);
  }
  for (std::uint32_t id : {0x200u, 0x2F0u, 0x310u}) {
    can::CanFrame r;
    REQUIRE(b.receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
    REQUIRE(r.id == id);
  }
  can::CanFrame r;
  REQUIRE(b.receive(&r, fx.deadline(50000)) == hal::RecvResult::kTimeout);
  REQUIRE(b.set_filters(nullptr, 0));  // no filters: everything passes again
  REQUIRE(a.send(test_frame(0x100, 1, 0, false), fx.deadline(100000)) == hal::SendResult::kSent);
  REQUIRE(b.receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
  REQUIRE(r.id == 0x100);
}

template <class F, class Bus = typename F::Bus>
void invalid_lengths_refused(F& fx, Bus& a, Bus& b) {
  const hal::BusStats before = a.stats();
  REQUIRE(a.send(test_frame(0x100, 9, 0, false), fx.deadline(100000)) == hal::SendResult::kError);
  std::uint64_t refused = 1;
  if (F::kFd) {
    REQUIRE(a.send(test_frame(0x100, 9, 0, true), fx.deadline(100000)) == hal::SendResult::kError);
    REQUIRE(a.send(test_frame(0x100, 65, 0, true), fx.deadline(100000)) == hal::SendResult::kError);
    refused += 2;
  }
  REQUIRE(a.stats().tx_error == before.tx_error + refused);
  REQUIRE(a.stats().tx == before.tx);
  can::CanFrame r;
  REQUIRE(b.receive(&r, fx.deadline(50000)) == hal::RecvResult::kTimeout);
}

template <class F, class Bus = typename F::Bus>
void statistics(F& fx, Bus& a, Bus& b) {
  const hal::BusStats a0 = a.stats(), b0 = b.stats();
  for (int k = 0; k < 10; ++k) {
    REQUIRE(a.send(test_frame(0x120, 8, static_cast<std::uint8_t>(k), false),
                   fx.deadline(100000)) == hal::SendResult::kSent);
  }
  for (int k = 0; k < 10; ++k) {
    can::CanFrame r;
    REQUIRE(b.receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
    REQUIRE(r.data[0] == k);
  }
  REQUIRE(a.stats().tx == a0.tx + 10);
  REQUIRE(b.stats().rx == b0.rx + 10);
  REQUIRE(b.stats().rx_overflow == b0.rx_overflow);
}

// Every clause of the contract, one section each (Catch runs the test case once per section,
// so every clause gets a fresh fixture).
template <class F>
void bus_contract() {
  static_assert(hal::is_can_bus_v<typename F::Bus>,
                "the backend does not meet the HAL bus contract (hal/bus_contract.hpp)");
  F fx;
  auto& a = fx.node(0);
  auto& b = fx.node(1);
  SECTION("frames reach the other node unchanged, in order") {
    delivery(fx, a, b);
  }
  SECTION("an empty bus times out") {
    empty_bus_times_out(fx, a, b);
  }
  SECTION("acceptance filters") {
    filters(fx, a, b);
  }
  SECTION("invalid lengths are refused and counted") {
    invalid_lengths_refused(fx, a, b);
  }
  SECTION("statistics") {
    statistics(fx, a, b);
  }
}

}  // namespace auv::hal_contract

#define AUV_BUS_CONTRACT_TESTS(Fixture, name, tags) \
  TEST_CASE("bus contract: " name, tags) {          \
    auv::hal_contract::bus_contract<Fixture>();     \
  }
