// auv_can_sil: the simulator as a CAN bus participant (SIL over CAN).
//
//   # userspace bus, hub and 4 firmware processes started by this program:
//   auv_can_sil -s paper.toml --bus hub:sil0 --start-hub --spawn-firmware build/.../auv_fw
//   # real SocketCAN (e.g. vcan0 in the VM of scripts/vcan_vm/run.sh):
//   auv_can_sil -s paper.toml --bus socketcan:vcan0 --spawn-firmware .../auv_fw --log run.log
//   # everything in this process on the in-memory bus:
//   auv_can_sil -s paper.toml --bus inprocess
//   # only write each vehicle's configuration file (DIR/vehicleN.toml) for auv_fw --config:
//   auv_can_sil -s paper.toml --bus socketcan:vcan0 --write-vehicle-files DIR
//
// The firmware processes are configured the way a vehicle is: each reads the vehicle file the
// simulator writes for it from the scenario (vehicle_file.hpp; auv_fw --config FILE --lockstep);
// everything else reaches them as CAN frames.
//
// --check-equivalence also runs the in-process run_sil() and exits 5 unless the CAN run equals
// it bit for bit. Writes the summary (as auv_sil) and, with --log, a candump -l log.
#include <signal.h>
#include <stdlib.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <thread>

#include "hal/linux/bus_spec.hpp"
#include "sim_host/can_sil/can_sil_runner.hpp"
#include "sim_host/can_sil/firmware_processes.hpp"
#include "sim_host/can_sil/vehicle_file.hpp"
#include "sim_host/metrics/metrics.hpp"
#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"
#include "sim_host/tools/can_hub/hub_server.hpp"

namespace {

// First difference between two runs, or "" if they are identical.
std::string compare_runs(const auv::sim::RunLog& a, const auv::sim::RunLog& b) {
  if (a.t.size() != b.t.size()) return "different number of steps";
  for (std::size_t k = 0; k < a.t.size(); ++k) {
    for (std::size_t i = 0; i < a.steps[k].size(); ++i) {
      const auto& x = a.steps[k][i];
      const auto& y = b.steps[k][i];
      if (x.eta != y.eta || x.nu != y.nu || x.tau_applied != y.tau_applied) {
        char buf[160];
        std::snprintf(buf, sizeof buf, "t = %.2f s, vehicle %zu: |d eta| = %.3g, |d tau| = %.3g",
                      a.t[k], i + 1, (x.eta - y.eta).norm(),
                      (x.tau_applied - y.tau_applied).norm());
        return buf;
      }
    }
  }
  return "";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App cli{"auv_can_sil: lockstep SIL over CAN (simulator process)"};
  std::string scenario_path, bus_spec = "inprocess", log_path, spawn, scheme, files_dir,
                             vehicle_iface;
  double duration = -1;
  long long seed = -1;
  bool classic = false, start_hub = false, check = false, quiet = false;
  double step_timeout = 10.0;
  std::vector<std::string> inject;
  cli.add_option("-s,--scenario", scenario_path, "Scenario file (TOML)")->required();
  cli.add_option("-b,--bus", bus_spec, "socketcan:IFACE, hub:NAME or inprocess")
      ->capture_default_str();
  cli.add_option("--duration", duration, "Override the run length (s)");
  cli.add_option("--scheme", scheme, "Override the controller scheme");
  cli.add_option("--seed", seed, "Override the seed");
  cli.add_flag("--classic", classic, "Classic CAN frames (8 bytes) instead of CAN FD");
  cli.add_option("--log", log_path, "Write a candump -l log of the bus");
  cli.add_flag("--start-hub", start_hub, "Run the userspace hub (hub:NAME) inside this process");
  cli.add_option("--spawn-firmware", spawn,
                 "Start one auv_fw process per vehicle (path), each with its vehicle file");
  cli.add_option("--write-vehicle-files", files_dir,
                 "Write DIR/vehicleN.toml (auv_fw --config) for every vehicle and exit");
  cli.add_option("--vehicle-interface", vehicle_iface,
                 "CAN interface the vehicle files name (default: the --bus interface)");
  cli.add_flag("--check-equivalence", check, "Exit 5 unless equal to run_sil() bit for bit");
  cli.add_option("--step-timeout", step_timeout,
                 "Wait for a firmware's force command at most (s, wall clock); then it is "
                 "declared dead (killed if it hangs) and the run goes on without it")
      ->capture_default_str()
      ->check(CLI::Range(0.001, 3600.0));
  cli.add_option("--inject", inject,
                 "T@FRAME: put a raw frame (cansend syntax) on the bus at mission time T (s)");
  cli.add_flag("-q,--quiet", quiet, "Print only errors and the check result");
  CLI11_PARSE(cli, argc, argv);

  auv::sim::Scenario s;
  try {
    s = auv::sim::load_scenario(scenario_path);
    if (!scheme.empty()) s.scheme = scheme;
    if (duration > 0) s.duration = duration;
    if (seed >= 0) s.seed = static_cast<std::uint64_t>(seed);
    auv::sim::validate_scenario(s);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  signal(SIGPIPE, SIG_IGN);
  const bool node_faults =
      auv::sim::FaultPlan(s.faults, s.seed, s.vehicles.size(), s.nav_period, s.control_period)
          .has_node_faults();
  if (node_faults && bus_spec != "inprocess" && spawn.empty()) {
    std::cerr << "error: " << scenario_path
              << ": [[faults]] node_kill / node_stop need the simulator to own the firmware "
                 "processes: add --spawn-firmware PATH (or --bus inprocess)\n";
    return 2;
  }

  auv::sim::CanSilOptions opt;
  opt.frame_mode = classic ? auv::can::FrameMode::kClassic : auv::can::FrameMode::kFd;
  opt.log_path = log_path;
  opt.step_timeout_s = step_timeout;
  opt.progress = !quiet && isatty(STDERR_FILENO);
  opt.log_nodes = true;  // node events are printed even with --quiet
  const bool inprocess = bus_spec == "inprocess";
  auv::hal::BusSpec bus;
  std::string bus_error;
  if (!inprocess && !auv::hal::parse_bus_spec(bus_spec, &bus, &bus_error)) {
    std::cerr << "error: --bus: " << bus_error << " or inprocess\n";
    return 2;
  }
  if (!inprocess && bus.kind == auv::hal::BusKind::kSocketCan) opt.log_iface = bus.name;
  auv::sim::VehicleFileOptions file_opt;
  file_opt.frame_mode = opt.frame_mode;
  file_opt.interface = !vehicle_iface.empty()                                      ? vehicle_iface
                       : (!inprocess && bus.kind == auv::hal::BusKind::kSocketCan) ? bus.name
                                                                                   : "vcan0";
  if (!files_dir.empty()) {
    try {
      for (const std::string& p : auv::sim::write_vehicle_files(s, files_dir, file_opt)) {
        if (!quiet) std::cout << p << "\n";
      }
    } catch (const std::exception& e) {
      std::cerr << "error: --write-vehicle-files: " << e.what() << "\n";
      return 2;
    }
    return 0;
  }
  for (const std::string& spec : inject) {
    const std::size_t at = spec.find('@');
    auv::hal::LogRecord r;
    std::string err;
    const std::string when = at == std::string::npos ? "" : spec.substr(0, at);
    char* end = nullptr;
    const double t = std::strtod(when.c_str(), &end);
    if (at == std::string::npos || when.empty() || *end != '\0' || !std::isfinite(t) || t < 0) {
      std::cerr << "error: --inject " << spec
                << ": expected T@FRAME with T a finite mission time >= 0 (s)\n";
      return 2;
    }
    if (!auv::hal::parse_candump("(0.0) x " + spec.substr(at + 1), &r, &err)) {
      std::cerr << "error: --inject " << spec << ": expected T@FRAME " << err << "\n";
      return 2;
    }
    opt.inject.emplace_back(t, r.frame);
  }

  volatile bool hub_stop = false;
  std::thread hub;
  std::unique_ptr<auv::sim::FirmwareProcesses> children;
  std::string spawn_dir;  // the vehicle files of the spawned firmware processes
  const auto wall0 = std::chrono::steady_clock::now();
  auv::sim::CanSilResult result;
  int rc = 0;
  try {
    if (inprocess) {
      result = auv::sim::run_can_sil_inprocess(s, opt);
    } else {
      if (start_hub) {
        if (bus.kind != auv::hal::BusKind::kHub) {
          throw std::runtime_error("--start-hub needs --bus hub:NAME");
        }
        hub = std::thread([&] { auv::tools::run_hub(bus.name, &hub_stop, false); });
      }
      auto run_on = [&](auto& opened) {
        // The firmware processes start once the simulator is on the bus.
        if (!spawn.empty()) {
          // $TMPDIR if set (the vcan VM's scratch space), else /tmp.
          std::string tmpl =
              (std::filesystem::temp_directory_path() / "auv_can_sil_XXXXXX").string();
          if (mkdtemp(tmpl.data()) == nullptr)
            throw std::runtime_error("cannot make a temporary directory " + tmpl);
          spawn_dir = tmpl;
          const std::vector<std::string> files =
              auv::sim::write_vehicle_files(s, spawn_dir, file_opt);
          std::vector<std::vector<std::string>> argv;
          for (const std::string& file : files) {
            std::vector<std::string> args = {spawn, "--config", file, "--lockstep"};
            if (bus.kind == auv::hal::BusKind::kHub) args.insert(args.end(), {"--bus", bus_spec});
            if (quiet) args.push_back("--quiet");
            argv.push_back(args);
          }
          children = std::make_unique<auv::sim::FirmwareProcesses>(argv);
          for (std::size_t i = 0; i < files.size(); ++i) {
            std::string err;
            if (!children->start(i, &err)) throw std::runtime_error(err);
          }
          opt.processes = children.get();
        }
        result = auv::sim::run_can_sil(s, opened, opt);
      };
      if (!auv::hal::open_bus(bus, true, 5000000, &bus_error, run_on)) {
        throw std::runtime_error(bus_error);
      }
    }
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    rc = 3;
  }
  // Every firmware process exits on the end flag; one that has not within 5 s is killed
  // (bounded: a stopped or hung process cannot hang the simulator).
  if (children) {
    for (std::size_t i : children->finish(rc == 0 ? 5.0 : 0.0)) {
      if (rc != 0) continue;
      std::cerr << "error: vehicle " << i + 1 << "'s firmware process failed ("
                << children->how_ended(i) << ")\n";
      rc = 4;
    }
    children.reset();
  }
  if (rc == 0 && result.nodes.deaths > 0) {
    std::cerr << "error: " << result.nodes.deaths
              << " firmware(s) died outside the scenario's node faults (the run completed "
                 "without them)\n";
    rc = 4;
  }
  hub_stop = true;
  if (hub.joinable()) hub.join();
  if (!spawn_dir.empty()) {
    for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
      std::remove((spawn_dir + "/vehicle" + std::to_string(i + 1) + ".toml").c_str());
    }
    rmdir(spawn_dir.c_str());
  }
  if (rc == 3) return rc;
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  if (!quiet) {
    const auv::sim::Summary sum = auv::sim::summarize(result.log);
    std::cout << auv::sim::format_summary(
        sum, "scenario '" + s.name + "', scheme '" + s.scheme + "', " +
                 std::to_string(s.vehicles.size()) + " vehicles, " +
                 std::to_string(static_cast<int>(s.duration)) + " s, over CAN (" + bus_spec + ")");
    std::cout << "  frames sent by the simulator " << result.frames_sent << ", received "
              << result.frames_received << ", dropped by its decoder " << result.sim_drops.total()
              << "; wall time " << wall << " s\n";
    std::cout << "  simulator bus: tx " << result.bus.tx << ", rx " << result.bus.rx
              << ", tx timeouts " << result.bus.tx_timeout << ", rx overflow "
              << result.bus.rx_overflow << "\n";
    if (!result.status.empty()) {
      const auto& last = result.status.back();
      for (std::size_t i = 0; i < last.size(); ++i) {
        std::cout << "  vehicle " << i + 1 << ": mode " << auv::mode_name(last[i].mode)
                  << ", frames dropped " << last[i].frames_dropped << ", control step max "
                  << last[i].control.max_us << " us, mean " << last[i].control.mean_us << " us\n";
      }
    }
  }
  if (!quiet && !result.node_events.empty()) {
    const auto& c = result.nodes;
    std::cout << "  node events: stops " << c.stops << ", continues " << c.resumes << ", kills "
              << c.kills << ", watchdog kills " << c.watchdog_kills << ", restarts " << c.restarts
              << ", found dead " << c.deaths << "; steps without a command " << c.missed_commands
              << " (zero force)\n";
    // How the others saw it: every change of each vehicle's neighbours_lost (its status).
    for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
      std::string changes;
      unsigned last = 0;
      for (std::size_t k = 0; k < result.status.size(); ++k) {
        if (result.node[k][i] != 0) continue;  // not running: no status
        const unsigned lost = result.status[k][i].neighbours_lost;
        if (lost == last) continue;
        char buf[48];
        std::snprintf(buf, sizeof buf, "%s0x%x at %.2f s", changes.empty() ? "" : ", ", lost,
                      result.log.t[k]);
        changes += buf;
        last = lost;
      }
      if (!changes.empty()) {
        std::cout << "  vehicle " << i + 1 << ": neighbours_lost " << changes << "\n";
      }
    }
  }
  if (rc != 0) return rc;
  if (check) {
    // With node faults the reference is the in-process CAN SIL (run_sil() has no firmware to
    // stop); it emulates them the way the processes behave.
    const bool nodes = node_faults;
    const auv::sim::RunLog ref =
        nodes ? auv::sim::run_can_sil_inprocess(s, auv::sim::CanSilOptions{}).log
              : auv::sim::run_sil(s);
    const char* what = nodes ? "the in-process CAN SIL" : "the in-process run_sil()";
    const std::string diff = compare_runs(ref, result.log);
    if (!diff.empty()) {
      std::cout << "equivalence: DIFFERENT from " << what << ": " << diff << "\n";
      return 5;
    }
    std::cout << "equivalence: identical to " << what << " bit for bit (" << result.log.t.size()
              << " steps x " << s.vehicles.size() << " vehicles)\n";
  }
  return 0;
}
