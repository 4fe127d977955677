// Scenario files with one textual change, for the loader's refusal tests: the shipped file is
// read, `from` replaced by `to` (it must occur), and the result written to a temporary file;
// `load_error` is the loader's message for a file ("" when it loads).
#pragma once

#include <catch2/catch.hpp>
#include <filesystem>
#include <fstream>
#include <string>

#include "sim_host/scenario/scenario.hpp"
#include "tests/support/scratch_files.hpp"

namespace auv::test {

// `base` with its first `from` replaced by `to`, written to a scratch file named after `tag`.
inline std::string scenario_variant(const std::string& base, const std::string& from,
                                    const std::string& to, const std::string& tag) {
  std::string text = slurp(base);
  const auto pos = text.find(from);
  REQUIRE(pos != std::string::npos);
  text.replace(pos, from.size(), to);
  const std::filesystem::path p = scratch_file(tag + ".toml");
  std::ofstream(p) << text;
  return p.string();
}

// What load_scenario says about `path` ("" when it loads).
inline std::string load_error(const std::string& path) {
  try {
    sim::load_scenario(path);
  } catch (const sim::ScenarioError& e) {
    return e.what();
  }
  return "";
}

}  // namespace auv::test
