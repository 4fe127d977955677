// libFuzzer target: the scenario loader (sim_host/scenario). Any byte string is a scenario
// file. Oracle: the loader either refuses it with a ScenarioError naming the file, or returns
// a scenario that validates again and builds every vehicle's controller configuration and
// plant. Any other exception, or a crash, is a finding.
#include <unistd.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <string>

#include "sim_host/runner/sil_runner.hpp"
#include "sim_host/scenario/scenario.hpp"

namespace {

std::string g_path;

[[noreturn]] void finding(const std::string& what) {
  std::fprintf(stderr, "scenario oracle: %s\n", what.c_str());
  std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // One file per fuzzing process, in memory where /dev/shm exists.
  const char* dir = access("/dev/shm", W_OK) == 0 ? "/dev/shm" : "/tmp";
  g_path = std::string(dir) + "/auv_fuzz_scenario_" + std::to_string(getpid()) + ".toml";
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  std::FILE* f = std::fopen(g_path.c_str(), "wb");
  if (f == nullptr) std::abort();
  if (size > 0 && std::fwrite(data, 1, size, f) != size) std::abort();
  std::fclose(f);
  auv::sim::Scenario s;
  try {
    s = auv::sim::load_scenario(g_path);
  } catch (const auv::sim::ScenarioError& e) {
    if (std::string(e.what()).rfind(g_path, 0) != 0) {
      finding(std::string("error does not name the file: ") + e.what());
    }
    return 0;
  } catch (const std::exception& e) {
    finding(std::string("load_scenario threw something else than ScenarioError: ") + e.what());
  }
  try {
    auv::sim::validate_scenario(s);
    for (std::size_t i = 0; i < s.vehicles.size(); ++i) {
      (void)auv::sim::controller_config(s, i);
      (void)auv::sim::plant_spec(s, i);
    }
  } catch (const std::exception& e) {
    finding(std::string("an accepted scenario fails later: ") + e.what());
  }
  return 0;
}
