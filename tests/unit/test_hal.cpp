// HAL backends: the bus contract (tests/hal/bus_conformance.hpp) over the in-memory bus, the
// userspace hub bus (real sockets between threads) and SocketCAN (hidden tag [socketcan]: run
// where vcan0 exists, e.g. scripts/vcan_vm/guest_check.sh), the clock contract, and what is
// particular to each backend.
#include <errno.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <catch2/catch.hpp>
#include <cstring>
#include <thread>

#include "hal/bus_contract.hpp"
#include "hal/clock.hpp"
#include "hal/linux/hub_bus.hpp"
#include "hal/linux/linux_clock.hpp"
#include "hal/linux/socketcan_bus.hpp"
#include "hal/mem/mem_bus.hpp"
#include "sim_host/tools/can_hub/hub_server.hpp"
#include "tests/hal/bus_conformance.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;
using namespace auv::hal;

namespace {

can::CanFrame frame(std::uint32_t id, std::uint8_t len, std::uint8_t fill, bool fd = true) {
  can::CanFrame f;
  f.id = id;
  f.fd = fd;
  f.len = len;
  for (std::size_t k = 0; k < len; ++k) f.data[k] = static_cast<std::uint8_t>(fill + k);
  return f;
}

std::uint64_t now() {
  return MonotonicClock{}.now_us();
}

// Two ports of an in-memory bus whose owner has set its time to 1000 us.
struct MemFixture {
  using Bus = MemBus<2, 64>::Port;
  static constexpr bool kFd = true;
  MemFixture() : bus(std::make_unique<MemBus<2, 64>>()) { bus->set_time(1000); }
  Bus& node(std::size_t k) { return bus->port(k); }
  std::uint64_t deadline(std::uint64_t) { return 0; }  // single-threaded: nothing to wait for
  std::uint64_t stamp_floor() { return 1000; }
  std::unique_ptr<MemBus<2, 64>> bus;
};

// Two clients of a hub served by a thread; up once each client has heard the other.
struct HubFixture {
  using Bus = HubBus;
  static constexpr bool kFd = true;
  HubFixture() : name("test_hal_contract_" + std::to_string(getpid())) {
    hub = std::thread([this] { tools::run_hub(name, &stop, false); });
    REQUIRE(a.open(name, now() + 2000000));
    REQUIRE(b.open(name, now() + 2000000));
    // The hub accepts asynchronously: ping both ways until heard, then drain the extra pings.
    for (HubBus* from : {&a, &b}) {
      HubBus* to = from == &a ? &b : &a;
      bool heard = false;
      for (int tries = 0; tries < 200 && !heard; ++tries) {
        REQUIRE(from->send(frame(0x7FF, 0, 0), now() + 100000) == SendResult::kSent);
        can::CanFrame ping;
        heard = to->receive(&ping, now() + 20000) == RecvResult::kFrame;
      }
      REQUIRE(heard);
    }
    for (HubBus* x : {&a, &b}) {
      can::CanFrame ping;
      while (x->receive(&ping, now() + 50000) == RecvResult::kFrame) {
      }
    }
  }
  ~HubFixture() {
    a.close();
    b.close();
    stop = true;
    hub.join();
  }
  Bus& node(std::size_t k) { return k == 0 ? a : b; }
  std::uint64_t deadline(std::uint64_t us) { return now() + us; }
  std::uint64_t stamp_floor() { return realtime_us() - 5000000; }  // CLOCK_REALTIME stamps
  std::string name;
  volatile bool stop = false;
  std::thread hub;
  HubBus a, b;
};

// Two sockets on vcan0 (the kernel loops frames back to the other sockets of the host).
struct SocketCanFixture {
  using Bus = SocketCanBus;
  static constexpr bool kFd = true;
  SocketCanFixture() {
    INFO(a.error());
    REQUIRE(a.open("vcan0"));
    REQUIRE(b.open("vcan0"));
  }
  Bus& node(std::size_t k) { return k == 0 ? a : b; }
  std::uint64_t deadline(std::uint64_t us) { return now() + us; }
  std::uint64_t stamp_floor() { return realtime_us() - 5000000; }
  SocketCanBus a, b;
};

}  // namespace

AUV_BUS_CONTRACT_TESTS(MemFixture, "in-memory", "[hal]")
AUV_BUS_CONTRACT_TESTS(HubFixture, "userspace hub", "[hal]")
AUV_BUS_CONTRACT_TESTS(SocketCanFixture, "SocketCAN vcan0", "[.][socketcan]")

// The contract's traits accept every backend and refuse what is not one.
static_assert(is_can_bus_v<MemBus<2, 4>::Port> && is_can_bus_v<HubBus> &&
              is_can_bus_v<SocketCanBus>);
static_assert(!is_can_bus_v<int> && !is_can_bus_v<LockstepClock>);
static_assert(is_clock_v<LockstepClock> && is_clock_v<MonotonicClock>);
static_assert(!is_clock_v<HubBus>);

TEST_CASE("clock contract: every clock is monotonic in microseconds") {
  MonotonicClock mono;
  std::uint64_t last = mono.now_us();
  for (int k = 0; k < 1000; ++k) {
    const std::uint64_t t = mono.now_us();
    REQUIRE(t >= last);
    last = t;
  }
  LockstepClock lockstep;
  lockstep.advance_to(100);
  lockstep.advance_to(50);  // never backwards
  REQUIRE(lockstep.now_us() == 100);
}

TEST_CASE("memory bus: broadcast to the other ports in order, filters, overflow, no heap") {
  auto bus = std::make_unique<MemBus<3, 4>>();
  bus->set_time(1234);
  const CanFilter only_0x100[] = {{0x100, 0x7F0}};
  REQUIRE(bus->port(2).set_filters(only_0x100, 1));
  {
    test::NoHeapScope guard;
    REQUIRE(bus->port(0).send(frame(0x101, 8, 1), 0) == SendResult::kSent);
    REQUIRE(bus->port(0).send(frame(0x201, 8, 2), 0) == SendResult::kSent);
    REQUIRE(bus->port(0).send(frame(0x102, 9, 3), 0) == SendResult::kError);  // 9: invalid FD len
  }
  can::CanFrame f;
  REQUIRE(bus->port(0).receive(&f, 0) == RecvResult::kTimeout);  // never back to the sender
  REQUIRE(bus->port(1).receive(&f, 0) == RecvResult::kFrame);
  REQUIRE(f.id == 0x101);
  REQUIRE(f.stamp_us == 1234);
  REQUIRE(bus->port(1).receive(&f, 0) == RecvResult::kFrame);
  REQUIRE(f.id == 0x201);
  REQUIRE(bus->port(2).receive(&f, 0) == RecvResult::kFrame);
  REQUIRE(f.id == 0x101);
  REQUIRE(bus->port(2).receive(&f, 0) == RecvResult::kTimeout);  // 0x201 filtered out
  for (int k = 0; k < 6; ++k) bus->port(0).send(frame(0x100, 1, 0), 0);
  REQUIRE(bus->port(1).pending() == 4);
  REQUIRE(bus->port(1).stats().rx_overflow == 2);  // a full ring drops, like a controller
  REQUIRE(bus->port(0).stats().tx_error == 1);
}

TEST_CASE("wire format of the userspace bus: round trip and rejection of bad packets") {
  const can::CanFrame f = frame(0x123, 64, 7);
  const WireFrame w = to_wire(f);
  can::CanFrame g;
  REQUIRE(from_wire(&w, sizeof w, &g));
  REQUIRE(g.id == f.id);
  REQUIRE(g.len == 64);
  REQUIRE(g.fd);
  REQUIRE(std::memcmp(g.data.data(), f.data.data(), 64) == 0);
  REQUIRE_FALSE(from_wire(&w, sizeof w - 1, &g));
  WireFrame bad = w;
  bad.magic = 0;
  REQUIRE_FALSE(from_wire(&bad, sizeof bad, &g));
  bad = w;
  bad.len = 50;
  REQUIRE_FALSE(from_wire(&bad, sizeof bad, &g));
  bad = w;
  bad.flags = 0;  // classic with 64 bytes
  REQUIRE_FALSE(from_wire(&bad, sizeof bad, &g));
}

TEST_CASE("hub bus: one total order to every other client, filters, timestamps") {
  const std::string name = "test_hal_" + std::to_string(getpid());
  volatile bool stop = false;
  std::thread hub([&] { tools::run_hub(name, &stop, false); });
  HubBus a, b, c;
  REQUIRE(a.open(name, now() + 2000000));
  REQUIRE(b.open(name, now() + 2000000));
  REQUIRE(c.open(name, now() + 2000000));
  // Wait until the hub relays to both b and c (it accepts connections asynchronously): a pings
  // until each has heard one, then the extra pings are drained.
  bool b_heard = false, c_heard = false;
  for (int tries = 0; tries < 200 && !(b_heard && c_heard); ++tries) {
    REQUIRE(a.send(frame(0x7FF, 0, 0), now() + 100000) == SendResult::kSent);
    can::CanFrame ping;
    b_heard = b_heard || b.receive(&ping, now() + 20000) == RecvResult::kFrame;
    c_heard = c_heard || c.receive(&ping, now() + 20000) == RecvResult::kFrame;
  }
  REQUIRE((b_heard && c_heard));
  for (HubBus* x : {&b, &c}) {
    can::CanFrame ping;
    while (x->receive(&ping, now() + 50000) == RecvResult::kFrame) {
    }
  }
  const CanFilter only_0x200[] = {{0x200, 0x700}};
  REQUIRE(c.set_filters(only_0x200, 1));
  for (int k = 0; k < 100; ++k) {
    REQUIRE(a.send(frame(k % 2 ? 0x201 : 0x101, 8, static_cast<std::uint8_t>(k)), now() + 100000) ==
            SendResult::kSent);
  }
  const std::uint64_t before = realtime_us();
  for (int k = 0; k < 100; ++k) {
    can::CanFrame f;
    REQUIRE(b.receive(&f, now() + 2000000) == RecvResult::kFrame);
    REQUIRE(f.data[0] == k);  // order kept
    REQUIRE(f.stamp_us + 5000000 > before);
  }
  for (int k = 1; k < 100; k += 2) {
    can::CanFrame f;
    REQUIRE(c.receive(&f, now() + 2000000) == RecvResult::kFrame);
    REQUIRE(f.id == 0x201);
    REQUIRE(f.data[0] == k);
  }
  can::CanFrame f;
  REQUIRE(a.receive(&f, now() + 100000) == RecvResult::kTimeout);  // nothing echoed back
  REQUIRE(c.receive(&f, now() + 100000) == RecvResult::kTimeout);
  stop = true;
  hub.join();
}

TEST_CASE("hub bus: send reports timeout when the peer never reads, error when it is gone") {
  // A fake hub that accepts and never reads: the client's queue fills, send waits until its
  // deadline and reports kTimeout (not a hang, not an error).
  const std::string name = "test_hal_full_" + std::to_string(getpid());
  const int listener = socket(AF_UNIX, SOCK_SEQPACKET, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string path = hub_address(name);
  std::memcpy(addr.sun_path, path.data(), path.size());
  REQUIRE(bind(listener, reinterpret_cast<sockaddr*>(&addr),
               static_cast<socklen_t>(offsetof(sockaddr_un, sun_path) + path.size())) == 0);
  REQUIRE(listen(listener, 4) == 0);
  HubBus a;
  REQUIRE(a.open(name, now() + 1000000));
  const int peer = accept(listener, nullptr, nullptr);
  REQUIRE(peer >= 0);
  SendResult r = SendResult::kSent;
  int sent = 0;
  while (r == SendResult::kSent && sent < 1000000) {
    r = a.send(frame(0x100, 64, 0), now() + 20000);
    if (r == SendResult::kSent) ++sent;
  }
  REQUIRE(r == SendResult::kTimeout);
  REQUIRE(a.stats().tx_timeout == 1);
  REQUIRE(a.stats().tx == static_cast<std::uint64_t>(sent));
  close(peer);
  close(listener);
  // The peer is gone: sending is an error now, and receiving reports it too.
  SendResult after = SendResult::kSent;
  for (int k = 0; k < 10 && after != SendResult::kError; ++k) after = a.send(frame(0x100, 8, 0), 0);
  REQUIRE(after == SendResult::kError);
  can::CanFrame f;
  REQUIRE(a.receive(&f, now() + 100000) == RecvResult::kError);
}

TEST_CASE("SocketCAN backend on vcan0 (or the reason it cannot open)") {
  SocketCanBus bus;
  if (!bus.open("vcan0")) {
    // This machine's kernel: AF_CAN is not supported, or there is no vcan0.
    INFO(bus.error());
    REQUIRE((bus.error().find("socket(PF_CAN)") != std::string::npos ||
             bus.error().find("vcan0") != std::string::npos));
    can::CanFrame f;
    REQUIRE(bus.send(frame(0x100, 8, 0), 0) == SendResult::kError);
    REQUIRE(bus.receive(&f, 0) == RecvResult::kError);
    return;
  }
  // With vcan0 (e.g. inside scripts/vcan_vm; the contract tests [socketcan] run there too).
  can::CanFrame f;
  // Receive-queue overflow: a socket with the smallest receive buffer that is not read while
  // 200 frames arrive drops most of them; SO_RXQ_OVFL reports how many.
  SocketCanBus slow;
  REQUIRE(slow.open("vcan0"));
  const int tiny = 1;  // the kernel rounds up to its minimum (a few frames)
  REQUIRE(setsockopt(slow.fd(), SOL_SOCKET, SO_RCVBUF, &tiny, sizeof tiny) == 0);
  for (int k = 0; k < 200; ++k) {
    REQUIRE(bus.send(frame(0x300, 64, static_cast<std::uint8_t>(k), true), now() + 100000) ==
            SendResult::kSent);
  }
  int got = 0;
  while (slow.receive(&f, now() + 100000) == RecvResult::kFrame) ++got;
  REQUIRE(got < 200);
  // The kernel stamps each queued frame with the drop count at its queueing time, so the
  // count arrives with the first frame queued after the drops.
  REQUIRE(bus.send(frame(0x300, 8, 0, false), now() + 100000) == SendResult::kSent);
  REQUIRE(slow.receive(&f, now() + 1000000) == RecvResult::kFrame);
  REQUIRE(slow.stats().rx_overflow == static_cast<std::uint64_t>(200 - got));
}
