// Files for the tests that run scenarios: the stored scenarios, a fresh scratch folder per test
// binary and use, and a file's bytes. AUV_SOURCE_DIR is the source tree (tests/CMakeLists.txt).
#pragma once

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace auv::test {

// sim_host/scenarios/<file> in the source tree.
inline std::string scenario_path(const std::string& file) {
  return std::string(AUV_SOURCE_DIR) + "/sim_host/scenarios/" + file;
}

// An empty folder under the system's temporary folder, named after the test binary (`owner`),
// its process and `name`, so parallel test runs never share one.
inline std::filesystem::path scratch_dir(const std::string& owner, const std::string& name) {
  const std::filesystem::path p =
      std::filesystem::temp_directory_path() /
      ("auv_test_" + owner + "_" + std::to_string(getpid()) + "_" + name);
  std::filesystem::remove_all(p);
  std::filesystem::create_directories(p);
  return p;
}

// A path under the system's temporary folder, tagged with this process, so that test cases run
// in parallel (ctest -j, or two builds at once) never write the same file.
inline std::filesystem::path scratch_file(const std::string& name) {
  return std::filesystem::temp_directory_path() /
         ("auv_test_" + std::to_string(getpid()) + "_" + name);
}

// The bytes of a file ("" when it cannot be read).
inline std::string slurp(const std::filesystem::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

}  // namespace auv::test
