// CAN protocol: catalogue codec round trips at the range limits, transfer framing
// and reassembly under loss / reordering / duplication, the decoder's drop accounting, and
// consistency of docs/auv_formation.dbc with the catalogue.
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <vector>

#include "firmware/protocol/bus_codec.hpp"
#include "firmware/protocol/crc16.hpp"
#include "firmware/protocol/signal_codec.hpp"
#include "sim_host/tools/dbc/dbc_writer.hpp"
#include "tests/support/no_heap.hpp"
#include "tests/support/random.hpp"

using namespace auv;
using namespace auv::can;

namespace {

std::vector<CanFrame> frames_of(std::size_t n, const CanFrame* f) {
  return std::vector<CanFrame>(f, f + n);
}

TrajectoryBroadcast make_trajectory(std::uint8_t sender, std::uint8_t length, time_us stamp,
                                    double scale) {
  TrajectoryBroadcast b;
  b.vehicle_index = sender;
  b.length = length;
  b.stamp = stamp;
  b.period = 100000;
  for (std::uint8_t k = 0; k < length; ++k) {
    for (int a = 0; a < 5; ++a) {
      const double amp = a >= 3 ? std::min(scale, kAngleMax) : scale;  // angles: +-kAngleMax
      b.eta[k][a] = static_cast<real_t>(amp * std::sin(1.3 * k + a));
    }
  }
  return b;
}

bool same(const TrajectoryBroadcast& a, const TrajectoryBroadcast& b) {
  if (a.vehicle_index != b.vehicle_index || a.length != b.length || a.stamp != b.stamp ||
      a.period != b.period)
    return false;
  for (std::uint8_t k = 0; k < a.length; ++k) {
    if (a.eta[k] != b.eta[k]) return false;
  }
  return true;
}

// Feeds frames to a decoder at time now; returns the decoded messages of type t.
std::vector<Decoded> feed(Decoder& d, const std::vector<CanFrame>& frames, std::uint64_t now) {
  std::vector<Decoded> out;
  for (const CanFrame& f : frames) {
    Decoded m;
    if (d.accept(f, now, &m)) out.push_back(m);
  }
  return out;
}

}  // namespace

TEST_CASE("CRC-16/CCITT-FALSE check value") {
  const char* s = "123456789";
  REQUIRE(crc16(reinterpret_cast<const std::uint8_t*>(s), 9) == 0x29B1);
}

TEST_CASE("CRC-16 table step equals the bit-by-bit division for every register and byte") {
  // The bit-serial definition, written out here independently of the header's table.
  const auto serial = [](std::uint16_t crc, std::uint8_t byte) {
    crc = static_cast<std::uint16_t>(crc ^ (byte << 8));
    for (int b = 0; b < 8; ++b) {
      crc = (crc & 0x8000u) ? static_cast<std::uint16_t>((crc << 1) ^ 0x1021u)
                            : static_cast<std::uint16_t>(crc << 1);
    }
    return crc;
  };
  int mismatches = 0;
  for (unsigned c = 0; c < 0x10000u; c += 257u) {
    for (unsigned byte = 0; byte < 256u; ++byte) {
      const auto r = static_cast<std::uint16_t>(c);
      const auto v = static_cast<std::uint8_t>(byte);
      if (crc16_add(r, v) != serial(r, v)) ++mismatches;
    }
  }
  REQUIRE(mismatches == 0);
}

TEST_CASE("catalogue: ids are unique over all vehicles and classify back") {
  std::vector<unsigned> ids;
  for (const MessageDef& d : kCatalogue) {
    for (std::uint8_t v = 0; v < (d.per_vehicle ? kIdVehicles : 1); ++v) {
      const unsigned id = can_id(d.kind, v);
      REQUIRE(id <= 0x7FF);
      for (unsigned other : ids) REQUIRE(other != id);
      ids.push_back(id);
      MessageKind k{};
      std::uint8_t veh = 99;
      REQUIRE(classify_id(id, &k, &veh));
      REQUIRE(k == d.kind);
      REQUIRE(veh == (d.per_vehicle ? v : 0));
    }
  }
  REQUIRE(catalogue_consistent());
}

TEST_CASE("signal codec: every signal round-trips at both ends of its range and rejects beyond") {
  for (const MessageDef& d : kCatalogue) {
    const SignalDef* groups[2] = {d.signals, d.group};
    const std::uint8_t counts[2] = {d.signal_count, d.group_count};
    for (int g = 0; g < 2; ++g) {
      for (std::uint8_t i = 0; i < counts[g]; ++i) {
        const SignalDef& s = groups[g][i];
        INFO(d.name << "." << s.name);
        std::uint8_t buf[kMaxPayloadBytes] = {};
        for (double v : {s.min, s.max, 0.5 * (s.min + s.max)}) {
          // Integer signals hold multiples of their scale only.
          const double x = s.type == SignalType::kFloat64
                               ? v
                               : std::floor((v - s.offset) / s.scale) * s.scale + s.offset;
          double back = -1;
          {
            test::NoHeapScope guard;
            REQUIRE(encode_signal(s, x, buf, sizeof buf));
            REQUIRE(decode_signal(s, buf, sizeof buf, &back));
          }
          REQUIRE(back == x);
        }
        const double span = s.max - s.min;
        REQUIRE_FALSE(encode_signal(s, s.max + 0.01 * span + s.scale, buf, sizeof buf));
        REQUIRE_FALSE(encode_signal(s, s.min - 0.01 * span - s.scale, buf, sizeof buf));
        REQUIRE_FALSE(encode_signal(s, std::numeric_limits<double>::quiet_NaN(), buf, sizeof buf));
        // A field that would end past the buffer is refused, not written.
        REQUIRE_FALSE(encode_signal(s, s.min, buf, (s.start_bit + s.bits) / 8 - 1));
      }
    }
  }
}

TEST_CASE("bit fields: put_bits and get_bits equal the bit-by-bit definition at every offset") {
  // Reference: bit b of raw is bit (start + b) of the little-endian buffer; the other bits of
  // the buffer are left as they were.
  std::uint64_t state = 0x9E3779B97F4A7C15ull;
  const auto next = [&state] {
    state ^= state << 13;
    state ^= state >> 7;
    state ^= state << 17;
    return state;
  };
  for (std::size_t start = 0; start < 40; ++start) {
    for (unsigned bits = 1; bits <= 64; ++bits) {
      std::uint8_t buf[12];
      std::uint8_t want[12];
      for (std::size_t i = 0; i < sizeof buf; ++i) buf[i] = static_cast<std::uint8_t>(next());
      std::memcpy(want, buf, sizeof buf);
      const std::uint64_t raw = next();
      const bool fits = start + bits <= 8 * sizeof buf;
      for (unsigned b = 0; fits && b < bits; ++b) {
        const std::size_t pos = start + b;
        const auto mask = static_cast<std::uint8_t>(1u << (pos % 8));
        want[pos / 8] = static_cast<std::uint8_t>(((raw >> b) & 1u) != 0 ? want[pos / 8] | mask
                                                                         : want[pos / 8] & ~mask);
      }
      REQUIRE(put_bits(buf, sizeof buf, start, static_cast<std::uint8_t>(bits), raw) == fits);
      REQUIRE(std::memcmp(buf, want, sizeof buf) == 0);  // untouched when it does not fit
      if (!fits) continue;
      std::uint64_t back = 0;
      REQUIRE(get_bits(buf, sizeof buf, start, static_cast<std::uint8_t>(bits), &back));
      const std::uint64_t field = bits == 64 ? raw : raw & ((std::uint64_t{1} << bits) - 1u);
      REQUIRE(back == field);
    }
  }
  std::uint8_t small[2] = {0, 0};
  std::uint64_t back = 0;
  REQUIRE_FALSE(put_bits(small, sizeof small, 9, 8, 1));  // one bit beyond the buffer
  REQUIRE_FALSE(get_bits(small, sizeof small, 9, 8, &back));
  REQUIRE_FALSE(put_bits(small, sizeof small, 0, 0, 1));
  REQUIRE_FALSE(get_bits(small, sizeof small, 0, 65, &back));
}

TEST_CASE("range checks without floating-point arithmetic agree with the double comparisons") {
  const double inf = std::numeric_limits<double>::infinity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double tiny = std::numeric_limits<double>::denorm_min();
  for (const MessageDef& d : kCatalogue) {
    const SignalDef* groups[2] = {d.signals, d.group};
    const std::uint8_t counts[2] = {d.signal_count, d.group_count};
    for (int g = 0; g < 2; ++g) {
      for (std::uint8_t i = 0; i < counts[g]; ++i) {
        const SignalDef& s = groups[g][i];
        INFO(d.name << "." << s.name);
        // in_range compares bit patterns: the same verdict as min <= v <= max, NaN refused.
        for (double v : {s.min, s.max, std::nextafter(s.min, -inf), std::nextafter(s.max, inf), 0.0,
                         -0.0, tiny, -tiny, 0.5 * (s.min + s.max), inf, -inf, nan, -nan}) {
          INFO("value " << v);
          REQUIRE(in_range(s, v) == (v >= s.min && v <= s.max));
        }
        if (!is_integer_signal(s)) continue;
        // Integer signals: the integer path writes the bits the double path writes, reads back
        // the integer exactly, and refuses what lies outside the range.
        const auto lo = static_cast<std::uint64_t>(s.min);
        const auto hi = static_cast<std::uint64_t>(s.max);
        for (std::uint64_t v : {lo, hi, lo + (hi - lo) / 2}) {
          std::uint8_t a[kMaxPayloadBytes] = {};
          std::uint8_t b[kMaxPayloadBytes] = {};
          std::uint64_t back = ~std::uint64_t{0};
          REQUIRE(encode_unsigned(s, v, a, sizeof a));
          REQUIRE(encode_signal(s, static_cast<double>(v), b, sizeof b));
          REQUIRE(std::memcmp(a, b, sizeof a) == 0);
          REQUIRE(decode_unsigned(s, a, sizeof a, &back));
          REQUIRE(back == v);
        }
        std::uint8_t buf[kMaxPayloadBytes] = {};
        REQUIRE_FALSE(encode_unsigned(s, hi + 1, buf, sizeof buf));
        if (lo > 0) REQUIRE_FALSE(encode_unsigned(s, lo - 1, buf, sizeof buf));
        // A raw field above the range (where the field has room for one) is refused on decode.
        if (s.bits == 64 || hi + 1 < (std::uint64_t{1} << s.bits)) {
          REQUIRE(put_bits(buf, sizeof buf, s.start_bit, s.bits, hi + 1));
          std::uint64_t back = 0;
          REQUIRE_FALSE(decode_unsigned(s, buf, sizeof buf, &back));
        }
      }
    }
  }
  // Not an integer signal: the integer path refuses it rather than guess a scale.
  std::uint8_t buf[kMaxPayloadBytes] = {};
  REQUIRE_FALSE(encode_unsigned(kForceCommandSignals[1], 0, buf, sizeof buf));
  REQUIRE_FALSE(encode_unsigned(kControllerStatusSignals[10], 0, buf, sizeof buf));
}

TEST_CASE("every message round-trips through frames at the limits of its range, FD and classic") {
  for (FrameMode mode : {FrameMode::kFd, FrameMode::kClassic}) {
    INFO("mode " << (mode == FrameMode::kFd ? "FD" : "classic"));
    for (int corner = 0; corner < 3; ++corner) {
      // corner 0: lower limits, 1: upper limits, 2: random inside.
      sim::Rng rng(static_cast<std::uint64_t>(7 + corner));
      auto pick = [&](double lo, double hi) {
        return corner == 0 ? lo : (corner == 1 ? hi : rng.uniform(lo, hi));
      };
      auto vec = [&](double lo, double hi) {
        Vec5 v;
        for (int a = 0; a < 5; ++a) v[a] = static_cast<real_t>(pick(lo, hi));
        return v;
      };
      Encoder enc(mode);
      Decoder dec;
      std::vector<CanFrame> buf(kMaxFramesPerTransfer);
      const auto stamp = static_cast<time_us>(pick(0, 1e12)) + (corner == 1 ? 1 : 0);
      const std::uint64_t now = 0;
      auto roundtrip = [&](std::size_t n) -> Decoded {
        REQUIRE(n > 0);
        Decoded out;
        int completed = 0;
        {
          test::NoHeapScope guard;
          for (std::size_t k = 0; k < n; ++k) {
            Decoded m;
            if (dec.accept(buf[k], now, &m)) {
              out = m;
              ++completed;
            }
          }
        }
        REQUIRE(completed == 1);
        REQUIRE(dec.drops().total() == 0);
        return out;
      };

      TimeSync ts;
      ts.time = stamp;
      ts.sequence = static_cast<std::uint32_t>(pick(0, 4294967295.0));
      ts.flags = static_cast<std::uint8_t>(pick(0, 3));
      std::size_t n;
      {
        test::NoHeapScope guard;
        n = enc.encode(ts, buf.data(), buf.size());
      }
      Decoded m = roundtrip(n);
      REQUIRE(m.type == DecodedType::kTimeSync);
      REQUIRE(m.sync.time == ts.time);
      REQUIRE(m.sync.sequence == ts.sequence);
      REQUIRE(m.sync.flags == ts.flags);

      LeaderReference lr;
      lr.helix =
          HelixParams{static_cast<real_t>(pick(0, 1e4)),    static_cast<real_t>(pick(-10, 10)),
                      static_cast<real_t>(pick(-10, 10)),   static_cast<real_t>(pick(-1e5, 1e5)),
                      static_cast<real_t>(pick(-1e5, 1e5)), static_cast<real_t>(pick(-1e5, 1e5))};
      m = roundtrip(enc.encode(lr, buf.data(), buf.size()));
      REQUIRE(m.type == DecodedType::kLeaderReference);
      REQUIRE(std::memcmp(&m.leader.helix, &lr.helix, sizeof lr.helix) == 0);

      const auto veh = static_cast<std::uint8_t>(pick(0, 15));
      ModeCommand mc;
      mc.mode = static_cast<VehicleMode>(static_cast<int>(pick(0, 3)));
      mc.scheme = static_cast<std::uint8_t>(pick(0, 255));
      m = roundtrip(enc.encode(veh, mc, buf.data(), buf.size()));
      REQUIRE(m.type == DecodedType::kModeCommand);
      REQUIRE(m.vehicle == veh);
      REQUIRE(m.mode.mode == mc.mode);
      REQUIRE(m.mode.scheme == mc.scheme);

      ParameterCommand pc;
      pc.id = static_cast<ParameterId>(static_cast<int>(pick(1, 3)));
      pc.value = pick(-1e9, 1e9);
      m = roundtrip(enc.encode(veh, pc, buf.data(), buf.size()));
      REQUIRE(m.type == DecodedType::kParameterCommand);
      REQUIRE(m.param.id == pc.id);
      REQUIRE(m.param.value == pc.value);

      NavSolution nav;
      nav.stamp = stamp;
      nav.eta = vec(-kPosMax, kPosMax);
      nav.eta[3] = static_cast<real_t>(pick(-kAngleMax, kAngleMax));
      nav.eta[4] = static_cast<real_t>(pick(-kAngleMax, kAngleMax));
      nav.nu = vec(-kLinVelMax, kLinVelMax);
      nav.nu[3] = static_cast<real_t>(pick(-kAngVelMax, kAngVelMax));
      nav.nu[4] = static_cast<real_t>(pick(-kAngVelMax, kAngVelMax));
      {
        test::NoHeapScope guard;
        n = enc.encode(veh, nav, buf.data(), buf.size());
      }
      REQUIRE(n == (mode == FrameMode::kFd ? 2u : 16u));  // 48 + 2 CRC bytes = 8 classic frames
      m = roundtrip(n);
      REQUIRE(m.type == DecodedType::kNav);
      REQUIRE(m.nav.stamp == nav.stamp);
      REQUIRE(m.nav.eta == nav.eta);  // float64 on the bus: exact
      REQUIRE(m.nav.nu == nav.nu);

      ForceCommand fc;
      fc.stamp = stamp;
      fc.tau = vec(-kForceMax, kForceMax);
      m = roundtrip(enc.encode(veh, fc, buf.data(), buf.size()));
      REQUIRE(m.type == DecodedType::kForce);
      REQUIRE(m.force.stamp == fc.stamp);
      REQUIRE(m.force.tau == fc.tau);

      ControllerStatusMsg st;
      st.stamp = stamp;
      st.mode = static_cast<VehicleMode>(static_cast<int>(pick(0, 3)));
      st.scheme = static_cast<std::uint8_t>(pick(0, 3));
      st.ctrl_status = static_cast<std::uint8_t>(pick(0, 255));
      st.solver_status = static_cast<std::uint8_t>(pick(0, 255));
      st.iterations = static_cast<std::uint16_t>(pick(0, 65535));
      st.deadline_misses = static_cast<std::uint16_t>(pick(0, 65535));
      st.frames_dropped = static_cast<std::uint32_t>(pick(0, 4294967295.0));
      st.nav_rx = static_cast<std::uint32_t>(pick(0, 4294967295.0));
      st.traj_rx = static_cast<std::uint32_t>(pick(0, 4294967295.0));
      // Stage times are multiples of the 4 us field resolution here, so they survive exactly.
      auto stage = [&] { return 4u * static_cast<std::uint32_t>(pick(0, 65535)); };
      st.decode = {stage(), stage(), stage()};
      st.control = {stage(), stage(), stage()};
      st.publish = {stage(), stage(), stage()};
      m = roundtrip(enc.encode(veh, st, buf.data(), buf.size()));
      REQUIRE(m.type == DecodedType::kStatus);
      REQUIRE(m.status.stamp == st.stamp);
      REQUIRE(m.status.mode == st.mode);
      REQUIRE(m.status.iterations == st.iterations);
      REQUIRE(m.status.deadline_misses == st.deadline_misses);
      REQUIRE(m.status.frames_dropped == st.frames_dropped);
      REQUIRE(m.status.traj_rx == st.traj_rx);
      REQUIRE(m.status.control.max_us == st.control.max_us);
      REQUIRE(m.status.publish.mean_us == st.publish.mean_us);
      REQUIRE(m.status.decode.min_us == st.decode.min_us);

      const auto len =
          static_cast<std::uint8_t>(corner == 0 ? 1 : (corner == 1 ? kMaxHorizon + 1 : 11));
      TrajectoryBroadcast tb = make_trajectory(veh, len, stamp, corner == 1 ? kPosMax : 30.0);
      if (corner == 1)
        tb.eta[0] << R(kPosMax), R(-kPosMax), R(kPosMax), R(kAngleMax), R(-kAngleMax);
      {
        test::NoHeapScope guard;
        n = enc.encode(tb, buf.data(), buf.size());
      }
      const std::size_t bytes = 14 + 40u * len + 2;
      REQUIRE(n == (mode == FrameMode::kFd ? (bytes + 62) / 63 : (bytes + 6) / 7));
      m = roundtrip(n);
      REQUIRE(m.type == DecodedType::kTrajectory);
      REQUIRE(same(m.trajectory, tb));
    }
  }
}

TEST_CASE("pack refuses values outside the catalogue range: nothing is sent") {
  Encoder enc;
  CanFrame f[4];
  NavSolution nav;
  nav.eta[0] = R(kPosMax) * R(1.5);
  REQUIRE(enc.encode(0, nav, f, 4) == 0);
  nav.eta[0] = std::numeric_limits<real_t>::quiet_NaN();
  REQUIRE(enc.encode(0, nav, f, 4) == 0);
  TrajectoryBroadcast tb = make_trajectory(1, 3, 0, 1.0);
  tb.length = static_cast<std::uint8_t>(kMaxHorizon + 2);
  CanFrame many[kMaxFramesPerTransfer];
  REQUIRE(enc.encode(tb, many, kMaxFramesPerTransfer) == 0);
  REQUIRE(enc.encode(0, ForceCommand{}, f, 0) == 0);  // no room
}

TEST_CASE("multi-frame reassembly: loss, reordering and duplication of frames") {
  for (FrameMode mode : {FrameMode::kFd, FrameMode::kClassic}) {
    Encoder enc(mode);
    CanFrame raw[kMaxFramesPerTransfer];
    const TrajectoryBroadcast a = make_trajectory(2, 11, 1000, 20.0);
    const TrajectoryBroadcast b = make_trajectory(2, 11, 2000, 21.0);
    const TrajectoryBroadcast c = make_trajectory(2, 11, 3000, 22.0);
    const auto fa = frames_of(enc.encode(a, raw, kMaxFramesPerTransfer), raw);
    const auto fb = frames_of(enc.encode(b, raw, kMaxFramesPerTransfer), raw);
    const auto fc = frames_of(enc.encode(c, raw, kMaxFramesPerTransfer), raw);
    REQUIRE(fa.size() >= 3);

    SECTION("a lost middle frame: the transfer is dropped and counted, the next one decodes") {
      Decoder d;
      std::vector<CanFrame> lossy = fa;
      lossy.erase(lossy.begin() + 1);
      auto got = feed(d, lossy, 0);
      REQUIRE(got.empty());
      REQUIRE(d.drops().total() >= 1);
      got = feed(d, fb, 0);
      REQUIRE(got.size() == 1);
      REQUIRE(same(got[0].trajectory, b));
      // The loss of a's end is counted when b starts (truncated), or as a toggle error.
      REQUIRE(d.drops()[DropReason::kTruncated] + d.drops()[DropReason::kDuplicate] +
                  d.drops()[DropReason::kReordered] >=
              1);
    }
    SECTION("a lost last frame: counted as truncated when the next transfer starts") {
      Decoder d;
      std::vector<CanFrame> lossy(fa.begin(), fa.end() - 1);
      REQUIRE(feed(d, lossy, 0).empty());
      const auto got = feed(d, fb, 0);
      REQUIRE(got.size() == 1);
      REQUIRE(same(got[0].trajectory, b));
      REQUIRE(d.drops()[DropReason::kTruncated] == 1);
    }
    SECTION("a duplicated frame is dropped and counted, the transfer still completes") {
      Decoder d;
      std::vector<CanFrame> dup = fa;
      dup.insert(dup.begin() + 2, fa[1]);
      const auto got = feed(d, dup, 0);
      REQUIRE(got.size() == 1);
      REQUIRE(same(got[0].trajectory, a));
      REQUIRE(d.drops()[DropReason::kDuplicate] == 1);
    }
    SECTION("a whole transfer repeated is a duplicate, dropped and counted once per frame") {
      Decoder d;
      std::vector<CanFrame> twice = fa;
      twice.insert(twice.end(), fa.begin(), fa.end());
      const auto got = feed(d, twice, 0);
      REQUIRE(got.size() == 1);
      REQUIRE(d.drops()[DropReason::kDuplicate] == fa.size());
      REQUIRE(feed(d, fb, 0).size() == 1);
    }
    SECTION("reordered frames never yield a corrupted message") {
      // Every adjacent swap and a rotation: either dropped (and counted) or, impossible here,
      // decoded equal to the original. The CRC catches what the toggle bit cannot.
      for (std::size_t k = 0; k + 1 < fa.size(); ++k) {
        Decoder d;
        std::vector<CanFrame> swapped = fa;
        std::swap(swapped[k], swapped[k + 1]);
        const auto got = feed(d, swapped, 0);
        for (const Decoded& m : got) REQUIRE(same(m.trajectory, a));
        REQUIRE(got.empty());
        REQUIRE(d.drops().total() >= 1);
        const auto next = feed(d, fc, 0);
        REQUIRE(next.size() == 1);
        REQUIRE(same(next[0].trajectory, c));
      }
    }
    SECTION("interleaved transfers of different senders reassemble independently") {
      Decoder d;
      const TrajectoryBroadcast other = make_trajectory(5, 11, 1500, 9.0);
      const auto fo = frames_of(enc.encode(other, raw, kMaxFramesPerTransfer), raw);
      std::vector<CanFrame> mixed;
      for (std::size_t k = 0; k < std::max(fa.size(), fo.size()); ++k) {
        if (k < fa.size()) mixed.push_back(fa[k]);
        if (k < fo.size()) mixed.push_back(fo[k]);
      }
      const auto got = feed(d, mixed, 0);
      REQUIRE(got.size() == 2);
      REQUIRE(d.drops().total() == 0);
    }
    SECTION("a corrupted byte fails the CRC") {
      Decoder d;
      std::vector<CanFrame> bad = fa;
      bad[1].data[3] ^= 0x10;
      REQUIRE(feed(d, bad, 0).empty());
      REQUIRE(d.drops()[DropReason::kCrc] == 1);
    }
  }
}

TEST_CASE("decoder: malformed, truncated, out-of-range and stale frames are counted and dropped") {
  Encoder enc;
  CanFrame f[kMaxFramesPerTransfer];
  Decoder d;
  Decoded m;
  ForceCommand fc;
  fc.stamp = 5000;
  fc.tau << 1, 2, 3, 4, 5;
  REQUIRE(enc.encode(3, fc, f, 1) == 1);
  const CanFrame good = f[0];

  CanFrame x = good;
  x.len = 0;  // no tail byte
  REQUIRE_FALSE(d.accept(x, 0, &m));
  REQUIRE(d.drops()[DropReason::kMalformed] == 1);
  x = good;
  x.len = 50;  // not a valid FD length
  REQUIRE_FALSE(d.accept(x, 0, &m));
  REQUIRE(d.drops()[DropReason::kMalformed] == 2);
  x = good;
  x.fd = false;  // classic frame longer than 8 bytes
  REQUIRE_FALSE(d.accept(x, 0, &m));
  REQUIRE(d.drops()[DropReason::kMalformed] == 3);
  x = good;
  x.id = 0x7F0;  // not ours
  REQUIRE_FALSE(d.accept(x, 0, &m));
  REQUIRE(d.drops()[DropReason::kUnknownId] == 1);

  // Truncated: a single-frame force command cut to 32 bytes (tail moved to the new end).
  x = good;
  x.len = 32;
  x.data[31] = good.data[63];
  REQUIRE_FALSE(d.accept(x, 0, &m));
  REQUIRE(d.drops()[DropReason::kTruncated] == 1);

  // Out of range: X = NaN, then X = 2 kForceMax, written straight into the frame.
  std::uint8_t bump = 1;  // fresh transfer ids, so that these are not duplicates
  for (double bad : {std::numeric_limits<double>::quiet_NaN(), 2 * kForceMax}) {
    x = good;
    std::memcpy(&x.data[8], &bad, 8);
    x.data[63] = static_cast<std::uint8_t>((x.data[63] & 0xE0) | ((x.data[63] + bump++) & 0x1F));
    REQUIRE_FALSE(d.accept(x, 0, &m));
  }
  REQUIRE(d.drops()[DropReason::kOutOfRange] == 2);

  REQUIRE(d.accept(good, 0, &m));
  REQUIRE(m.force.tau == fc.tau);
  // The same frame again: duplicate transfer id.
  REQUIRE_FALSE(d.accept(good, 0, &m));
  REQUIRE(d.drops()[DropReason::kDuplicate] == 1);
  // An older sample with a fresh transfer id: stale.
  ForceCommand old = fc;
  old.stamp = 4000;
  REQUIRE(enc.encode(3, old, f, 1) == 1);
  REQUIRE_FALSE(d.accept(f[0], 0, &m));
  REQUIRE(d.drops()[DropReason::kStale] == 1);
  // Older than max_age before now: stale too.
  ForceCommand late = fc;
  late.stamp = 6000;
  REQUIRE(enc.encode(3, late, f, 1) == 1);
  REQUIRE_FALSE(d.accept(f[0], 6000 + 1000000 + 1, &m));
  REQUIRE(d.drops()[DropReason::kStale] == 2);
}

TEST_CASE(
    "decoder: a trajectory whose length field lies is truncated or malformed, never read past") {
  Encoder enc;
  CanFrame f[kMaxFramesPerTransfer];
  const TrajectoryBroadcast tb = make_trajectory(1, 3, 100, 5.0);  // 14 + 120 bytes
  // Build the payload by hand with length = 21 but only 3 samples present.
  std::uint8_t payload[kMaxPayloadBytes] = {};
  const std::size_t n = pack(tb, payload, sizeof payload);
  REQUIRE(n == 134);
  payload[1] = static_cast<std::uint8_t>(kMaxHorizon + 1);
  CanFrame frames[kMaxFramesPerTransfer];
  const std::size_t count = make_frames(can_id(MessageKind::kTrajectory, 1), 0, FrameMode::kFd,
                                        payload, n, frames, kMaxFramesPerTransfer);
  Decoder d;
  REQUIRE(feed(d, frames_of(count, frames), 0).empty());
  REQUIRE(d.drops()[DropReason::kTruncated] == 1);
  // And a length of 1 with 3 samples present: more than one frame of surplus bytes.
  payload[1] = 1;
  const std::size_t count2 = make_frames(can_id(MessageKind::kTrajectory, 1), 1, FrameMode::kFd,
                                         payload, n, frames, kMaxFramesPerTransfer);
  REQUIRE(feed(d, frames_of(count2, frames), 0).empty());
  REQUIRE(d.drops()[DropReason::kMalformed] == 1);
  // Sender field disagreeing with the id's vehicle field.
  TrajectoryBroadcast liar = tb;
  liar.vehicle_index = 4;
  const std::size_t n3 = pack(liar, payload, sizeof payload);
  const std::size_t count3 = make_frames(can_id(MessageKind::kTrajectory, 1), 2, FrameMode::kFd,
                                         payload, n3, frames, kMaxFramesPerTransfer);
  REQUIRE(feed(d, frames_of(count3, frames), 0).empty());
  REQUIRE(d.drops()[DropReason::kMalformed] == 2);
  (void)enc;
  (void)f;
}

TEST_CASE("decoder: random garbage frames are all accounted for and never crash") {
  // Every frame ends as accepted, ignored, in progress or counted; run under ASan in CI to
  // show no out-of-bounds read. The bound on in-progress frames is the number of multi-frame
  // starts, which we cannot know; we check the cheaper invariant drops <= frames.
  sim::Rng rng(99);
  Decoder d;
  const int n = 200000;
  for (int k = 0; k < n; ++k) {
    CanFrame f;
    const std::uint32_t r = static_cast<std::uint32_t>(rng.next());
    f.id = (r % 3 == 0) ? (0x100 + (r >> 8) % 0x140) : (r >> 4) & 0x7FF;
    f.fd = (r & 1) != 0;
    f.len = static_cast<std::uint8_t>(rng.next() % 70);
    for (auto& b : f.data) b = static_cast<std::uint8_t>(rng.next());
    Decoded m;
    {
      test::NoHeapScope guard;
      d.accept(f, static_cast<std::uint64_t>(k) * 100, &m);
    }
  }
  REQUIRE(d.drops().total() + d.accepted() + d.ignored() <= static_cast<std::uint32_t>(n));
  REQUIRE(d.drops().total() > static_cast<std::uint32_t>(n) / 2);
}

TEST_CASE("docs/auv_formation.dbc is exactly what the catalogue generates") {
  std::ifstream in(std::string(AUV_SOURCE_DIR) + "/docs/auv_formation.dbc", std::ios::binary);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  // If this fails: build/host/sim_host/tools/auv_dbc_gen docs/auv_formation.dbc and commit the
  // result.
  REQUIRE(ss.str() == generate_dbc());
}

TEST_CASE("the DBC's signal descriptions decode our frames to the packed values") {
  // An independent reading of the DBC text (start|len@1+/-, factor, offset, SIG_VALTYPE_)
  // applied to a frame our encoder produced must give back the physical values.
  const std::string dbc = generate_dbc();
  Encoder enc;
  CanFrame f[2];
  ControllerStatusMsg st;
  st.stamp = 123456789;
  st.mode = VehicleMode::kFallback;
  st.iterations = 17;
  st.control = {8, 400, 96};
  REQUIRE(enc.encode(5, st, f, 2) == 1);
  NavSolution nav;
  nav.stamp = 42;
  nav.eta << R(1.25), R(-2.5), R(-6.0), R(0.125), R(3.0);
  nav.nu << R(0.5), R(0.0), R(-0.25), R(0.01), R(-0.02);
  CanFrame nf[2];
  REQUIRE(enc.encode(5, nav, nf, 2) == 2);

  auto decode_with_dbc = [&](const CanFrame& frame, const std::string& msg,
                             const std::string& sig) -> double {
    const std::string head = "BO_ " + std::to_string(frame.id) + " " + msg + ":";
    const std::size_t at = dbc.find(head);
    REQUIRE(at != std::string::npos);
    const std::size_t s = dbc.find(" SG_ " + sig + " : ", at);
    REQUIRE(s != std::string::npos);
    unsigned start = 0, len = 0;
    char sign = '+';
    double factor = 0, offset = 0;
    REQUIRE(std::sscanf(dbc.c_str() + s, " SG_ %*s : %u|%u@1%c (%lf,%lf)", &start, &len, &sign,
                        &factor, &offset) == 5);
    const bool is_float = dbc.find("SIG_VALTYPE_ " + std::to_string(frame.id) + " " + sig +
                                   " : 2;") != std::string::npos;
    std::uint64_t raw = 0;
    for (unsigned b = 0; b < len; ++b) {
      const unsigned pos = start + b;
      REQUIRE(pos / 8 < frame.len);
      if ((frame.data[pos / 8] >> (pos % 8)) & 1u) raw |= std::uint64_t{1} << b;
    }
    if (is_float) {
      double v;
      std::memcpy(&v, &raw, 8);
      return v;
    }
    return static_cast<double>(raw) * factor + offset;
  };
  REQUIRE(decode_with_dbc(f[0], "ControllerStatus_v5", "stamp_us") == 123456789.0);
  REQUIRE(decode_with_dbc(f[0], "ControllerStatus_v5", "mode") == 2.0);
  REQUIRE(decode_with_dbc(f[0], "ControllerStatus_v5", "iterations") == 17.0);
  REQUIRE(decode_with_dbc(f[0], "ControllerStatus_v5", "control_max") == 400.0);
  REQUIRE(decode_with_dbc(f[0], "ControllerStatus_v5", "control_mean") == 96.0);
  REQUIRE(decode_with_dbc(nf[0], "NavPose_v5", "y") == -2.5);
  REQUIRE(decode_with_dbc(nf[0], "NavPose_v5", "psi") == 3.0);
  REQUIRE(decode_with_dbc(nf[1], "NavVelocity_v5", "w") == -0.25);
  REQUIRE(decode_with_dbc(nf[1], "NavVelocity_v5", "tail") == double(nf[1].data[63]));
}

TEST_CASE("docs/protocol.md carries exactly the message tables the catalogue generates") {
  std::ifstream in(std::string(AUV_SOURCE_DIR) + "/docs/protocol.md", std::ios::binary);
  REQUIRE(in.good());
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string doc = ss.str();
  const std::string begin_mark = "<!-- catalogue:begin";
  const std::size_t b = doc.find(begin_mark);
  REQUIRE(b != std::string::npos);
  const std::size_t body = doc.find("-->\n", b) + 4;
  const std::size_t e = doc.find("<!-- catalogue:end -->");
  REQUIRE(e != std::string::npos);
  // If this fails: regenerate the block with build/host/sim_host/tools/auv_dbc_gen --markdown.
  REQUIRE(doc.substr(body, e - body) == generate_markdown_tables());
}

TEST_CASE("transfer ids are committed only for decodable transfers") {
  // A one-byte frame (tail only) on vehicle 3's force id with the transfer id of that node's
  // next real transfer: undecodable, so the real transfer must not become a "duplicate".
  for (FrameMode mode : {FrameMode::kFd, FrameMode::kClassic}) {
    Encoder enc(mode);
    CanFrame f[kMaxFramesPerTransfer];
    ForceCommand fc;
    fc.stamp = 5000;
    fc.tau << 1, 2, 3, 4, 5;
    const std::size_t n = enc.encode(3, fc, f, kMaxFramesPerTransfer);
    REQUIRE(n >= 1);
    const std::uint8_t tid = f[n - 1].data[f[n - 1].len - 1] & kTransferIdMask;
    Decoder d;
    Decoded m;
    CanFrame stub;
    stub.id = can_id(MessageKind::kForceCommand, 3);
    stub.fd = mode == FrameMode::kFd;
    stub.len = 1;
    stub.data[0] = static_cast<std::uint8_t>(kTailStart | kTailEnd | kTailToggle | tid);
    REQUIRE_FALSE(d.accept(stub, 0, &m));
    REQUIRE(d.drops()[DropReason::kTruncated] == 1);
    REQUIRE(feed(d, frames_of(n, f), 0).size() == 1);
    REQUIRE(d.drops()[DropReason::kDuplicate] == 0);
    // The real transfer is committed: its repeat is a duplicate.
    REQUIRE(feed(d, frames_of(n, f), 0).empty());
    REQUIRE(d.drops()[DropReason::kDuplicate] == n);
  }
}

TEST_CASE("navigation halves pair by stamp and transfer id, orphans are dropped and counted") {
  Encoder enc;
  CanFrame f[4];
  NavSolution genuine;
  genuine.stamp = 20000;
  genuine.eta << 1, 2, 3, 0.1, 0.2;
  genuine.nu << 0.5, 0, 0, 0, 0.01;
  REQUIRE(enc.encode(2, genuine, f, 4) == 2);
  const CanFrame pose = f[0], vel = f[1];
  // An orphan velocity half: same stamp, wild values, another transfer id (the bus has
  // carried a stray or delayed half of an earlier sample).
  NavSolution wild = genuine;
  wild.nu << 40, -40, 40, 10, -10;
  Encoder other;
  REQUIRE(other.encode(2, wild, f, 4) == 2);
  REQUIRE(other.encode(2, wild, f, 4) == 2);  // its transfer id is now genuine's + 1
  const CanFrame orphan = f[1];
  REQUIRE((orphan.data[orphan.len - 1] & kTransferIdMask) !=
          (vel.data[vel.len - 1] & kTransferIdMask));

  SECTION("orphan between the genuine pose and its velocity") {
    Decoder d;
    const auto got = feed(d, {pose, orphan, vel}, 0);
    REQUIRE(got.size() == 1);
    REQUIRE(got[0].nav.nu == genuine.nu);
    REQUIRE(got[0].nav.eta == genuine.eta);
    REQUIRE(d.drops()[DropReason::kOrphan] == 1);
  }
  SECTION("orphan before the genuine pose") {
    Decoder d;
    const auto got = feed(d, {orphan, pose, vel}, 0);
    REQUIRE(got.size() == 1);
    REQUIRE(got[0].nav.nu == genuine.nu);
    REQUIRE(d.drops()[DropReason::kOrphan] == 1);
  }
  SECTION("a pose whose velocity never came is an orphan when the next pose arrives") {
    Decoder d;
    NavSolution next = genuine;
    next.stamp = 40000;
    REQUIRE(enc.encode(2, next, f, 4) == 2);
    const auto got = feed(d, {pose, f[0], f[1]}, 0);
    REQUIRE(got.size() == 1);
    REQUIRE(got[0].nav.stamp == 40000);
    REQUIRE(d.drops()[DropReason::kOrphan] == 1);
  }
}

TEST_CASE("decoder: stamps further ahead of the receive time than allowed are refused") {
  Encoder enc;
  CanFrame f[4];
  Decoder d;
  d.set_max_future(100000);
  Decoded m;
  NavSolution wild;
  wild.stamp = 1000000000;  // 1000 s, received at 1 s
  wild.eta << 1, 2, 3, 0.1, 0.2;
  wild.nu = Vec5::Zero();
  REQUIRE(enc.encode(2, wild, f, 4) == 2);
  REQUIRE(feed(d, frames_of(2, f), 1000000).empty());
  REQUIRE(d.drops()[DropReason::kFuture] == 1);
  // Genuine samples are not stale behind it.
  NavSolution ok = wild;
  for (time_us s : {1000000ull, 1020000ull, 1100000ull}) {
    ok.stamp = s;
    REQUIRE(enc.encode(2, ok, f, 4) == 2);
    REQUIRE(feed(d, frames_of(2, f), 1000000).size() == 1);  // up to now + 100 ms
  }
  REQUIRE(d.drops()[DropReason::kStale] == 0);

  // TimeSync: the first sets the clock; later ones neither go back nor run ahead.
  TimeSync ts;
  ts.time = 5000000;
  REQUIRE(feed(d, frames_of(enc.encode(ts, f, 4), f), 4950000).size() == 1);
  ts.time = 5000000 + 3600000000ull;
  REQUIRE(feed(d, frames_of(enc.encode(ts, f, 4), f), 5000000).empty());
  REQUIRE(d.drops()[DropReason::kFuture] == 2);
  ts.time = 5100000;
  REQUIRE(feed(d, frames_of(enc.encode(ts, f, 4), f), 5000000).size() == 1);
  ts.time = 5000000;
  REQUIRE(feed(d, frames_of(enc.encode(ts, f, 4), f), 5100000).empty());
  REQUIRE(d.drops()[DropReason::kStale] == 1);
  // Only the configured source.
  d.set_time_source(kNodeMission);
  ts.time = 5200000;
  ts.source = node_of_vehicle(4);
  REQUIRE(feed(d, frames_of(enc.encode(ts, f, 4), f), 5100000).empty());
  REQUIRE(d.drops()[DropReason::kSource] == 1);
  ts.source = kNodeMission;
  REQUIRE(feed(d, frames_of(enc.encode(ts, f, 4), f), 5100000).size() == 1);
}

TEST_CASE("every frame of a transfer repeated right after itself: delivered once, N duplicates") {
  // What a CAN retransmission after a lost acknowledgement does to each frame (and what the
  // broadcast_duplicate fault injects): the repeated start frame must not abandon the transfer
  // and the repeated end frame is a duplicate, not a frame out of order.
  for (FrameMode mode : {FrameMode::kFd, FrameMode::kClassic}) {
    Encoder enc(mode);
    CanFrame raw[kMaxFramesPerTransfer];
    const TrajectoryBroadcast a = make_trajectory(2, 11, 1000, 20.0);
    const TrajectoryBroadcast b = make_trajectory(2, 11, 2000, 21.0);
    const auto fa = frames_of(enc.encode(a, raw, kMaxFramesPerTransfer), raw);
    const auto fb = frames_of(enc.encode(b, raw, kMaxFramesPerTransfer), raw);
    REQUIRE(fa.size() >= 3);
    std::vector<CanFrame> twice;
    for (const auto* frames : {&fa, &fb}) {
      for (const CanFrame& f : *frames) {
        twice.push_back(f);
        twice.push_back(f);
      }
    }
    Decoder d;
    const auto got = feed(d, twice, 0);
    REQUIRE(got.size() == 2);
    REQUIRE(same(got[0].trajectory, a));
    REQUIRE(same(got[1].trajectory, b));
    REQUIRE(d.drops()[DropReason::kDuplicate] == fa.size() + fb.size());
    REQUIRE(d.drops().total() == fa.size() + fb.size());
  }
}

TEST_CASE("a wild first TimeSync does not latch the clock") {
  Encoder enc;
  CanFrame f[4];
  TimeSync ts;
  auto sync_at = [&](Decoder& d, time_us t, std::uint64_t now) {
    ts.time = t;
    return feed(d, frames_of(enc.encode(ts, f, 4), f), now).size() == 1;
  };
  SECTION("lockstep from boot: the genuine syncs behind a wild first one are taken") {
    Decoder d;
    d.set_max_future(100000);
    REQUIRE_FALSE(sync_at(d, 1000000000000ull, 0));  // 11.6 days ahead of the receive clock
    REQUIRE(d.drops()[DropReason::kFuture] == 1);
    REQUIRE(sync_at(d, 0, 0));  // plausible against the receive clock: taken at once
    REQUIRE(sync_at(d, 100000, 0));
    REQUIRE(sync_at(d, 200000, 100000));
    REQUIRE(d.drops()[DropReason::kStale] == 0);
    REQUIRE_FALSE(sync_at(d, 1000000000000ull, 200000));  // and later wild ones are refused
  }
  SECTION("free-running: a first sync far ahead of time since boot needs the next to confirm") {
    Decoder d;
    d.set_max_future(100000);
    REQUIRE_FALSE(sync_at(d, 100000000, 1000000));  // mission at 100 s, 1 s after boot
    REQUIRE(sync_at(d, 101000000, 2000000));        // 1 s later by both clocks: confirmed
    REQUIRE(sync_at(d, 102000000, 102000000));
  }
  SECTION("free-running: a wild first sync is replaced by the genuine ones") {
    Decoder d;
    d.set_max_future(100000);
    REQUIRE_FALSE(sync_at(d, 1000000000000ull, 1000000));
    REQUIRE_FALSE(sync_at(d, 100000000, 1500000));  // behind the wild one: the new candidate
    REQUIRE(sync_at(d, 101000000, 2500000));
    REQUIRE(sync_at(d, 101500000, 101450000));
    REQUIRE_FALSE(sync_at(d, 1000000000000ull, 101450000));
    REQUIRE(d.drops()[DropReason::kStale] == 0);
    REQUIRE(d.drops()[DropReason::kFuture] == 3);
  }
  SECTION("a second sync that runs ahead of the receive time elapsed confirms nothing") {
    Decoder d;
    d.set_max_future(100000);
    REQUIRE_FALSE(sync_at(d, 100000000, 1000000));
    REQUIRE_FALSE(sync_at(d, 200000000, 1100000));  // 100 s later after 0.1 s
    REQUIRE(sync_at(d, 200100000, 1200000));        // confirms the second
  }
}

TEST_CASE("a swap of frames k and k+2 passes the toggle check and is caught by the CRC") {
  // The guarantee docs/protocol.md states: the toggle bit catches adjacent swaps, repeats and
  // losses; frames two apart carry the same toggle, so only the transfer CRC-16 rejects them.
  for (FrameMode mode : {FrameMode::kFd, FrameMode::kClassic}) {
    Encoder enc(mode);
    CanFrame raw[kMaxFramesPerTransfer];
    const TrajectoryBroadcast a = make_trajectory(2, 11, 1000, 20.0);
    const auto fa = frames_of(enc.encode(a, raw, kMaxFramesPerTransfer), raw);
    REQUIRE(fa.size() >= 4);
    for (std::size_t k = 1; k + 3 < fa.size(); ++k) {  // continuation frames, not the end
      Decoder d;
      std::vector<CanFrame> swapped = fa;
      std::swap(swapped[k], swapped[k + 2]);
      REQUIRE(feed(d, swapped, 0).empty());
      REQUIRE(d.drops()[DropReason::kCrc] == 1);
      REQUIRE(d.drops().total() == 1);
    }
  }
}

TEST_CASE("Decoder::reset() equals a new decoder") {
  Encoder enc;
  CanFrame f[4];
  Decoder d;
  d.listen_none();
  d.set_max_future(1);
  d.set_time_source(3);
  ForceCommand fc;
  fc.stamp = 5000;
  fc.tau << 1, 2, 3, 4, 5;
  REQUIRE(enc.encode(3, fc, f, 1) == 1);
  Decoded m;
  REQUIRE_FALSE(d.accept(f[0], 0, &m));
  d.reset();
  REQUIRE(d.drops().total() == 0);
  REQUIRE(d.ignored() == 0);
  REQUIRE(d.accept(f[0], 0, &m));  // listening to everything again
  REQUIRE(m.force.tau == fc.tau);
}

TEST_CASE("the status message packed from integers equals the catalogue's signal encoding") {
  // Reference: every field through encode_signal as a physical value (stage times rounded down
  // to the 4 us resolution and saturated to the field, the documented encoding).
  const MessageDef& d = message_def(MessageKind::kControllerStatus);
  auto stage = [](std::uint32_t v) {
    const double x = v > kStageMaxUs ? kStageMaxUs : static_cast<double>(v);
    return std::floor(x / kStageLsbUs) * kStageLsbUs;
  };
  sim::Rng rng(7);
  // Uniform integer in [0, hi] (hi < 2^53 + 2: exact through the double).
  auto pick = [&](std::uint64_t hi) {
    return static_cast<std::uint64_t>(rng.uniform() * (static_cast<double>(hi) + 1.0));
  };
  for (int trial = 0; trial < 200; ++trial) {
    ControllerStatusMsg m;
    m.stamp = pick(std::uint64_t{1} << 53);
    m.mode = static_cast<VehicleMode>(pick(3));
    m.scheme = static_cast<std::uint8_t>(pick(3));
    m.ctrl_status = static_cast<std::uint8_t>(pick(255));
    m.solver_status = static_cast<std::uint8_t>(pick(255));
    m.iterations = static_cast<std::uint16_t>(pick(65535));
    m.deadline_misses = static_cast<std::uint16_t>(pick(65535));
    m.frames_dropped = static_cast<std::uint32_t>(pick(0xFFFFFFFFu));
    m.nav_rx = static_cast<std::uint32_t>(pick(0xFFFFFFFFu));
    m.traj_rx = static_cast<std::uint32_t>(pick(0xFFFFFFFFu));
    StageTiming* st[3] = {&m.decode, &m.control, &m.publish};
    for (StageTiming* s : st) {
      // Around the saturation point half of the time, anywhere the other half.
      const std::uint32_t hi = trial % 2 ? 300000u : 0xFFFFFFFFu;
      s->min_us = static_cast<std::uint32_t>(pick(hi));
      s->max_us = static_cast<std::uint32_t>(pick(hi));
      s->mean_us = static_cast<std::uint32_t>(pick(hi));
    }
    m.neighbours_lost = static_cast<std::uint8_t>(pick(255));
    const double v[20] = {static_cast<double>(m.stamp),
                          static_cast<double>(m.mode),
                          static_cast<double>(m.scheme),
                          static_cast<double>(m.ctrl_status),
                          static_cast<double>(m.solver_status),
                          static_cast<double>(m.iterations),
                          static_cast<double>(m.deadline_misses),
                          static_cast<double>(m.frames_dropped),
                          static_cast<double>(m.nav_rx),
                          static_cast<double>(m.traj_rx),
                          stage(m.decode.min_us),
                          stage(m.decode.max_us),
                          stage(m.decode.mean_us),
                          stage(m.control.min_us),
                          stage(m.control.max_us),
                          stage(m.control.mean_us),
                          stage(m.publish.min_us),
                          stage(m.publish.max_us),
                          stage(m.publish.mean_us),
                          static_cast<double>(m.neighbours_lost)};
    std::uint8_t want[64] = {};
    for (std::uint8_t i = 0; i < d.signal_count; ++i) {
      REQUIRE(encode_signal(d.signals[i], v[i], want, d.fixed_bytes));
    }
    std::uint8_t got[64] = {};
    REQUIRE(pack(m, got, sizeof got) == d.fixed_bytes);
    REQUIRE(std::memcmp(got, want, d.fixed_bytes) == 0);
  }
  // Outside the catalogue's range: refused, as encode_signal refuses it.
  ControllerStatusMsg bad;
  bad.mode = static_cast<VehicleMode>(4);
  std::uint8_t buf[64];
  REQUIRE(pack(bad, buf, sizeof buf) == 0);
  bad = ControllerStatusMsg{};
  bad.stamp = (std::uint64_t{1} << 53) + 1;
  REQUIRE(pack(bad, buf, sizeof buf) == 0);
}

TEST_CASE("the vehicle-sized reassembler: a large session per neighbour, small ones for the rest") {
  static VehicleReassembler rx;  // static: a few kilobytes, off the test's stack
  rx.reset();
  Encoder enc(FrameMode::kFd);
  std::vector<CanFrame> frames;
  CanFrame f[16];
  // Every neighbour's trajectory (multi-frame) interleaved frame by frame with the seven fixed
  // ids: all complete.
  std::vector<std::vector<CanFrame>> traj;
  for (std::uint8_t j = 0; j < VehicleReassembler::kLargeSessions; ++j) {
    const std::size_t n = enc.encode(make_trajectory(j, 11, 1000, 1.0), f, 16);
    REQUIRE(n > 1);
    traj.emplace_back(f, f + n);
  }
  std::vector<CanFrame> fixed;
  TimeSync ts;
  ts.time = 5;
  REQUIRE(enc.encode(ts, f, 16) == 1);
  fixed.push_back(f[0]);
  NavSolution nav;
  nav.stamp = 5;
  REQUIRE(enc.encode(1, nav, f, 16) == 2);
  fixed.push_back(f[0]);
  fixed.push_back(f[1]);
  ModeCommand mc;
  REQUIRE(enc.encode(1, mc, f, 16) == 1);
  fixed.push_back(f[0]);
  ParameterCommand pc;
  pc.value = 1.0;
  REQUIRE(enc.encode(1, pc, f, 16) == 1);
  fixed.push_back(f[0]);
  LeaderReference lr;
  lr.helix = HelixParams{R(30), R(0.0157), R(-0.06), R(0), R(0), R(-6)};
  REQUIRE(enc.encode(lr, f, 16) == 1);
  fixed.push_back(f[0]);
  MissionUploadPart up;
  up.parts = 2;
  up.length = 44;
  REQUIRE(enc.encode(up, f, 16) == 1);
  fixed.push_back(f[0]);
  REQUIRE(fixed.size() == kVehicleFixedIds);
  std::size_t complete = 0;
  DropReason why = DropReason::kMalformed;
  for (std::size_t k = 0; k < 16; ++k) {
    for (const auto& t : traj) {
      if (k < t.size() && rx.accept(t[k], 10, &why) == VehicleReassembler::Result::kComplete) {
        ++complete;
        rx.commit();
      }
    }
    if (k < fixed.size() &&
        rx.accept(fixed[k], 10, &why) == VehicleReassembler::Result::kComplete) {
      ++complete;
      rx.commit();
    }
  }
  REQUIRE(complete == traj.size() + fixed.size());
  // One trajectory id more than there are large sessions: no session (counted by the decoder).
  const std::size_t n =
      enc.encode(make_trajectory(static_cast<std::uint8_t>(traj.size()), 11, 1000, 1.0), f, 16);
  REQUIRE(rx.accept(f[0], 20, &why) == VehicleReassembler::Result::kDropped);
  REQUIRE(why == DropReason::kNoSession);
  REQUIRE(n > 1);
  // After the transfer-id timeout the idle sessions are reused.
  REQUIRE(rx.accept(f[0], 20 + VehicleReassembler::kTimeoutUs + 1, &why) ==
          VehicleReassembler::Result::kInProgress);
}
