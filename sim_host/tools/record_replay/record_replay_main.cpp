// auv_record_replay: records what one vehicle receives in the in-process CAN SIL (navigation,
// its neighbours' trajectories, time syncs, the leader reference) and the force commands it
// sends, and writes them as the binary recording the Cortex-M7 replay image embeds (layout:
// firmware/baremetal/replay_data.hpp; the image's build turns it into a byte array).
//
//   auv_record_replay -s sim_host/scenarios/paper.toml --scheme hierarchical_dlmpc
//       --vehicle 1 --seconds 20 -o tests/target/replay/paper_replay_double.bin
//   auv_record_replay ... --check tests/target/replay/paper_replay_double.bin   (exit 3 if stale)
//
// Before writing, it replays the recorded frames into a fresh VehicleApp configured by the
// image's own replay_app_config() through the image's driver loop, and requires every command
// to equal the SIL's bit for bit: the image then runs the same program on the same inputs.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <iterator>
#include <memory>
#include <sstream>
#include <vector>

#include "firmware/baremetal/replay_config.hpp"
#include "firmware/baremetal/replay_data.hpp"
#include "firmware/baremetal/replay_driver.hpp"
#include "firmware/protocol/catalogue.hpp"
#include "hal/baremetal/replay_bus.hpp"
#include "hal/linux/candump_log.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace {

using auv::can::MessageKind;

// The frames vehicle v's decoder listens to (VehicleApp::init): everything else on the bus is
// someone else's traffic and is ignored uncounted, so leaving it out changes nothing.
bool vehicle_receives(const auv::can::CanFrame& f, std::uint8_t v,
                      const auv::NeighbourSet& neighbours) {
  MessageKind kind;
  std::uint8_t from = 0;
  if (f.extended || !auv::can::classify_id(f.id, &kind, &from)) return false;
  switch (kind) {
    case MessageKind::kTimeSync:
    case MessageKind::kLeaderReference:
    case MessageKind::kMissionUpload:
      return true;
    case MessageKind::kModeCommand:
    case MessageKind::kParameterCommand:
    case MessageKind::kNavPose:
    case MessageKind::kNavVelocity:
      return from == v;
    case MessageKind::kTrajectory:
      for (std::uint8_t k = 0; k < neighbours.count; ++k) {
        if (neighbours.index[k] == from) return true;
      }
      return false;
    default:
      return false;
  }
}

struct CheckHook {
  const std::vector<std::array<double, 5>>* expected;
  std::size_t first_bad = SIZE_MAX;
  double worst = 0;
  double sum_err2 = 0, sum_tau2 = 0;  // over all steps and axes
  void at_instant(std::uint64_t) {}
  void before_frame(std::size_t) {}
  void after_step(std::size_t k, const auv::VehicleApp& app) {
    const auv::Vec5& tau = app.last_output().command.tau;
    for (int a = 0; a < 5; ++a) {
      const double got = static_cast<double>(tau[a]);
      const double want = k < expected->size() ? (*expected)[k][a] : 0.0;
      sum_err2 += (got - want) * (got - want);
      sum_tau2 += want * want;
      if (k >= expected->size() || std::memcmp(&got, &want, sizeof got) != 0) {
        if (first_bad == SIZE_MAX) first_bad = k;
        worst = std::max(worst, std::abs(got - want));
      }
    }
  }
};

// Replays a recording into this build's VehicleApp (replay_app_config) and prints the largest
// difference from the recorded commands.
int replay_only(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  const std::string bin((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  auv::replay::Recording rec;
  if (!in.good() && !in.eof()) {
    std::cerr << "auv_record_replay: cannot read " << path << "\n";
    return 1;
  }
  if (!auv::replay::open_recording(reinterpret_cast<const std::uint8_t*>(bin.data()), bin.size(),
                                   &rec)) {
    std::cerr << "auv_record_replay: " << path << ": not a replay recording\n";
    return 1;
  }
  std::vector<std::array<double, 5>> expected(rec.steps);
  for (std::size_t k = 0; k < rec.steps; ++k) {
    for (int a = 0; a < 5; ++a) expected[k][a] = auv::replay::expected_tau(rec, k, a);
  }
  auv::AppConfig cfg;
  auto app = std::make_unique<auv::VehicleApp>();
  if (auv::baremetal::replay_app_config(&cfg) != auv::Status::kOk ||
      app->init(cfg) != auv::Status::kOk) {
    std::cerr << "auv_record_replay: the replay configuration does not initialise\n";
    return 1;
  }
  auv::hal::ReplayCanBus bus(rec.frames, rec.frames_size);
  auv::LockstepDriver<auv::hal::ReplayCanBus> driver(*app, bus);
  CheckHook hook{&expected};
  const std::size_t steps = auv::baremetal::run_replay(driver, bus, hook);
  const double n = static_cast<double>(5 * steps);
  std::printf(
      "%s (%s) replayed by the %s build: %zu steps, max |d tau| = %.3e N, rms |d tau| = %.3e N, "
      "rms |tau| = %.3e N\n",
      path.c_str(), rec.description, sizeof(auv::real_t) == 8 ? "double" : "float", steps,
      hook.worst, std::sqrt(hook.sum_err2 / n), std::sqrt(hook.sum_tau2 / n));
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"auv_record_replay: one vehicle's SIL frames and commands for the replay image"};
  std::string scenario_path, scheme = "hierarchical_dlmpc", out_path, check_path, replay_path;
  int vehicle = 1;
  double seconds = 20.0;
  cli.add_option("-s,--scenario", scenario_path, "scenario file");
  cli.add_option("--replay", replay_path,
                 "replay this recording into this build's app and print the largest command "
                 "difference (e.g. the double recording into the float build)");
  cli.add_option("--scheme", scheme, "controller scheme (scenario spelling)");
  cli.add_option("--vehicle", vehicle, "vehicle to record (1-based)")->check(CLI::Range(1, 16));
  cli.add_option("--seconds", seconds, "span recorded from the start (s)")
      ->check(CLI::Range(0.1, 300.0));
  cli.add_option("-o,--output", out_path, "recording to write");
  cli.add_option("--check", check_path,
                 "compare with this file instead of writing; exit 3 if it differs");
  CLI11_PARSE(cli, argc, argv);
  if (!replay_path.empty()) return replay_only(replay_path);
  if (scenario_path.empty()) {
    std::cerr << "auv_record_replay: --scenario is required\n";
    return 2;
  }
  if (out_path.empty() == check_path.empty()) {
    std::cerr << "auv_record_replay: give exactly one of --output and --check\n";
    return 2;
  }
  try {
    auv::sim::Scenario s = auv::sim::load_scenario(scenario_path);
    s.scheme = scheme;
    s.duration = seconds;
    if (static_cast<std::size_t>(vehicle) > s.vehicles.size()) {
      std::cerr << "auv_record_replay: --vehicle " << vehicle << ": the scenario has "
                << s.vehicles.size() << " vehicles\n";
      return 2;
    }
    const auto v = static_cast<std::uint8_t>(vehicle - 1);
    auv::sim::validate_scenario(s);

    char tmpl[] = "/tmp/auv_record_replay_XXXXXX";
    const int fd = mkstemp(tmpl);
    if (fd < 0) throw std::runtime_error("cannot create a temporary log file");
    close(fd);
    auv::sim::CanSilOptions opt;
    opt.log_path = tmpl;
    auv::sim::run_can_sil_inprocess(s, opt);
    const std::vector<auv::hal::LogRecord> log = auv::hal::read_candump_file(tmpl);
    std::remove(tmpl);

    const auv::AppConfig sil_cfg = auv::sim::app_config(s, v, auv::can::FrameMode::kFd);
    const auv::NeighbourSet& ns = sil_cfg.controller.neighbours;

    // Received frames, with a time mark at each new instant; the vehicle's force commands.
    std::vector<std::uint8_t> table;
    std::vector<std::array<double, 5>> expected;
    auv::can::Decoder forces;
    forces.listen_none();
    forces.listen(MessageKind::kForceCommand, static_cast<std::uint16_t>(1u << v));
    auv::can::Decoded msg;
    bool have_time = false;
    std::uint64_t last_time = 0;
    for (const auv::hal::LogRecord& r : log) {
      if (forces.accept(r.frame, r.stamp_us, &msg) && msg.type == auv::can::DecodedType::kForce) {
        std::array<double, 5> tau{};
        for (int a = 0; a < 5; ++a) tau[a] = static_cast<double>(msg.force.tau[a]);
        expected.push_back(tau);
      }
      if (!vehicle_receives(r.frame, v, ns)) continue;
      if (!have_time || r.stamp_us != last_time) {
        if (r.stamp_us > 0xFFFFFFFFull) throw std::runtime_error("recording longer than 4294 s");
        table.push_back(auv::hal::kReplayTimeMark);
        for (int b = 0; b < 4; ++b)
          table.push_back(static_cast<std::uint8_t>(r.stamp_us >> (8 * b)));
        have_time = true;
        last_time = r.stamp_us;
      }
      const auv::can::CanFrame& f = r.frame;
      table.push_back(static_cast<std::uint8_t>((f.fd ? auv::hal::kReplayFd : 0) |
                                                (f.brs ? auv::hal::kReplayBrs : 0)));
      table.push_back(static_cast<std::uint8_t>(f.id & 0xFF));
      table.push_back(static_cast<std::uint8_t>(f.id >> 8));
      table.push_back(f.len);
      for (std::size_t k = 0; k < f.len; ++k) table.push_back(f.data[k]);
    }

    // Self-check: the image's configuration and driver loop reproduce the SIL's commands.
    auv::AppConfig cfg;
    if (auv::baremetal::replay_app_config(&cfg) != auv::Status::kOk) {
      throw std::runtime_error("replay_app_config() failed");
    }
    auto app = std::make_unique<auv::VehicleApp>();
    if (app->init(cfg) != auv::Status::kOk) throw std::runtime_error("VehicleApp::init failed");
    auv::hal::ReplayCanBus bus(table.data(), table.size());
    auv::LockstepDriver<auv::hal::ReplayCanBus> driver(*app, bus);
    CheckHook hook{&expected};
    const std::size_t steps = auv::baremetal::run_replay(driver, bus, hook);
    if (steps != expected.size() || hook.first_bad != SIZE_MAX) {
      std::cerr << "auv_record_replay: replaying the recording into replay_app_config() ("
                << "firmware/baremetal/replay_config.cpp) does not reproduce the SIL's vehicle "
                << vehicle << ": " << steps << " steps for " << expected.size()
                << " commands, first difference at step "
                << (hook.first_bad == SIZE_MAX ? 0 : hook.first_bad) << " (max |d tau| "
                << hook.worst << ")\n";
      return 4;
    }

    // The recording (layout in firmware/baremetal/replay_data.hpp).
    std::string desc = s.name + " scenario, scheme " + scheme + ", vehicle " +
                       std::to_string(vehicle) + ", first " + std::to_string(seconds).substr(0, 4) +
                       " s, " + (sizeof(auv::real_t) == 8 ? "double" : "float") + " host build";
    desc.resize(auv::replay::kDescriptionSize - 1);
    std::string bin(auv::replay::kMagic, sizeof auv::replay::kMagic);
    auto put_u32 = [&](std::uint32_t x) {
      for (int b = 0; b < 4; ++b) bin.push_back(static_cast<char>((x >> (8 * b)) & 0xFF));
    };
    put_u32(static_cast<std::uint32_t>(expected.size()));
    put_u32(static_cast<std::uint32_t>(table.size()));
    bin += std::string(desc.c_str());
    bin.resize(auv::replay::kHeaderSize, '\0');
    for (const auto& tau : expected) {
      for (double x : tau) {
        std::uint64_t u;
        std::memcpy(&u, &x, sizeof u);
        for (int b = 0; b < 8; ++b) bin.push_back(static_cast<char>((u >> (8 * b)) & 0xFF));
      }
    }
    bin.append(reinterpret_cast<const char*>(table.data()), table.size());
    auv::replay::Recording check;
    if (!auv::replay::open_recording(reinterpret_cast<const std::uint8_t*>(bin.data()), bin.size(),
                                     &check)) {
      throw std::runtime_error("internal: the written recording does not parse");
    }
    std::ostringstream o;
    o << bin;

    if (!check_path.empty()) {
      std::ifstream in(check_path, std::ios::binary);
      std::stringstream have;
      have << in.rdbuf();
      if (!in || have.str() != o.str()) {
        std::cerr << "auv_record_replay: " << check_path
                  << " differs from a fresh recording; regenerate it with -o\n";
        return 3;
      }
      std::cout << "auv_record_replay: " << check_path << " is up to date (" << table.size()
                << " bytes, " << expected.size() << " steps)\n";
      return 0;
    }
    std::ofstream out(out_path, std::ios::binary);
    out << o.str();
    if (!out) throw std::runtime_error("cannot write " + out_path);
    std::cout << "auv_record_replay: wrote " << out_path << ": " << table.size()
              << " bytes of frames, " << expected.size() << " steps\n";
  } catch (const std::exception& e) {
    std::cerr << "auv_record_replay: " << e.what() << "\n";
    return 1;
  }
  return 0;
}
