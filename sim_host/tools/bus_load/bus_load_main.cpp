// auv_bus_load: the fleet's CAN bus load, computed from the encoder (the frames it really
// emits for each message, classic and FD) and the worst-case frame length of
// can_bit_time.hpp. Prints the markdown tables of docs/protocol.md ("Bus load").
//
//   auv_bus_load                      # print the tables
//   auv_bus_load --check FILE         # exit 1 unless FILE holds them verbatim (a CTest)
//
// Traffic: per vehicle, Trajectory + ForceCommand + ControllerStatus at the control rate and
// NavPose + NavVelocity at the navigation rate; one TimeSync per control period for the fleet.
#include <CLI/CLI.hpp>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/protocol/bus_codec.hpp"
#include "sim_host/tools/bus_load/can_bit_time.hpp"

namespace {

using auv::can::CanFrame;
using auv::can::Encoder;
using auv::can::FrameMode;

struct Bus {
  const char* name;
  FrameMode mode;
  double nominal, data;  // bit/s
};
constexpr Bus kBuses[] = {
    {"classic 1 Mbit/s", FrameMode::kClassic, 1e6, 1e6},
    {"FD 1 / 1 Mbit/s", FrameMode::kFd, 1e6, 1e6},
    {"FD 1 / 5 Mbit/s", FrameMode::kFd, 1e6, 5e6},
};

// One transfer of a message as the encoder splits it.
struct Transfer {
  std::vector<CanFrame> frames;
  double seconds(const Bus& b) const {
    double s = 0;
    for (const CanFrame& f : frames) {
      s += b.mode == FrameMode::kClassic ? auv::tools::classic_frame_seconds(f.len, b.nominal)
                                         : auv::tools::fd_frame_seconds(f.len, b.nominal, b.data);
    }
    return s;
  }
};

template <class Encode>
Transfer encode(FrameMode mode, Encode&& fn) {
  Encoder enc(mode);
  std::vector<CanFrame> frames(auv::can::kMaxFramesPerTransfer * 2);
  const std::size_t n = fn(enc, frames.data(), frames.size());
  if (n == 0) {
    std::fprintf(stderr, "auv_bus_load: the encoder refused a message\n");
    std::exit(3);
  }
  frames.resize(n);
  return Transfer{frames};
}

// The messages of the load model, in one frame mode.
struct Messages {
  Transfer trajectory, force, status, nav, sync;
};

Messages messages(FrameMode mode, std::size_t samples) {
  Messages m;
  auv::TrajectoryBroadcast tr;
  tr.length = static_cast<std::uint8_t>(samples);
  tr.period = 100000;
  for (auto& e : tr.eta) e.setZero();  // Eigen's default constructor leaves them unset
  m.trajectory =
      encode(mode, [&](Encoder& e, CanFrame* f, std::size_t max) { return e.encode(tr, f, max); });
  const auv::ForceCommand fc;
  m.force = encode(
      mode, [&](Encoder& e, CanFrame* f, std::size_t max) { return e.encode(0, fc, f, max); });
  const auv::ControllerStatusMsg st;
  m.status = encode(
      mode, [&](Encoder& e, CanFrame* f, std::size_t max) { return e.encode(0, st, f, max); });
  const auv::NavSolution nav;
  m.nav = encode(
      mode, [&](Encoder& e, CanFrame* f, std::size_t max) { return e.encode(0, nav, f, max); });
  const auv::TimeSync ts;
  m.sync =
      encode(mode, [&](Encoder& e, CanFrame* f, std::size_t max) { return e.encode(ts, f, max); });
  return m;
}

std::string frame_list(const Transfer& t) {
  // e.g. "65 x 8 B + 1 x 2 B", longest frames first
  std::map<unsigned, std::size_t, std::greater<>> by_len;
  for (const CanFrame& f : t.frames) ++by_len[f.len];
  std::string s;
  for (const auto& [len, count] : by_len) {
    if (!s.empty()) s += " + ";
    s += std::to_string(count) + " x " + std::to_string(len) + " B";
  }
  return s;
}

std::string fixed(double v, int digits) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f", digits, v);
  return buf;
}

std::string tables(std::size_t samples, double control_hz, double nav_hz) {
  const Messages classic = messages(FrameMode::kClassic, samples);
  const Messages fd = messages(FrameMode::kFd, samples);
  const Messages* of[] = {&classic, &fd, &fd};
  std::ostringstream o;

  o << "| message (rate) | classic frames | FD frames | worst case, classic 1 Mbit/s | FD 1 / 1 "
       "Mbit/s | FD 1 / 5 Mbit/s |\n|---|---|---|---|---|---|\n";
  struct Row {
    const char* name;
    Transfer Messages::*t;
    double hz;
  };
  const std::string traj = "Trajectory, " + std::to_string(samples) + " samples";
  const Row rows[] = {
      {traj.c_str(), &Messages::trajectory, control_hz},
      {"ForceCommand", &Messages::force, control_hz},
      {"ControllerStatus", &Messages::status, control_hz},
      {"NavPose + NavVelocity", &Messages::nav, nav_hz},
      {"TimeSync", &Messages::sync, control_hz},
  };
  for (const Row& r : rows) {
    o << "| " << r.name << " (" << fixed(r.hz, 0) << " Hz) | " << frame_list(classic.*r.t) << " | "
      << frame_list(fd.*r.t);
    for (std::size_t b = 0; b < 3; ++b) {
      o << " | " << fixed((of[b]->*r.t).seconds(kBuses[b]) * 1e6, 0) << " µs";
    }
    o << " |\n";
  }

  o << "\n| bus load, worst-case stuffing | classic 1 Mbit/s | FD 1 / 1 Mbit/s | FD 1 / 5 "
       "Mbit/s |\n|---|---|---|---|\n";
  for (const bool with_nav : {true, false}) {
    for (const std::size_t n : {std::size_t{4}, std::size_t{16}}) {
      o << "| " << n << " vehicles, " << (with_nav ? "navigation on the bus" : "no navigation")
        << " |";
      for (std::size_t b = 0; b < 3; ++b) {
        const Messages& m = *of[b];
        const Bus& bus = kBuses[b];
        double per_vehicle =
            control_hz * (m.trajectory.seconds(bus) + m.force.seconds(bus) + m.status.seconds(bus));
        if (with_nav) per_vehicle += nav_hz * m.nav.seconds(bus);
        const double load = static_cast<double>(n) * per_vehicle + control_hz * m.sync.seconds(bus);
        o << " " << fixed(load * 100.0, 0) << " %" << (load > 1.0 ? " (over)" : "") << " |";
      }
      o << "\n";
    }
  }
  return o.str();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"auv_bus_load: worst-case CAN bus load of the fleet, from the encoder"};
  std::size_t samples = 11;
  double control_hz = 10, nav_hz = 50;
  std::string check;
  cli.add_option("--samples", samples, "Trajectory samples (horizon + 1)")
      ->capture_default_str()
      ->check(CLI::Range(std::size_t{1}, auv::kMaxHorizon + 1));
  cli.add_option("--control-hz", control_hz, "Control rate")->capture_default_str();
  cli.add_option("--nav-hz", nav_hz, "Navigation rate")->capture_default_str();
  cli.add_option("--check", check, "Exit 1 unless this file holds the tables verbatim");
  CLI11_PARSE(cli, argc, argv);

  const std::string out = tables(samples, control_hz, nav_hz);
  if (check.empty()) {
    std::cout << out;
    return 0;
  }
  std::ifstream in(check);
  if (!in) {
    std::cerr << "error: --check " << check << ": cannot read the file\n";
    return 2;
  }
  std::stringstream doc;
  doc << in.rdbuf();
  if (doc.str().find(out) == std::string::npos) {
    std::cerr << "error: " << check << ": the bus-load tables differ from what the encoder gives "
              << "now; regenerate them with auv_bus_load and paste them in:\n"
              << out;
    return 1;
  }
  std::cout << check << ": bus-load tables up to date\n";
  return 0;
}
