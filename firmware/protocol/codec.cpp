#include "firmware/protocol/codec.hpp"

#include <array>
#include <cstring>

#include "firmware/protocol/signal_codec.hpp"
#include "hal/can_frame.hpp"

namespace auv::can {
namespace {

// One signal's value: integer signals (is_integer_signal: counters, stamps, indices) carry an
// integer, exactly and without floating-point arithmetic; every other signal its physical value.
struct Field {
  std::uint64_t integer = 0;
  double value = 0;
};
Field integer(std::uint64_t v) {
  Field f;
  f.integer = v;
  return f;
}
Field physical(double v) {
  Field f;
  f.value = v;
  return f;
}

bool encode_field(const SignalDef& s, const Field& f, std::uint8_t* buf, std::size_t size,
                  std::size_t base_bit = 0) {
  return is_integer_signal(s) ? encode_unsigned(s, f.integer, buf, size, base_bit)
                              : encode_signal(s, f.value, buf, size, base_bit);
}

bool decode_field(const SignalDef& s, const std::uint8_t* buf, std::size_t size, Field* f) {
  return is_integer_signal(s) ? decode_unsigned(s, buf, size, &f->integer)
                              : decode_signal(s, buf, size, &f->value);
}

// Packs the fixed part of d from values[] (in table order). Zeroes the fixed bytes first.
std::size_t pack_fixed(const MessageDef& d, const Field* values, std::uint8_t* buf,
                       std::size_t cap) {
  if (cap < d.fixed_bytes) return 0;
  std::memset(buf, 0, d.fixed_bytes);
  for (std::uint8_t i = 0; i < d.signal_count; ++i) {
    if (!encode_field(d.signals[i], values[i], buf, d.fixed_bytes)) return 0;
  }
  return d.fixed_bytes;
}

// Padding allowance: a transfer's last frame is padded to a valid CAN FD length, so a
// payload may carry up to one frame of trailing bytes beyond what the message needs.
UnpackResult check_size(std::size_t n, std::size_t need) {
  if (n < need) return UnpackResult::kTruncated;
  if (n - need >= kFdMaxLen) return UnpackResult::kMalformed;
  return UnpackResult::kOk;
}

UnpackResult unpack_fixed(const MessageDef& d, const std::uint8_t* buf, std::size_t n,
                          Field* values, bool exact_size) {
  if (exact_size) {
    const UnpackResult r = check_size(n, d.fixed_bytes);
    if (r != UnpackResult::kOk) return r;
  } else if (n < d.fixed_bytes) {
    return UnpackResult::kTruncated;
  }
  for (std::uint8_t i = 0; i < d.signal_count; ++i) {
    if (!decode_field(d.signals[i], buf, d.fixed_bytes, &values[i]))
      return UnpackResult::kOutOfRange;
  }
  return UnpackResult::kOk;
}

double d(real_t v) {
  return static_cast<double>(v);
}
real_t r(double v) {
  return static_cast<real_t>(v);
}

std::size_t pack_stamped_vec(MessageKind k, time_us stamp, const Vec5& v, std::uint8_t* buf,
                             std::size_t cap) {
  const Field values[6] = {integer(stamp),    physical(d(v[0])), physical(d(v[1])),
                           physical(d(v[2])), physical(d(v[3])), physical(d(v[4]))};
  return pack_fixed(message_def(k), values, buf, cap);
}

UnpackResult unpack_stamped_vec(MessageKind k, const std::uint8_t* buf, std::size_t n,
                                time_us* stamp, Vec5* v) {
  Field values[6];
  const UnpackResult res = unpack_fixed(message_def(k), buf, n, values, true);
  if (res != UnpackResult::kOk) return res;
  *stamp = values[0].integer;
  for (int a = 0; a < 5; ++a) (*v)[a] = r(values[a + 1].value);
  return res;
}

}  // namespace

std::size_t pack(const TimeSync& m, std::uint8_t* buf, std::size_t cap) {
  const Field v[4] = {integer(m.time), integer(m.sequence), integer(m.flags), integer(m.source)};
  return pack_fixed(message_def(MessageKind::kTimeSync), v, buf, cap);
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, TimeSync* out) {
  Field v[4];
  const UnpackResult res = unpack_fixed(message_def(MessageKind::kTimeSync), buf, n, v, true);
  if (res != UnpackResult::kOk) return res;
  out->time = v[0].integer;
  out->sequence = static_cast<std::uint32_t>(v[1].integer);
  out->flags = static_cast<std::uint8_t>(v[2].integer);
  out->source = static_cast<std::uint8_t>(v[3].integer);
  return res;
}

std::size_t pack(const LeaderReference& m, std::uint8_t* buf, std::size_t cap) {
  const HelixParams& h = m.helix;
  const Field v[6] = {physical(d(h.radius)),     physical(d(h.angular_rate)),
                      physical(d(h.climb_rate)), physical(d(h.x_centre)),
                      physical(d(h.y_centre)),   physical(d(h.z0))};
  return pack_fixed(message_def(MessageKind::kLeaderReference), v, buf, cap);
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, LeaderReference* out) {
  Field v[6];
  const UnpackResult res =
      unpack_fixed(message_def(MessageKind::kLeaderReference), buf, n, v, true);
  if (res != UnpackResult::kOk) return res;
  out->helix = HelixParams{r(v[0].value), r(v[1].value), r(v[2].value),
                           r(v[3].value), r(v[4].value), r(v[5].value)};
  return res;
}

std::size_t pack(const ModeCommand& m, std::uint8_t* buf, std::size_t cap) {
  const Field v[2] = {integer(static_cast<std::uint64_t>(m.mode)), integer(m.scheme)};
  return pack_fixed(message_def(MessageKind::kModeCommand), v, buf, cap);
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ModeCommand* out) {
  Field v[2];
  const UnpackResult res = unpack_fixed(message_def(MessageKind::kModeCommand), buf, n, v, true);
  if (res != UnpackResult::kOk) return res;
  out->mode = static_cast<VehicleMode>(static_cast<std::uint8_t>(v[0].integer));
  out->scheme = static_cast<std::uint8_t>(v[1].integer);
  return res;
}

std::size_t pack(const ParameterCommand& m, std::uint8_t* buf, std::size_t cap) {
  const Field v[2] = {integer(static_cast<std::uint64_t>(m.id)), physical(m.value)};
  return pack_fixed(message_def(MessageKind::kParameterCommand), v, buf, cap);
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ParameterCommand* out) {
  Field v[2];
  const UnpackResult res =
      unpack_fixed(message_def(MessageKind::kParameterCommand), buf, n, v, true);
  if (res != UnpackResult::kOk) return res;
  out->id = static_cast<ParameterId>(static_cast<std::uint8_t>(v[0].integer));
  out->value = v[1].value;
  return res;
}

std::size_t pack(const NavPose& m, std::uint8_t* buf, std::size_t cap) {
  return pack_stamped_vec(MessageKind::kNavPose, m.stamp, m.eta, buf, cap);
}
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, NavPose* out) {
  return unpack_stamped_vec(MessageKind::kNavPose, buf, n, &out->stamp, &out->eta);
}
std::size_t pack(const NavVelocity& m, std::uint8_t* buf, std::size_t cap) {
  return pack_stamped_vec(MessageKind::kNavVelocity, m.stamp, m.nu, buf, cap);
}
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, NavVelocity* out) {
  return unpack_stamped_vec(MessageKind::kNavVelocity, buf, n, &out->stamp, &out->nu);
}
std::size_t pack(const ForceCommand& m, std::uint8_t* buf, std::size_t cap) {
  return pack_stamped_vec(MessageKind::kForceCommand, m.stamp, m.tau, buf, cap);
}
UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ForceCommand* out) {
  return unpack_stamped_vec(MessageKind::kForceCommand, buf, n, &out->stamp, &out->tau);
}

namespace {
std::uint32_t stage_field(double us_value) {
  return static_cast<std::uint32_t>(us_value);
}
// The status message is all unsigned integers (counters, modes, stage times in 4 us steps), so
// it is packed from integers: exactly what encode_signal makes of the same values, without a
// floating-point operation (a float build sends it every step without software doubles).
constexpr std::size_t kStatusSignals = count_of(kControllerStatusSignals);
constexpr bool status_is_unsigned() {
  for (const SignalDef& d : kControllerStatusSignals) {
    if (d.type != SignalType::kUnsigned || d.offset != 0 || d.min != 0) return false;
  }
  return true;
}
static_assert(status_is_unsigned(), "the integer status packer needs unsigned, unshifted signals");
// Largest raw value of each signal (its physical maximum over its scale), at compile time.
constexpr std::array<std::uint64_t, kStatusSignals> status_raw_max() {
  std::array<std::uint64_t, kStatusSignals> m{};
  for (std::size_t i = 0; i < kStatusSignals; ++i) {
    m[i] = static_cast<std::uint64_t>(kControllerStatusSignals[i].max /
                                      kControllerStatusSignals[i].scale);
  }
  return m;
}
constexpr std::array<std::uint64_t, kStatusSignals> kStatusRawMax = status_raw_max();
constexpr std::uint32_t kStageLsb = static_cast<std::uint32_t>(kStageLsbUs);
static_assert(static_cast<double>(kStageLsb) == kStageLsbUs, "stage resolution is whole us");
constexpr bool stage_fields_alike() {
  for (std::size_t i = 10; i < 19; ++i) {
    if (kStatusRawMax[i] != kStatusRawMax[10] || kControllerStatusSignals[i].scale != kStageLsbUs) {
      return false;
    }
  }
  return kStatusSignals == 20;
}
static_assert(stage_fields_alike(), "signals 10..18 are the nine stage times, 19 the lost links");
// A stage time as its raw field: rounded down to the 4 us resolution, saturated to the field.
std::uint64_t stage_raw(std::uint32_t v) {
  const std::uint64_t raw = v / kStageLsb;
  return raw > kStatusRawMax[10] ? kStatusRawMax[10] : raw;
}
}  // namespace

std::size_t pack(const ControllerStatusMsg& m, std::uint8_t* buf, std::size_t cap) {
  const MessageDef& d = message_def(MessageKind::kControllerStatus);
  const std::uint64_t raw[kStatusSignals] = {m.stamp,
                                             static_cast<std::uint64_t>(m.mode),
                                             m.scheme,
                                             m.ctrl_status,
                                             m.solver_status,
                                             m.iterations,
                                             m.deadline_misses,
                                             m.frames_dropped,
                                             m.nav_rx,
                                             m.traj_rx,
                                             stage_raw(m.decode.min_us),
                                             stage_raw(m.decode.max_us),
                                             stage_raw(m.decode.mean_us),
                                             stage_raw(m.control.min_us),
                                             stage_raw(m.control.max_us),
                                             stage_raw(m.control.mean_us),
                                             stage_raw(m.publish.min_us),
                                             stage_raw(m.publish.max_us),
                                             stage_raw(m.publish.mean_us),
                                             m.neighbours_lost};
  if (cap < d.fixed_bytes) return 0;
  std::memset(buf, 0, d.fixed_bytes);
  for (std::size_t i = 0; i < kStatusSignals; ++i) {
    if (raw[i] > kStatusRawMax[i]) return 0;  // outside the catalogue's range, as encode_signal
    if (!put_bits(buf, d.fixed_bytes, d.signals[i].start_bit, d.signals[i].bits, raw[i])) return 0;
  }
  return d.fixed_bytes;
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, ControllerStatusMsg* out) {
  Field v[20];
  const UnpackResult res =
      unpack_fixed(message_def(MessageKind::kControllerStatus), buf, n, v, true);
  if (res != UnpackResult::kOk) return res;
  out->stamp = v[0].integer;
  out->mode = static_cast<VehicleMode>(static_cast<std::uint8_t>(v[1].integer));
  out->scheme = static_cast<std::uint8_t>(v[2].integer);
  out->ctrl_status = static_cast<std::uint8_t>(v[3].integer);
  out->solver_status = static_cast<std::uint8_t>(v[4].integer);
  out->iterations = static_cast<std::uint16_t>(v[5].integer);
  out->deadline_misses = static_cast<std::uint16_t>(v[6].integer);
  out->frames_dropped = static_cast<std::uint32_t>(v[7].integer);
  out->nav_rx = static_cast<std::uint32_t>(v[8].integer);
  out->traj_rx = static_cast<std::uint32_t>(v[9].integer);
  out->neighbours_lost = static_cast<std::uint8_t>(v[19].integer);
  StageTiming* st[3] = {&out->decode, &out->control, &out->publish};
  for (int s = 0; s < 3; ++s) {
    st[s]->min_us = stage_field(v[10 + 3 * s].value);
    st[s]->max_us = stage_field(v[11 + 3 * s].value);
    st[s]->mean_us = stage_field(v[12 + 3 * s].value);
  }
  return res;
}

std::size_t pack(const TrajectoryBroadcast& m, std::uint8_t* buf, std::size_t cap) {
  const MessageDef& def = message_def(MessageKind::kTrajectory);
  if (m.length == 0 || m.length > def.group_max) return 0;
  const std::size_t total = def.fixed_bytes + static_cast<std::size_t>(m.length) * def.group_bytes;
  if (cap < total) return 0;
  const Field head[4] = {integer(m.vehicle_index), integer(m.length), integer(m.stamp),
                         integer(m.period)};
  if (pack_fixed(def, head, buf, cap) == 0) return 0;
  std::memset(buf + def.fixed_bytes, 0, total - def.fixed_bytes);
  for (std::uint8_t k = 0; k < m.length; ++k) {
    const std::size_t base = (def.fixed_bytes + static_cast<std::size_t>(k) * def.group_bytes) * 8;
    for (std::uint8_t s = 0; s < def.group_count; ++s) {
      if (!encode_signal(def.group[s], d(m.eta[k][s]), buf, total, base)) return 0;
    }
  }
  return total;
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, TrajectoryBroadcast* out) {
  const MessageDef& def = message_def(MessageKind::kTrajectory);
  Field head[4];
  // The header's length field is range-checked by the catalogue (1 .. kMaxHorizon + 1) and
  // then checked against the bytes actually received: it is never trusted on its own.
  const UnpackResult hr = unpack_fixed(def, buf, n, head, false);
  if (hr != UnpackResult::kOk) return hr;
  const auto length = static_cast<std::uint8_t>(head[def.count_signal].integer);
  const std::size_t need = def.fixed_bytes + static_cast<std::size_t>(length) * def.group_bytes;
  const UnpackResult sr = check_size(n, need);
  if (sr != UnpackResult::kOk) return sr;
  for (std::uint8_t k = 0; k < length; ++k) {
    const std::size_t base = (def.fixed_bytes + static_cast<std::size_t>(k) * def.group_bytes) * 8;
    for (std::uint8_t s = 0; s < def.group_count; ++s) {
      double v = 0;
      if (!decode_signal(def.group[s], buf, need, &v, base)) return UnpackResult::kOutOfRange;
      out->eta[k][s] = r(v);
    }
  }
  out->vehicle_index = static_cast<std::uint8_t>(head[0].integer);
  out->length = length;
  out->stamp = head[2].integer;
  out->period = head[3].integer;
  return UnpackResult::kOk;
}

static_assert(kMissionPartBytes == kMissionUploadPartBytes,
              "the catalogue's mission part size is the message's");

std::size_t pack(const MissionUploadPart& m, std::uint8_t* buf, std::size_t cap) {
  const MessageDef& def = message_def(MessageKind::kMissionUpload);
  const Field v[5] = {integer(m.mission_id), integer(m.target), integer(m.part), integer(m.parts),
                      integer(m.length)};
  // pack_fixed zeroes the whole fixed part, data bytes included, before the header goes in.
  const std::size_t n = pack_fixed(def, v, buf, cap);
  if (n == 0 || m.part >= m.parts) return 0;
  std::memcpy(buf + kMissionPartHeaderBytes, m.data.data(), m.length);
  return n;
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, MissionUploadPart* out) {
  const MessageDef& def = message_def(MessageKind::kMissionUpload);
  Field v[5];
  const UnpackResult res = unpack_fixed(def, buf, n, v, true);
  if (res != UnpackResult::kOk) return res;
  out->mission_id = static_cast<std::uint16_t>(v[0].integer);
  out->target = static_cast<std::uint8_t>(v[1].integer);
  out->part = static_cast<std::uint8_t>(v[2].integer);
  out->parts = static_cast<std::uint8_t>(v[3].integer);
  out->length = static_cast<std::uint8_t>(v[4].integer);
  if (out->part >= out->parts) return UnpackResult::kOutOfRange;
  const std::uint8_t* data = buf + kMissionPartHeaderBytes;
  for (std::size_t k = out->length; k < kMissionPartBytes; ++k) {
    if (data[k] != 0) return UnpackResult::kMalformed;
  }
  std::memcpy(out->data.data(), data, kMissionPartBytes);
  return UnpackResult::kOk;
}

std::size_t pack(const MissionAck& m, std::uint8_t* buf, std::size_t cap) {
  const Field v[5] = {integer(m.mission_id), integer(m.version), integer(m.reason),
                      integer(m.detail), integer(static_cast<std::uint64_t>(m.state))};
  return pack_fixed(message_def(MessageKind::kMissionAck), v, buf, cap);
}

UnpackResult unpack(const std::uint8_t* buf, std::size_t n, MissionAck* out) {
  Field v[5];
  const UnpackResult res = unpack_fixed(message_def(MessageKind::kMissionAck), buf, n, v, true);
  if (res != UnpackResult::kOk) return res;
  out->mission_id = static_cast<std::uint16_t>(v[0].integer);
  out->version = static_cast<std::uint8_t>(v[1].integer);
  out->reason = static_cast<std::uint8_t>(v[2].integer);
  out->detail = static_cast<std::uint8_t>(v[3].integer);
  out->state = static_cast<MissionState>(static_cast<std::uint8_t>(v[4].integer));
  return res;
}

}  // namespace auv::can
