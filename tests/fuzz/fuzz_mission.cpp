// libFuzzer target: the mission byte parsers. Two modes, chosen by the first input byte:
//
// Image mode: the rest of the input is a mission image given to decode_mission (the CRC may be
// fixed up first, so the fuzzer gets past it to the counts and values) and, if it decodes, to
// check_mission against one vehicle of a shipped mission scenario. Oracle: an image that
// decodes encodes back to the same bytes (binary64 reals, as on the bus), and a mission that
// passes the check flies a path inside the vehicle's box (sampled: finite, 3-D speed, yaw rate,
// pitch, pitch rate, depth, along-path acceleration).
//
// Upload mode: up to three images (fuzzer bytes, or a shipped scenario's mission with
// fuzzer-chosen fields set to edge values, then perhaps a bit flipped, the CRC fixed up or the
// size changed), each cut into MissionUpload parts under an upload id, and delivered to a
// MissionReceiver as a fuzzer-chosen schedule: single parts of any image in any order,
// repeats, parts for another vehicle, malformed parts (short, oversize, index past the count,
// another count or id), whole images in a fuzzer-chosen order, and control steps (take_due).
// Oracle, after every part: the receiver's counters and answers are those of the assembly rules
// of mission_receiver.hpp, followed by a model of them here (which parts it holds for which
// upload); every completed upload is answered with what decode_mission and check_mission say
// of the bytes the model holds: refused with that reason (never kOk), or accepted with the
// pending path and formation schedule bit for bit the harness's own, inside the box; every
// answer of a refusal carries a reason != ok; a valid image delivered completely (any order,
// repeats and strays between its parts) is accepted; take_due swaps in exactly when the model
// says. A failed oracle aborts (a finding).
//
// AUV_FUZZ_TRACE=1 prints every answer (to see what a seed does: tests/fuzz/mission_seeds.py
// writes the seed corpus).
//
// One target for both modes: the image mode is the upload's last stage on bytes the fuzzer
// controls completely, cheap enough to share the CI slot, and one seed folder holds both.
#include <fuzzer/FuzzedDataProvider.h>

#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "firmware/mission/mission_image.hpp"
#include "firmware/mission/mission_receiver.hpp"
#include "firmware/protocol/crc16.hpp"
#include "sim_host/runner/mission_upload.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

#ifndef AUV_SOURCE_DIR
#define AUV_SOURCE_DIR "."
#endif

namespace {

using namespace auv;

constexpr std::size_t kScenarios = 3;
constexpr std::size_t kVehicles = 4;  // every shipped mission scenario has four
const char* const kScenarioFiles[kScenarios] = {"lawnmower4.toml", "waypoint_diamond_to_line.toml",
                                                "fleet_lost_rejoin.toml"};
std::array<Mission, kScenarios> g_mission;                      // each scenario's mission
std::array<ControllerConfig, kScenarios * kVehicles> g_config;  // each vehicle's, before upload

constexpr std::size_t kImageCap = MissionReceiver::kMaxParts * kMissionUploadPartBytes + 64;
constexpr std::size_t kSources = 3;
constexpr std::size_t kMaxEvents = 64;

bool g_trace = false;

[[noreturn]] void finding(const char* what) {
  std::fprintf(stderr, "mission oracle: %s\n", what);
  std::abort();
}

bool same_bits(const void* a, const void* b, std::size_t n) {
  return std::memcmp(a, b, n) == 0;
}

// One sample of an accepted path against the box check_mission promises (path_limits).
void check_sample(const ReferencePath& p, const PathLimits& lim, double t) {
  const double tol = 1e-9;
  const ReferenceSample s = reference_at(p, static_cast<real_t>(t));
  for (int c = 0; c < 5; ++c) {
    if (!std::isfinite(s.eta[c]) || !std::isfinite(s.eta_dot[c]) || !std::isfinite(s.eta_ddot[c])) {
      std::fprintf(stderr, "t %g: eta %g %g %g %g %g, eta_dot %g %g %g %g %g\n", t, s.eta[0],
                   s.eta[1], s.eta[2], s.eta[3], s.eta[4], s.eta_dot[0], s.eta_dot[1], s.eta_dot[2],
                   s.eta_dot[3], s.eta_dot[4]);
      const RoutePath& r = p.route;
      std::fprintf(stderr, "route: %u segments, length %g, law %g %g %g, %u knots\n", r.count,
                   r.length, r.law.cruise_speed, r.law.start_speed, r.law.ramp_time, r.depth.count);
      finding("an accepted path is not finite");
    }
  }
  const double speed = std::sqrt(s.eta_dot[kX] * s.eta_dot[kX] + s.eta_dot[kY] * s.eta_dot[kY] +
                                 s.eta_dot[kZ] * s.eta_dot[kZ]);
  if (speed > lim.speed_max * (1 + tol)) finding("an accepted path's speed is above the box");
  if (std::fabs(s.eta_dot[kPsi]) > lim.yaw_rate_max * (1 + tol)) {
    finding("an accepted path's yaw rate is above the box");
  }
  if (std::fabs(s.eta[kTheta]) > lim.pitch_max * (1 + tol)) {
    finding("an accepted path's pitch is above the box");
  }
  if (std::fabs(s.eta_dot[kTheta]) > lim.pitch_rate_max * (1 + tol)) {
    finding("an accepted path's pitch rate is above the box");
  }
  const double zt = tol * (1 + std::fabs(s.eta[kZ]));
  if (s.eta[kZ] < lim.z_min - zt || s.eta[kZ] > lim.z_max + zt) {
    finding("an accepted path leaves the depth box");
  }
  if (std::fabs(progress(p.route.law, static_cast<real_t>(t)).s_ddot) > lim.accel_max * (1 + tol)) {
    finding("an accepted path accelerates above its limit");
  }
}

// The time at which the leader reaches arc length s (bisection on the time law, s(t) does not
// decrease), within [0, t_end].
double time_at(const TimeLaw& law, double s, double t_end) {
  double lo = 0, hi = t_end;
  for (int k = 0; k < 64; ++k) {
    const double mid = 0.5 * (lo + hi);
    (static_cast<double>(progress(law, static_cast<real_t>(mid)).s) < s ? lo : hi) = mid;
  }
  return hi;
}

// The accepted path stays inside the box, sampled where its limits bind: through the speed
// ramp, at the start and middle of every segment (a turn's peak curvature), at the steepest
// point and the pitch-rate peaks of every depth interval, and before and after the route.
void check_inside_box(const ReferencePath& p, const PathLimits& lim) {
  if (p.kind != PathKind::kRoute) finding("an accepted mission that is not a route");
  const RoutePath& r = p.route;
  double t_end = static_cast<double>(r.law.ramp_time) +
                 static_cast<double>(r.length) / static_cast<double>(r.law.cruise_speed) + 10;
  if (!std::isfinite(t_end) || t_end > 1e9) t_end = 1e9;
  check_sample(p, lim, -1.0);
  check_sample(p, lim, t_end);
  for (int k = 0; k <= 8; ++k) check_sample(p, lim, static_cast<double>(r.law.ramp_time) * k / 8);
  for (std::size_t k = 0; k < r.count && k < kMaxPathSegments; ++k) {
    const PathSegment& g = r.segment[k];
    for (double f : {0.0, 0.5}) check_sample(p, lim, time_at(r.law, g.s0 + f * g.length, t_end));
  }
  for (std::size_t k = 0; k + 1 < r.depth.count && k + 1 < kMaxDepthKnots; ++k) {
    const double s0 = r.depth.s[k], ds = r.depth.s[k + 1] - s0;
    for (double u : {0.2113248654, 0.5, 0.7886751346}) {
      check_sample(p, lim, time_at(r.law, s0 + u * ds, t_end));
    }
  }
}

bool same_schedule(const OffsetSchedule& a, const OffsetSchedule& b) {
  if (a.count != b.count) return false;
  for (std::size_t k = 0; k < a.count && k < kMaxFormationChanges; ++k) {
    const OffsetChange &x = a.change[k], &y = b.change[k];
    if (!same_bits(&x.start, &y.start, sizeof x.start) ||
        !same_bits(&x.duration, &y.duration, sizeof x.duration) ||
        !same_bits(x.offset.data(), y.offset.data(), sizeof(real_t) * 5)) {
      return false;
    }
    for (std::size_t n = 0; n < kMaxNeighbours; ++n) {
      if (!same_bits(x.relative[n].data(), y.relative[n].data(), sizeof(real_t) * 5)) return false;
    }
  }
  return true;
}

bool same_route(const RoutePath& a, const RoutePath& b) {
  return a.count == b.count &&
         same_bits(a.segment.data(), b.segment.data(), sizeof(PathSegment) * a.count) &&
         same_bits(&a.length, &b.length, sizeof a.length) &&
         same_bits(&a.law, &b.law, sizeof a.law) && a.depth.count == b.depth.count &&
         a.depth.count <= kMaxDepthKnots &&
         same_bits(a.depth.s.data(), b.depth.s.data(), sizeof(real_t) * a.depth.count) &&
         same_bits(a.depth.z.data(), b.depth.z.data(), sizeof(real_t) * a.depth.count);
}

void fix_crc(std::uint8_t* b, std::size_t n) {
  if (n < 2) return;
  const std::uint16_t crc = can::crc16(b, n - 2);
  b[n - 2] = static_cast<std::uint8_t>(crc >> 8);
  b[n - 1] = static_cast<std::uint8_t>(crc & 0xFF);
}

// An edge value for a real field whose value is `v`; `box` is the limit it is checked against
// (0 if none), so values at and just past the limit come up.
real_t edge(FuzzedDataProvider& in, real_t v, real_t box) {
  constexpr double kInf = std::numeric_limits<double>::infinity();
  switch (in.ConsumeIntegralInRange<int>(0, 15)) {
    case 0:
      return R(0);
    case 1:
      return -v;
    case 2:
      return std::nextafter(v, R(kInf));
    case 3:
      return std::nextafter(v, R(-kInf));
    case 4:
      return v * R(2);
    case 5:
      return v * R(0.5);
    case 6:
      return box;
    case 7:
      return std::nextafter(box, R(kInf));
    case 8:
      return std::nextafter(box, R(-kInf));
    case 9:
      return std::numeric_limits<real_t>::quiet_NaN();
    case 10:
      return in.ConsumeBool() ? R(kInf) : R(-kInf);
    case 11:
      return in.ConsumeBool() ? R(1e-300) : R(-1e-300);
    case 12:
      return in.ConsumeBool() ? R(1e300) : R(-1e300);
    case 13:
      return std::numeric_limits<real_t>::denorm_min();
    default:
      return static_cast<real_t>(in.ConsumeFloatingPointInRange<double>(-1e3, 1e3));
  }
}

// Sets one fuzzer-chosen field of m to an edge value. Counts stay within their maxima (above
// them encode_mission writes nothing; the image bytes reach those).
void mutate(FuzzedDataProvider& in, Mission* m, const PathLimits& lim) {
  const std::size_t w = in.ConsumeIntegralInRange<std::size_t>(0, kMaxWaypoints - 1);
  const std::size_t d = in.ConsumeIntegralInRange<std::size_t>(0, kMaxDepthKnots - 1);
  const std::size_t c = in.ConsumeIntegralInRange<std::size_t>(0, kMaxFormationChanges - 1);
  RouteSpec& r = m->route;
  switch (in.ConsumeIntegralInRange<int>(0, 18)) {
    case 0:
      m->version = in.ConsumeIntegral<std::uint8_t>();
      break;
    case 1:
      m->id = in.ConsumeIntegral<std::uint16_t>();
      break;
    case 2:
      m->effective = in.ConsumeBool() ? in.ConsumeIntegralInRange<time_us>(0, 4000000)
                                      : in.ConsumeIntegral<time_us>();
      break;
    case 3:
      m->fleet = in.ConsumeIntegralInRange<std::uint8_t>(0, kMaxMissionFleet);
      break;
    case 4:
      r.count = in.ConsumeIntegralInRange<std::uint8_t>(0, kMaxWaypoints);
      break;
    case 5:
      r.depth.count = in.ConsumeIntegralInRange<std::uint8_t>(0, kMaxDepthKnots);
      break;
    case 6:
      m->change_count = in.ConsumeIntegralInRange<std::uint8_t>(0, kMaxFormationChanges);
      break;
    case 7:
      r.turn_radius = edge(in, r.turn_radius, R(0));
      break;
    case 8:
      r.ramp_length = edge(in, r.ramp_length, R(0));
      break;
    case 9:
      r.law.cruise_speed = edge(in, r.law.cruise_speed, lim.speed_max);
      break;
    case 10:
      r.law.start_speed = edge(in, r.law.start_speed, lim.speed_max);
      break;
    case 11:
      r.law.ramp_time = edge(in, r.law.ramp_time, R(0));
      break;
    case 12:
      r.x[w] = edge(in, r.x[w], R(0));
      break;
    case 13:
      r.y[w] = edge(in, r.y[w], R(0));
      break;
    case 14:
      r.depth.s[d] = edge(in, r.depth.s[d], R(0));
      break;
    case 15:
      r.depth.z[d] = edge(in, r.depth.z[d], in.ConsumeBool() ? lim.z_min : lim.z_max);
      break;
    case 16:
      m->change[c].start = edge(in, m->change[c].start, R(0));
      break;
    case 17:
      m->change[c].duration = edge(in, m->change[c].duration, R(0));
      break;
    default: {
      const std::size_t v = in.ConsumeIntegralInRange<std::size_t>(0, kMaxMissionFleet - 1);
      const int a = in.ConsumeIntegralInRange<int>(0, 4);
      m->change[c].offset[v][a] = edge(in, m->change[c].offset[v][a], R(0));
    }
  }
}

struct Source {
  std::array<std::uint8_t, kImageCap> bytes;
  std::size_t size = 0;
  std::uint16_t upload_id = 0;
  std::size_t parts = 0;
  bool valid = false;  // decodes, names its upload id and passes check_mission here
};

// An image: fuzzer bytes, or a scenario's mission with edge values, perhaps damaged after.
void make_source(FuzzedDataProvider& in, const PathLimits& lim, Source* s) {
  const std::uint8_t kind = in.ConsumeIntegral<std::uint8_t>();
  if (kind % 4 == 0) {
    s->size = in.ConsumeIntegralInRange<std::size_t>(0, kImageCap);
    s->size = in.ConsumeData(s->bytes.data(), s->size);
    if (in.ConsumeBool()) fix_crc(s->bytes.data(), s->size);
  } else {
    Mission m = g_mission[(kind / 4) % kScenarios];
    const int n = in.ConsumeIntegralInRange<int>(0, 4);
    for (int k = 0; k < n; ++k) mutate(in, &m, lim);
    s->size = encode_mission(m, s->bytes.data(), s->bytes.size());
    const std::size_t at = s->size > 0 ? in.ConsumeIntegralInRange<std::size_t>(0, s->size - 1) : 0;
    switch (s->size > 0 ? in.ConsumeIntegralInRange<int>(0, 5) : 0) {
      case 1:  // one bit flipped: a bad CRC
        s->bytes[at] ^= static_cast<std::uint8_t>(1u << in.ConsumeIntegralInRange<int>(0, 7));
        break;
      case 2:  // one byte set, CRC fixed: the decoder's checks behind the CRC
        s->bytes[at] = in.ConsumeIntegral<std::uint8_t>();
        fix_crc(s->bytes.data(), s->size);
        break;
      case 3: {  // the size changed, CRC fixed
        const std::size_t n_new = in.ConsumeIntegralInRange<std::size_t>(0, kImageCap);
        for (std::size_t b = s->size; b < n_new; ++b) s->bytes[b] = static_cast<std::uint8_t>(b);
        s->size = n_new;
        fix_crc(s->bytes.data(), s->size);
        break;
      }
      default:
        break;
    }
  }
  s->upload_id = in.ConsumeBool() || s->size < 3
                     ? in.ConsumeIntegral<std::uint16_t>()
                     : static_cast<std::uint16_t>(s->bytes[1] | (s->bytes[2] << 8));
  s->parts = mission_part_count(s->size);
  s->valid = false;
}

// The receiver's assembly rules (mission_receiver.hpp), as the oracle knows them.
struct ReceiverModel {
  struct Identity {
    std::uint16_t id = 0;
    std::uint8_t version = 0;
    std::uint16_t crc = 0;
    bool operator==(const Identity& o) const {
      return id == o.id && version == o.version && crc == o.crc;
    }
  };
  bool assembling = false;
  std::uint16_t id = 0;
  std::uint8_t parts = 0;
  std::array<bool, 256> have{};
  std::size_t received = 0;
  std::size_t size = 0;
  std::array<std::uint8_t, kMissionMaxBytes> image{};
  bool pending = false;
  time_us effective = 0;
  Identity pending_id, active_id;
  bool have_active = false;
  MissionRxCounters counters;
};

struct Harness {
  MissionReceiver* rx;
  const ControllerConfig* cfg;
  PathLimits lim;
  ReceiverModel model;
  ReferencePath path;  // the harness's own check of the last completed upload
  OffsetSchedule schedule;

  static std::uint16_t crc_of(const std::uint8_t* b, std::size_t n) {
    return n >= 2 ? static_cast<std::uint16_t>((b[n - 2] << 8) | b[n - 1]) : 0;
  }

  // What the receiver must answer for the upload the model holds, now complete.
  MissionAck expected_answer() {
    ReceiverModel& m = model;
    MissionAck a;
    a.mission_id = m.id;
    a.version = m.image[0];
    static Mission decoded;
    decoded = Mission{};
    MissionVerdict v = decode_mission(m.image.data(), m.size, &decoded);
    if (v.reason == MissionReason::kOk && decoded.id != m.id) v.reason = MissionReason::kMalformed;
    const ReceiverModel::Identity got{m.id, m.image[0], crc_of(m.image.data(), m.size)};
    if (v.reason == MissionReason::kOk && m.have_active && !m.pending && got == m.active_id) {
      a.state = MissionState::kActive;
      ++m.counters.accepted;
      return a;
    }
    if (v.reason == MissionReason::kOk) v = check_mission(decoded, *cfg, &path, &schedule);
    a.reason = static_cast<std::uint8_t>(v.reason);
    a.detail = v.detail;
    if (v.reason != MissionReason::kOk) {
      a.state = MissionState::kRefused;
      ++m.counters.refused;
      return a;
    }
    a.state = MissionState::kPending;
    m.pending = true;
    m.effective = decoded.effective;
    m.pending_id = got;
    ++m.counters.accepted;
    return a;
  }

  // Delivers one part and checks the receiver against the model. True if this part completed
  // an upload; *completed is then its final answer's state.
  bool deliver(const MissionUploadPart& p, std::uint8_t vehicle, MissionState* completed) {
    ReceiverModel& m = model;
    MissionAck want[2];
    std::size_t n_want = 0;
    bool complete = false;
    const std::size_t pb = kMissionUploadPartBytes;
    const bool last = p.part + 1 == p.parts;
    const std::size_t at = static_cast<std::size_t>(p.part) * pb;
    if (p.target != kMissionTargetAll && p.target != vehicle) {
      ++m.counters.other_target;
    } else if (p.part >= p.parts || p.length == 0 || p.length > pb || (!last && p.length != pb)) {
      ++m.counters.short_part;
    } else if (static_cast<std::size_t>(p.parts - 1) * pb + 1 > kMissionMaxBytes ||
               at + p.length > kMissionMaxBytes) {
      ++m.counters.oversize;
      if (last) {
        want[n_want].mission_id = p.mission_id;
        want[n_want].reason = static_cast<std::uint8_t>(MissionReason::kMalformed);
        want[n_want++].state = MissionState::kRefused;
        ++m.counters.refused;
      }
    } else {
      if (!m.assembling || p.mission_id != m.id || p.parts != m.parts) {
        if (m.assembling && m.received > 0) {
          ++m.counters.incomplete;
          want[n_want].mission_id = m.id;
          want[n_want].reason = static_cast<std::uint8_t>(MissionReason::kIncomplete);
          want[n_want++].state = MissionState::kRefused;
        }
        m.assembling = true;
        m.id = p.mission_id;
        m.parts = p.parts;
        m.have.fill(false);
        m.received = 0;
      }
      if (m.have[p.part]) {
        ++m.counters.duplicate;
      } else {
        std::memcpy(m.image.data() + at, p.data.data(), p.length);
        m.have[p.part] = true;
        ++m.received;
        ++m.counters.parts;
        if (last) m.size = at + p.length;
        if (m.received == m.parts) {
          m.assembling = false;
          want[n_want++] = expected_answer();
          complete = true;
        }
      }
    }
    MissionAck got[2];
    const std::size_t n_got = rx->on_part(p, vehicle, *cfg, got);
    if (n_got != n_want) finding("the number of answers to a part is not the rules'");
    for (std::size_t k = 0; k < n_got; ++k) {
      const MissionAck &g = got[k], &w = want[k];
      if (g_trace) {
        std::fprintf(stderr, "answer: mission %u state %u reason %u (%s) detail %u\n", g.mission_id,
                     static_cast<unsigned>(g.state), g.reason,
                     to_string(static_cast<MissionReason>(g.reason)), g.detail);
      }
      if (g.state == MissionState::kRefused && g.reason == 0) finding("a refusal without reason");
      if (g.state != MissionState::kRefused && g.reason != 0) finding("an acceptance with reason");
      if (g.mission_id != w.mission_id || g.state != w.state || g.reason != w.reason ||
          g.detail != w.detail) {
        std::fprintf(stderr, "answer id %u state %u reason %u detail %u, want %u %u %u %u\n",
                     g.mission_id, static_cast<unsigned>(g.state), g.reason, g.detail, w.mission_id,
                     static_cast<unsigned>(w.state), w.reason, w.detail);
        finding("an answer is not what the image's decode and check say");
      }
      const bool final_answer = complete && k + 1 == n_got;
      if (final_answer && g.version != w.version) finding("an answer's version is not the image's");
    }
    if (complete && got[n_got - 1].state == MissionState::kPending) {
      if (!rx->has_pending()) finding("an accepted mission is not pending");
      if (!same_route(rx->pending_path().route, path.route) ||
          !same_schedule(rx->pending_schedule(), schedule)) {
        finding("the accepted mission is not the one its image describes");
      }
      check_inside_box(rx->pending_path(), lim);
    }
    check_counters();
    if (complete) *completed = got[n_got - 1].state;
    return complete;
  }

  void step(time_us t) {
    ReceiverModel& m = model;
    const bool due = m.pending && t >= m.effective;
    if (rx->take_due(t) != due) finding("take_due disagrees with the accepted mission's time");
    if (due) {
      m.pending = false;
      m.have_active = true;
      m.active_id = m.pending_id;
      ++m.counters.swaps;
      const MissionAck a = rx->active_ack();
      if (a.state != MissionState::kActive || a.mission_id != m.active_id.id ||
          a.version != m.active_id.version) {
        finding("the active answer does not name the mission swapped in");
      }
    }
    check_counters();
  }

  void check_counters() const {
    const MissionRxCounters &a = rx->counters(), &b = model.counters;
    if (a.parts != b.parts || a.other_target != b.other_target || a.duplicate != b.duplicate ||
        a.short_part != b.short_part || a.oversize != b.oversize || a.incomplete != b.incomplete ||
        a.accepted != b.accepted || a.refused != b.refused || a.swaps != b.swaps) {
      finding("the receiver's counters do not account for the parts and uploads");
    }
  }
};

// Image mode: decode, round trip, check, box.
void run_image(FuzzedDataProvider& in, const ControllerConfig& cfg) {
  const bool fix = in.ConsumeBool();
  // The image in a heap block of its exact size, so that ASan sees a read past its end.
  std::vector<std::uint8_t> buf = in.ConsumeRemainingBytes<std::uint8_t>();
  const std::size_t n = buf.size();
  if (fix) fix_crc(buf.data(), n);
  static Mission m;
  m = Mission{};
  const MissionVerdict v = decode_mission(buf.data(), n, &m);
  if (v.reason != MissionReason::kOk) {
    if (v.detail != 0) finding("a decode refusal with a detail");
    return;
  }
#if !defined(AUV_REAL_FLOAT)  // (float reals do not hold the binary64 values)
  static std::array<std::uint8_t, kMissionMaxBytes> again;
  const std::size_t n2 = encode_mission(m, again.data(), again.size());
  if (n2 != n || std::memcmp(again.data(), buf.data(), n) != 0) {
    finding("a decoded image does not encode back to its bytes");
  }
#endif
  static ReferencePath path;
  static OffsetSchedule schedule;
  const MissionVerdict c = check_mission(m, cfg, &path, &schedule);
  if (g_trace) std::fprintf(stderr, "image: check %s\n", to_string(c.reason));
  if (c.reason == MissionReason::kOk) check_inside_box(path, path_limits(cfg.limits));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  const char* e = std::getenv("AUV_FUZZ_TRACE");
  g_trace = e != nullptr && e[0] == '1';
  for (std::size_t k = 0; k < kScenarios; ++k) {
    const sim::Scenario s = sim::load_scenario(std::string(AUV_SOURCE_DIR) +
                                               "/sim_host/scenarios/" + kScenarioFiles[k]);
    if (s.vehicles.size() != kVehicles || !sim::scenario_mission(s, &g_mission[k])) std::abort();
    for (std::size_t v = 0; v < kVehicles; ++v) {
      g_config[k * kVehicles + v] = sim::boot_config(s, sim::controller_config(s, v));
    }
  }
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  const std::uint8_t mode = in.ConsumeIntegral<std::uint8_t>();
  const std::size_t which = in.ConsumeIntegralInRange<std::size_t>(0, g_config.size() - 1);
  const ControllerConfig& cfg = g_config[which];
  if (mode % 4 == 0) {
    run_image(in, cfg);
    return 0;
  }
  const std::uint8_t vehicle = cfg.vehicle_index;
  static MissionReceiver rx;
  rx.reset();
  static Harness h;
  h.rx = &rx;
  h.cfg = &cfg;
  h.lim = path_limits(cfg.limits);
  h.model = ReceiverModel{};

  static std::array<Source, kSources> src;
  const std::size_t n_src = in.ConsumeIntegralInRange<std::size_t>(1, kSources);
  for (std::size_t j = 0; j < n_src; ++j) {
    make_source(in, h.lim, &src[j]);
    if (g_trace) {
      std::fprintf(stderr, "image %zu: %zu bytes, %zu parts, upload id %u\n", j, src[j].size,
                   src[j].parts, src[j].upload_id);
    }
    // Valid here: decodes, names its upload id and passes this vehicle's check.
    static Mission m;
    static ReferencePath path;
    static OffsetSchedule schedule;
    src[j].valid =
        src[j].parts > 0 &&
        decode_mission(src[j].bytes.data(), src[j].size, &m).reason == MissionReason::kOk &&
        m.id == src[j].upload_id &&
        check_mission(m, cfg, &path, &schedule).reason == MissionReason::kOk;
  }
  const std::uint8_t other = static_cast<std::uint8_t>((vehicle + 1) % kVehicles);
  auto target = [&](std::uint8_t sel) {
    return sel % 4 == 0 ? other : sel % 4 == 1 ? vehicle : kMissionTargetAll;
  };
  time_us t = 1000000;
  MissionState done = MissionState::kRefused;
  for (std::size_t ev = 0; ev < kMaxEvents && in.remaining_bytes() > 0; ++ev) {
    const std::uint8_t op = in.ConsumeIntegral<std::uint8_t>();
    const Source& s = src[(op >> 3) % n_src];
    MissionUploadPart p;
    switch (op % 8) {
      case 0:
      case 1:
      case 2: {  // one part, to us, to all, or to another vehicle
        if (s.parts == 0) break;
        const std::size_t k = in.ConsumeIntegralInRange<std::size_t>(0, s.parts - 1);
        if (!make_mission_part(s.bytes.data(), s.size, s.upload_id, kMissionTargetAll, k, &p)) {
          finding("make_mission_part refused a part of its own count");
        }
        p.target = target(in.ConsumeIntegral<std::uint8_t>());
        (void)h.deliver(p, vehicle, &done);
        break;
      }
      case 3: {  // a malformed part
        if (s.parts == 0) break;
        const std::size_t k = in.ConsumeIntegralInRange<std::size_t>(0, s.parts - 1);
        (void)make_mission_part(s.bytes.data(), s.size, s.upload_id, kMissionTargetAll, k, &p);
        const std::uint8_t v = in.ConsumeIntegral<std::uint8_t>();
        switch (in.ConsumeIntegralInRange<int>(0, 4)) {
          case 0:
            p.length = v;  // short, empty or oversize
            break;
          case 1:
            p.part = static_cast<std::uint8_t>(p.parts + v % (256 - p.parts));  // past the count
            break;
          case 2:
            p.parts = v;  // another count
            break;
          case 3:
            p.parts = static_cast<std::uint8_t>(MissionReceiver::kMaxParts + 1 +
                                                v % (255 - MissionReceiver::kMaxParts));
            if (in.ConsumeBool()) p.part = static_cast<std::uint8_t>(p.parts - 1);
            break;
          default:
            p.mission_id = static_cast<std::uint16_t>(p.mission_id ^ (1u + v));  // another id
        }
        (void)h.deliver(p, vehicle, &done);
        break;
      }
      case 4:
      case 5: {  // a whole image in a fuzzer-chosen order, repeats and strays between its parts
        if (s.parts == 0) break;
        std::array<std::uint8_t, 256> order;
        for (std::size_t k = 0; k < s.parts; ++k) order[k] = static_cast<std::uint8_t>(k);
        for (std::size_t k = s.parts; k-- > 1;) {
          const std::size_t j = in.ConsumeIntegralInRange<std::size_t>(0, k);
          std::swap(order[k], order[j]);
        }
        // It starts an upload of its own unless the receiver holds parts of the same shape.
        const bool fresh = !h.model.assembling || h.model.id != s.upload_id ||
                           h.model.parts != s.parts || h.model.received == 0;
        const bool to_all = (op % 8) == 4;
        bool completed = false;
        done = MissionState::kRefused;
        for (std::size_t k = 0; k < s.parts; ++k) {
          (void)make_mission_part(s.bytes.data(), s.size, s.upload_id,
                                  to_all ? kMissionTargetAll : vehicle, order[k], &p);
          const std::uint8_t extra = in.ConsumeIntegral<std::uint8_t>();
          const int reps = extra % 8 == 1 ? 2 : 1;
          for (int r = 0; r < reps; ++r) completed = h.deliver(p, vehicle, &done) || completed;
          if (extra % 8 == 2) {  // a stray: the same part for another vehicle
            p.target = other;
            (void)h.deliver(p, vehicle, &done);
          }
        }
        if (fresh && s.valid &&
            (!completed || (done != MissionState::kPending && done != MissionState::kActive))) {
          finding("a valid image delivered completely was not accepted");
        }
        break;
      }
      default: {  // a control step
        time_us to = t;
        switch (in.ConsumeIntegralInRange<int>(0, 3)) {
          case 0:
            to = t + 100000;
            break;
          case 1:
            to = h.model.effective;
            break;
          case 2:
            to = h.model.effective > 0 ? h.model.effective - 1 : 0;
            break;
          default:
            to = t + (time_us{1} << in.ConsumeIntegralInRange<int>(0, 62));
        }
        if (to > t) t = to;
        h.step(t);
      }
    }
  }
  return 0;
}
