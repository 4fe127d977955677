// The bare-metal replay bus (hal/baremetal/replay_bus.hpp) under the HAL bus contract, built for
// the host from the same header the target uses. It is one node whose medium is a recording
// (what it receives) and a sink (what it sends), not two nodes of one bus, so it runs the
// contract's two halves on their own (tests/hal/bus_conformance.hpp): the transmit half reads
// the medium from the sink, the receive half puts frames on the medium by writing them into the
// recording behind the bus's read position. Then what is particular to a replay: instants and
// their stamps, a malformed recording, no heap.
#include <array>
#include <catch2/catch.hpp>
#include <cstdint>

#include "hal/baremetal/replay_bus.hpp"
#include "hal/bus_contract.hpp"
#include "tests/hal/bus_conformance.hpp"
#include "tests/support/no_heap.hpp"

using namespace auv;
using namespace auv::hal;

static_assert(is_can_bus_v<ReplayCanBus>);

namespace {

// What the bus handed its sink, in order (fixed capacity: the tests send fewer frames).
struct SinkLog {
  std::array<can::CanFrame, 32> frames{};
  std::size_t written = 0;
  std::size_t read = 0;
  std::size_t dropped = 0;
  static void sink(void* ctx, const can::CanFrame& f) {
    auto* log = static_cast<SinkLog*>(ctx);
    if (log->written == log->frames.size()) {
      ++log->dropped;
      return;
    }
    log->frames[log->written++] = f;
  }
};

// A recording in the replay format that the test extends while the bus reads it: one instant
// (kInstantUs) whose frames are appended as the medium delivers them. The free tail is filled
// with time-mark bytes, so right after the last frame written the bus sees the next instant
// (at 0x80808080 us, far in the future), as a controller sees an empty FIFO.
class LiveRecording {
 public:
  static constexpr std::uint32_t kInstantUs = 1000;

  LiveRecording() {
    bytes_.fill(kReplayTimeMark);
    write_mark(kInstantUs);
  }
  const std::uint8_t* data() const { return bytes_.data(); }
  std::size_t size() const { return bytes_.size(); }

  void write_mark(std::uint32_t t_us) {
    REQUIRE(end_ + 5 < bytes_.size());
    bytes_[end_] = kReplayTimeMark;
    for (std::size_t k = 0; k < 4; ++k) {
      bytes_[end_ + 1 + k] = static_cast<std::uint8_t>(t_us >> (8 * k));
    }
    end_ += 5;
  }
  void append(const can::CanFrame& f) {
    REQUIRE(f.id <= 0x7FF);  // the format holds standard ids
    REQUIRE(end_ + 4 + f.len < bytes_.size());
    bytes_[end_] = static_cast<std::uint8_t>((f.fd ? kReplayFd : 0) | (f.brs ? kReplayBrs : 0));
    bytes_[end_ + 1] = static_cast<std::uint8_t>(f.id);
    bytes_[end_ + 2] = static_cast<std::uint8_t>(f.id >> 8);
    bytes_[end_ + 3] = f.len;
    for (std::size_t k = 0; k < f.len; ++k) bytes_[end_ + 4 + k] = f.data[k];
    end_ += 4 + f.len;
  }
  // Ends the recording right after what was written.
  std::size_t written() const { return end_; }
  std::uint8_t& byte(std::size_t k) { return bytes_[k]; }

 private:
  std::array<std::uint8_t, 2048> bytes_{};
  std::size_t end_ = 0;
};

// The transmit half: the bus with an empty recording; its medium is the sink.
struct ReplayTxFixture {
  using Bus = ReplayCanBus;
  static constexpr bool kFd = true;
  ReplayTxFixture() { bus.set_sink(&SinkLog::sink, &log); }
  Bus& tx() { return bus; }
  bool heard(can::CanFrame* f, std::uint64_t /*deadline_us*/) {
    REQUIRE(log.dropped == 0);
    if (log.read == log.written) return false;
    *f = log.frames[log.read++];
    return true;
  }
  // Nothing to wait for: send() calls the sink before it returns.
  std::uint64_t deadline(std::uint64_t) { return 0; }
  SinkLog log;
  LiveRecording rec;
  Bus bus{rec.data(), rec.size()};
};

// The receive half: the bus at the recording's first instant; its medium is the recording.
struct ReplayRxFixture {
  using Bus = ReplayCanBus;
  static constexpr bool kFd = true;
  ReplayRxFixture() {
    std::uint64_t t = 0;
    REQUIRE(bus.next_instant(&t));
    REQUIRE(t == LiveRecording::kInstantUs);
  }
  Bus& rx() { return bus; }
  void put(const can::CanFrame& f) { rec.append(f); }
  std::uint64_t deadline(std::uint64_t) { return 0; }
  std::uint64_t stamp_floor() { return LiveRecording::kInstantUs; }
  LiveRecording rec;
  Bus bus{rec.data(), rec.size()};
};

can::CanFrame frame(std::uint32_t id, std::uint8_t len, std::uint8_t fill) {
  return hal_contract::test_frame(id, len, fill, true);
}

}  // namespace

AUV_BUS_TX_CONTRACT_TESTS(ReplayTxFixture, "bare-metal replay", "[hal]")
AUV_BUS_RX_CONTRACT_TESTS(ReplayRxFixture, "bare-metal replay", "[hal]")

TEST_CASE("replay bus: frames arrive at their instant, stamped with it, until the end") {
  LiveRecording rec;
  rec.append(frame(0x101, 8, 1));
  rec.write_mark(2500);
  rec.append(frame(0x102, 12, 2));
  rec.append(frame(0x103, 0, 3));
  rec.write_mark(4000);
  ReplayCanBus bus(rec.data(), rec.written());
  can::CanFrame f;
  std::uint64_t t = 0;
  REQUIRE(bus.receive(&f, 0) == RecvResult::kTimeout);  // before the first instant
  REQUIRE(bus.next_instant(&t));
  REQUIRE(t == 1000);
  REQUIRE(bus.receive(&f, 0) == RecvResult::kFrame);
  REQUIRE((f.id == 0x101 && f.stamp_us == 1000));
  REQUIRE(bus.receive(&f, 0) == RecvResult::kTimeout);  // the rest belongs to the next instant
  REQUIRE(bus.next_instant(&t));
  REQUIRE(t == 2500);
  REQUIRE(bus.receive(&f, 0) == RecvResult::kFrame);
  REQUIRE((f.id == 0x102 && f.len == 12 && f.stamp_us == 2500));
  REQUIRE(bus.now_us() == 2500);
  // An instant moved past without reading drops its remaining frames (they are not stamped
  // later): 0x103 is never received.
  REQUIRE(bus.next_instant(&t));
  REQUIRE(t == 4000);
  REQUIRE(bus.receive(&f, 0) == RecvResult::kTimeout);
  REQUIRE(!bus.next_instant(&t));  // end of the recording
  REQUIRE(bus.stats().rx == 2);
  REQUIRE(bus.stats().rx_error == 0);
}

TEST_CASE("replay bus: a malformed record ends the replay and is counted") {
  struct Case {
    const char* what;
    std::uint8_t flags;  // written over the frame record's flags and length bytes
    std::uint8_t len;
  };
  const Case cases[] = {{"unknown flag bit", kReplayFd | 0x04, 12},
                        {"classic length over 8", 0, 9},
                        {"FD length not a DLC step", kReplayFd, 13},
                        {"record longer than the recording", kReplayFd, 64}};
  for (const Case& c : cases) {
    INFO(c.what);
    LiveRecording rec;
    rec.append(frame(0x101, 12, 1));  // the record at offset 5, after the first time mark
    rec.write_mark(2000);
    const std::size_t end = rec.written();
    rec.byte(5) = c.flags;
    rec.byte(5 + 3) = c.len;
    ReplayCanBus bus(rec.data(), end);
    can::CanFrame f;
    std::uint64_t t = 0;
    REQUIRE(bus.next_instant(&t));
    REQUIRE(bus.receive(&f, 0) == RecvResult::kError);
    REQUIRE(bus.stats().rx_error == 1);
    REQUIRE(bus.stats().rx == 0);
    REQUIRE(bus.receive(&f, 0) == RecvResult::kTimeout);  // nothing read past the fault
    REQUIRE(!bus.next_instant(&t));
  }
}

TEST_CASE("replay bus: send and receive allocate nothing") {
  ReplayTxFixture tx;
  ReplayRxFixture rx;
  rx.put(frame(0x101, 64, 1));
  const can::CanFrame out = frame(0x102, 64, 2);
  can::CanFrame f;
  SendResult sent = SendResult::kError;
  RecvResult received = RecvResult::kError;
  {
    test::NoHeapScope guard;  // no assertion inside: Catch may allocate to report one
    sent = tx.bus.send(out, 0);
    received = rx.bus.receive(&f, 0);
  }
  REQUIRE(sent == SendResult::kSent);
  REQUIRE(received == RecvResult::kFrame);
  REQUIRE(f.id == 0x101);
  REQUIRE(tx.log.written == 1);
}
