// Strict reader over one TOML table of a scenario file: every read names its full field path
// ("<file>: field '<table>.<key>': <problem>") and throws ScenarioError on a missing, mistyped,
// non-finite or out-of-range value; finish() refuses keys nobody read, so a misspelt field is
// an error rather than silently ignored. One reader for every table (scenario, faults, fleet
// events, missions), so a kind of mistake gets the same message wherever it is made.
#pragma once

#include <toml++/toml.h>

#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "sim_host/plant/disturbance.hpp"

namespace auv::sim {

class TableReader {
 public:
  TableReader(std::string file, const toml::table& t, std::string prefix)
      : file_(std::move(file)), table_(t), prefix_(std::move(prefix)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const;
  // The field's full name ("" is the table itself).
  std::string path(const std::string& key) const;
  bool has(const std::string& key) const { return table_.contains(key); }
  const toml::node& node(const std::string& key);

  double number(const std::string& key);
  double number_or(const std::string& key, double dflt) { return has(key) ? number(key) : dflt; }
  double positive(const std::string& key);
  double in_range(const std::string& key, double lo, double hi, bool open = false);
  std::int64_t integer(const std::string& key, std::int64_t lo, std::int64_t hi);
  std::string string(const std::string& key);
  bool boolean(const std::string& key);
  std::vector<double> numbers(const std::string& key, std::size_t count);
  // An array of arrays of `width` numbers (waypoints, offset rows).
  std::vector<std::vector<double>> rows(const std::string& key, std::size_t width);
  Vec5d vec5(const std::string& key);
  Vec5d positive_vec5(const std::string& key);  // every element > 0 (gains, limits, masses)
  Vec5d nonneg_vec5(const std::string& key);    // every element >= 0
  // One number for all five coefficients or a 5-array; `dflt` for all five when absent.
  Vec5d scale5(const std::string& key, double dflt);
  const toml::table& table(const std::string& key);
  TableReader sub(const std::string& key) { return TableReader(file_, table(key), path(key)); }

  // Refuses every key not read; `valid_for` names what the keys are checked against
  // (e.g. kind "nav_bias"), "" for a plain table.
  void finish(const std::string& valid_for = "") const;

  static std::string fmt(double v);
  static std::string type_name(const toml::node& n);

 private:
  double element(const toml::node& n, const std::string& key, const std::string& where) const;

  std::string file_;
  const toml::table& table_;
  std::string prefix_;
  std::set<std::string> used_;
};

}  // namespace auv::sim
