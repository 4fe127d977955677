// The mission messages on the bus: MissionUpload parts and MissionAck cross the codec
// unchanged in FD and classic CAN, and a part whose fields do not hold together is refused.
#include <catch2/catch.hpp>

#include "firmware/protocol/bus_codec.hpp"

using namespace auv;
using namespace auv::can;

namespace {

std::size_t decode_all(Decoder& d, const CanFrame* f, std::size_t n, Decoded* out) {
  std::size_t got = 0;
  for (std::size_t k = 0; k < n; ++k) {
    if (d.accept(f[k], 0, out)) ++got;
  }
  return got;
}

}  // namespace

TEST_CASE("mission upload parts and acks cross the bus unchanged, FD and classic") {
  for (FrameMode mode : {FrameMode::kFd, FrameMode::kClassic}) {
    Encoder enc(mode);
    Decoder dec;
    MissionUploadPart p;
    p.mission_id = 0xBEEF;
    p.target = 3;
    p.part = 4;
    p.parts = 9;
    p.length = 31;
    for (std::size_t k = 0; k < p.length; ++k) p.data[k] = static_cast<std::uint8_t>(7 * k + 1);
    CanFrame f[kMaxFramesPerTransfer];
    const std::size_t n = enc.encode(p, f, kMaxFramesPerTransfer);
    REQUIRE(n == (mode == FrameMode::kFd ? 1u : 8u));
    REQUIRE(f[0].id == 0x01C);
    Decoded m;
    REQUIRE(decode_all(dec, f, n, &m) == 1);
    REQUIRE(m.type == DecodedType::kMissionUpload);
    REQUIRE(m.upload.mission_id == p.mission_id);
    REQUIRE(m.upload.target == 3);
    REQUIRE(m.upload.part == 4);
    REQUIRE(m.upload.parts == 9);
    REQUIRE(m.upload.length == 31);
    REQUIRE(m.upload.data == p.data);

    MissionAck a;
    a.mission_id = 77;
    a.version = 1;
    a.reason = 5;
    a.detail = 9;
    a.state = MissionState::kRefused;
    const std::size_t na = enc.encode(6, a, f, kMaxFramesPerTransfer);
    REQUIRE(na == 1);  // 6 bytes + tail: one frame even in classic CAN
    REQUIRE(f[0].id == 0x156);
    REQUIRE(decode_all(dec, f, na, &m) == 1);
    REQUIRE(m.type == DecodedType::kMissionAck);
    REQUIRE(m.vehicle == 6);
    REQUIRE(m.ack.mission_id == 77);
    REQUIRE(m.ack.reason == 5);
    REQUIRE(m.ack.detail == 9);
    REQUIRE(m.ack.state == MissionState::kRefused);
  }
}

TEST_CASE("a mission part with its index past its count, an empty or oversize part is refused") {
  std::uint8_t buf[64];
  MissionUploadPart p;
  p.parts = 2;
  p.part = 2;
  p.length = 10;
  REQUIRE(pack(p, buf, sizeof buf) == 0);  // index past the count
  p.part = 1;
  p.length = 0;
  REQUIRE(pack(p, buf, sizeof buf) == 0);  // empty
  p.length = 45;
  REQUIRE(pack(p, buf, sizeof buf) == 0);  // longer than a part
  p.length = 10;
  const std::size_t n = pack(p, buf, sizeof buf);
  REQUIRE(n == kMissionPartHeaderBytes + kMissionPartBytes);
  MissionUploadPart q;
  REQUIRE(unpack(buf, n, &q) == UnpackResult::kOk);
  buf[kMissionPartHeaderBytes + 20] = 1;  // a byte past `length` that is not padding
  REQUIRE(unpack(buf, n, &q) == UnpackResult::kMalformed);
  buf[kMissionPartHeaderBytes + 20] = 0;
  buf[3] = 2;  // part 2 of 2
  REQUIRE(unpack(buf, n, &q) == UnpackResult::kOutOfRange);
}
