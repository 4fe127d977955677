// The HAL bus contract as one conformance suite, run over every backend. The contract has two
// halves, each a sub-suite over one node and the medium it is attached to:
//   - transmit: what a node does with what it is given to send;
//   - receive:  what a node does with what the medium carries to it.
// A backend that puts (at least) two nodes on one bus joins the whole contract with a fixture
// and one line; the medium of each half is then the other node, so every clause is checked
// end to end (a frame sent on one node reaches the other):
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
// A backend that is one node with a medium of another kind (the bare-metal replay bus: a
// recorded source and a sink) joins each half on its own, with a fixture that gives the node
// and a view of its medium:
//
//   struct MyTxFixture {                        // using Bus, kFd, deadline() as above
//     Bus& tx();                                // the node that sends
//     bool heard(can::CanFrame* f, std::uint64_t deadline_us); // next frame on the medium
//   };
//   struct MyRxFixture {                        // using Bus, kFd, deadline(), stamp_floor()
//     Bus& rx();                                // the node that receives
//     void put(const can::CanFrame& f);         // the medium carries f to rx() now
//   };
//   AUV_BUS_TX_CONTRACT_TESTS(MyTxFixture, "my backend", "[hal]")
//   AUV_BUS_RX_CONTRACT_TESTS(MyRxFixture, "my backend", "[hal]")
//
// The fixture's constructor brings the bus up (and waits until both nodes hear each other);
// its destructor takes it down. What every backend must do:
//   transmit: a valid classic or FD frame is accepted and reaches the medium unchanged, in send
//             order, never back to the sender; an invalid length is refused with kError,
//             counted in stats().tx_error and reaches nothing; stats().tx counts what was sent;
//   receive:  a frame on the medium is received unchanged, in order, stamped with its receive
//             time; receive on an empty bus returns kTimeout (by the deadline); acceptance
//             filters (id & mask) pass only matching frames, no filters pass everything;
//             stats().rx counts what was received.
#pragma once

#include <catch2/catch.hpp>
#include <cstdint>
#include <cstring>
#include <type_traits>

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

// Classic and FD frames of every kind of length; the FD ones only where the backend carries FD.
template <class F>
struct DeliverySet {
  can::CanFrame frames[5] = {test_frame(0x101, 8, 10, false), test_frame(0x102, 0, 0, false),
                             test_frame(0x103, 64, 20, true), test_frame(0x104, 12, 30, true),
                             test_frame(0x105, 3, 40, false)};
  static bool carried(const can::CanFrame& f) { return !f.fd || F::kFd; }
};

inline void require_same_frame(const can::CanFrame& r, const can::CanFrame& f) {
  INFO("frame id " << f.id);
  REQUIRE(r.id == f.id);
  REQUIRE(r.fd == f.fd);
  REQUIRE(r.extended == f.extended);
  REQUIRE(r.len == f.len);
  REQUIRE(std::memcmp(r.data.data(), f.data.data(), f.len) == 0);
}

// --- transmit ----------------------------------------------------------------------------------

template <class F>
void sent_frames_reach_the_medium(F& fx) {
  const DeliverySet<F> set;
  std::size_t count = 0;
  for (const can::CanFrame& f : set.frames) {
    if (!set.carried(f)) continue;
    REQUIRE(fx.tx().send(f, fx.deadline(100000)) == hal::SendResult::kSent);
    ++count;
  }
  std::size_t got = 0;
  for (const can::CanFrame& f : set.frames) {
    if (!set.carried(f)) continue;
    can::CanFrame r;
    REQUIRE(fx.heard(&r, fx.deadline(1000000)));
    require_same_frame(r, f);
    ++got;
  }
  REQUIRE(got == count);
  can::CanFrame r;
  REQUIRE(fx.tx().receive(&r, fx.deadline(50000)) == hal::RecvResult::kTimeout);  // not echoed
  REQUIRE(!fx.heard(&r, fx.deadline(50000)));                                     // nothing extra
}

template <class F>
void invalid_lengths_refused(F& fx) {
  auto& a = fx.tx();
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
  REQUIRE(!fx.heard(&r, fx.deadline(50000)));
}

template <class F>
void transmit_statistics(F& fx) {
  const hal::BusStats a0 = fx.tx().stats();
  for (int k = 0; k < 10; ++k) {
    REQUIRE(fx.tx().send(test_frame(0x120, 8, static_cast<std::uint8_t>(k), false),
                         fx.deadline(100000)) == hal::SendResult::kSent);
  }
  for (int k = 0; k < 10; ++k) {
    can::CanFrame r;
    REQUIRE(fx.heard(&r, fx.deadline(1000000)));
    REQUIRE(r.data[0] == k);
  }
  REQUIRE(fx.tx().stats().tx == a0.tx + 10);
  REQUIRE(fx.tx().stats().tx_error == a0.tx_error);
}

// --- receive -----------------------------------------------------------------------------------

template <class F>
void medium_frames_received(F& fx) {
  const std::uint64_t floor = fx.stamp_floor();
  const DeliverySet<F> set;
  std::size_t count = 0;
  for (const can::CanFrame& f : set.frames) {
    if (!set.carried(f)) continue;
    fx.put(f);
    ++count;
  }
  std::size_t got = 0;
  for (const can::CanFrame& f : set.frames) {
    if (!set.carried(f)) continue;
    can::CanFrame r;
    REQUIRE(fx.rx().receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
    require_same_frame(r, f);
    REQUIRE(r.stamp_us >= floor);
    ++got;
  }
  REQUIRE(got == count);
  can::CanFrame r;
  REQUIRE(fx.rx().receive(&r, fx.deadline(50000)) == hal::RecvResult::kTimeout);  // nothing extra
}

template <class F>
void empty_bus_times_out(F& fx) {
  can::CanFrame r;
  REQUIRE(fx.rx().receive(&r, fx.deadline(20000)) == hal::RecvResult::kTimeout);
  REQUIRE(fx.rx().receive(&r, 0) == hal::RecvResult::kTimeout);
}

template <class F>
void filters(F& fx) {
  auto& b = fx.rx();
  const hal::CanFilter only_0x2x0[] = {{0x200, 0x70F}, {0x310, 0x7FF}};
  REQUIRE(b.set_filters(only_0x2x0, 2));
  for (std::uint32_t id : {0x100u, 0x200u, 0x201u, 0x2F0u, 0x310u, 0x311u}) {
    fx.put(test_frame(id, 1, 0, false));
  }
  for (std::uint32_t id : {0x200u, 0x2F0u, 0x310u}) {
    can::CanFrame r;
    REQUIRE(b.receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
    REQUIRE(r.id == id);
  }
  can::CanFrame r;
  REQUIRE(b.receive(&r, fx.deadline(50000)) == hal::RecvResult::kTimeout);
  REQUIRE(b.set_filters(nullptr, 0));  // no filters: everything passes again
  fx.put(test_frame(0x100, 1, 0, false));
  REQUIRE(b.receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
  REQUIRE(r.id == 0x100);
}

template <class F>
void receive_statistics(F& fx) {
  const hal::BusStats b0 = fx.rx().stats();
  for (int k = 0; k < 10; ++k) fx.put(test_frame(0x120, 8, static_cast<std::uint8_t>(k), false));
  for (int k = 0; k < 10; ++k) {
    can::CanFrame r;
    REQUIRE(fx.rx().receive(&r, fx.deadline(1000000)) == hal::RecvResult::kFrame);
    REQUIRE(r.data[0] == k);
  }
  REQUIRE(fx.rx().stats().rx == b0.rx + 10);
  REQUIRE(fx.rx().stats().rx_overflow == b0.rx_overflow);
  REQUIRE(fx.rx().stats().rx_error == b0.rx_error);
}

// --- the halves, one section a clause (Catch runs the test case once per section, so every
// clause gets a fresh fixture) ------------------------------------------------------------------

template <class F>
void transmit_contract(F& fx) {
  static_assert(hal::is_can_bus_v<std::remove_reference_t<decltype(fx.tx())>>,
                "the backend does not meet the HAL bus contract (hal/bus_contract.hpp)");
  SECTION("transmit: frames reach the medium unchanged, in order, not echoed") {
    sent_frames_reach_the_medium(fx);
  }
  SECTION("transmit: invalid lengths are refused and counted") {
    invalid_lengths_refused(fx);
  }
  SECTION("transmit: statistics") {
    transmit_statistics(fx);
  }
}

template <class F>
void receive_contract(F& fx) {
  static_assert(hal::is_can_bus_v<std::remove_reference_t<decltype(fx.rx())>>,
                "the backend does not meet the HAL bus contract (hal/bus_contract.hpp)");
  SECTION("receive: frames on the medium arrive unchanged, in order, stamped") {
    medium_frames_received(fx);
  }
  SECTION("receive: an empty bus times out") {
    empty_bus_times_out(fx);
  }
  SECTION("receive: acceptance filters") {
    filters(fx);
  }
  SECTION("receive: statistics") {
    receive_statistics(fx);
  }
}

// Two nodes of one bus as the node and medium of each half: node 0 sends, node 1 receives.
template <class F>
struct TwoNodes {
  using Bus = typename F::Bus;
  static constexpr bool kFd = F::kFd;
  F fx;
  Bus& tx() { return fx.node(0); }
  Bus& rx() { return fx.node(1); }
  bool heard(can::CanFrame* f, std::uint64_t deadline_us) {
    return fx.node(1).receive(f, deadline_us) == hal::RecvResult::kFrame;
  }
  void put(const can::CanFrame& f) {
    REQUIRE(fx.node(0).send(f, fx.deadline(100000)) == hal::SendResult::kSent);
  }
  std::uint64_t deadline(std::uint64_t us) { return fx.deadline(us); }
  std::uint64_t stamp_floor() { return fx.stamp_floor(); }
};

template <class F>
void bus_contract() {
  static_assert(hal::is_can_bus_v<typename F::Bus>,
                "the backend does not meet the HAL bus contract (hal/bus_contract.hpp)");
  TwoNodes<F> two;
  transmit_contract(two);
  receive_contract(two);
}

template <class F>
void transmit_only_contract() {
  F fx;
  transmit_contract(fx);
}

template <class F>
void receive_only_contract() {
  F fx;
  receive_contract(fx);
}

}  // namespace auv::hal_contract

#define AUV_BUS_CONTRACT_TESTS(Fixture, name, tags) \
  TEST_CASE("bus contract: " name, tags) {          \
    auv::hal_contract::bus_contract<Fixture>();     \
  }
#define AUV_BUS_TX_CONTRACT_TESTS(Fixture, name, tags)    \
  TEST_CASE("bus contract, transmit half: " name, tags) { \
    auv::hal_contract::transmit_only_contract<Fixture>(); \
  }
#define AUV_BUS_RX_CONTRACT_TESTS(Fixture, name, tags)   \
  TEST_CASE("bus contract, receive half: " name, tags) { \
    auv::hal_contract::receive_only_contract<Fixture>(); \
  }
