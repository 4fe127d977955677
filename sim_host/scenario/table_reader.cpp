#include "sim_host/scenario/table_reader.hpp"

#include <cmath>
#include <sstream>

#include "sim_host/scenario/scenario.hpp"

namespace auv::sim {

// ---- names and errors ----------------------------------------------------------------------

void TableReader::fail(const std::string& key, const std::string& what) const {
  throw ScenarioError(file_ + ": field '" + path(key) + "': " + what);
}

std::string TableReader::path(const std::string& key) const {
  if (key.empty()) return prefix_;
  return prefix_.empty() ? key : prefix_ + "." + key;
}

std::string TableReader::fmt(double v) {
  std::ostringstream o;
  o << v;
  return o.str();
}

std::string TableReader::type_name(const toml::node& n) {
  switch (n.type()) {
    case toml::node_type::table:
      return "a table";
    case toml::node_type::array:
      return "an array";
    case toml::node_type::string:
      return "a string";
    case toml::node_type::integer:
      return "an integer";
    case toml::node_type::floating_point:
      return "a floating-point number";
    case toml::node_type::boolean:
      return "a boolean";
    default:
      return "a date/time";
  }
}

const toml::node& TableReader::node(const std::string& key) {
  used_.insert(key);
  const toml::node* n = table_.get(key);
  if (n == nullptr) fail(key, "missing (required)");
  return *n;
}

void TableReader::finish(const std::string& valid_for) const {
  for (auto&& [k, v] : table_) {
    const std::string key(k.str());
    if (used_.count(key) != 0) continue;
    fail(key, valid_for.empty() ? "unknown field (misspelt, or not valid here)"
                                : "unknown field (not valid for " + valid_for + ")");
  }
}

// ---- scalars -------------------------------------------------------------------------------

double TableReader::element(const toml::node& n, const std::string& key,
                            const std::string& where) const {
  if (auto v = n.value_exact<double>()) {
    if (!std::isfinite(*v)) fail(key, where + "expected a finite number");
    return *v;
  }
  if (auto v = n.value_exact<int64_t>()) return static_cast<double>(*v);
  fail(key, where + "expected a number, got " + type_name(n));
}

double TableReader::number(const std::string& key) {
  return element(node(key), key, "");
}

double TableReader::positive(const std::string& key) {
  const double v = number(key);
  if (!(v > 0)) fail(key, "expected a positive number, got " + fmt(v));
  return v;
}

double TableReader::in_range(const std::string& key, double lo, double hi, bool open) {
  const double v = number(key);
  const bool ok = open ? (v > lo && v < hi) : (v >= lo && v <= hi);
  if (!ok) {
    fail(key, std::string("expected a number in ") + (open ? "(" : "[") + fmt(lo) + ", " + fmt(hi) +
                  (open ? ")" : "]") + ", got " + fmt(v));
  }
  return v;
}

std::int64_t TableReader::integer(const std::string& key, std::int64_t lo, std::int64_t hi) {
  const toml::node& n = node(key);
  auto v = n.value_exact<int64_t>();
  if (!v) fail(key, "expected an integer, got " + type_name(n));
  if (*v < lo || *v > hi) {
    fail(key, "expected an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) +
                  "], got " + std::to_string(*v));
  }
  return *v;
}

std::string TableReader::string(const std::string& key) {
  const toml::node& n = node(key);
  auto v = n.value_exact<std::string>();
  if (!v) fail(key, "expected a string, got " + type_name(n));
  return *v;
}

bool TableReader::boolean(const std::string& key) {
  const toml::node& n = node(key);
  auto v = n.value_exact<bool>();
  if (!v) fail(key, "expected true or false, got " + type_name(n));
  return *v;
}

// ---- arrays --------------------------------------------------------------------------------

std::vector<double> TableReader::numbers(const std::string& key, std::size_t count) {
  const toml::node& n = node(key);
  const toml::array* a = n.as_array();
  const std::string expected = "expected an array of " + std::to_string(count) + " numbers, got ";
  if (a == nullptr) fail(key, expected + type_name(n));
  if (a->size() != count) fail(key, expected + std::to_string(a->size()) + " elements");
  std::vector<double> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    out.push_back(element(*a->get(i), key, "element " + std::to_string(i) + ": "));
  }
  return out;
}

std::vector<std::vector<double>> TableReader::rows(const std::string& key, std::size_t width) {
  const toml::node& n = node(key);
  const toml::array* a = n.as_array();
  if (a == nullptr) {
    fail(key, "expected an array of [" + std::to_string(width) + " numbers], got " + type_name(n));
  }
  std::vector<std::vector<double>> out;
  for (std::size_t i = 0; i < a->size(); ++i) {
    const toml::array* row = a->get(i)->as_array();
    const std::string where = "element " + std::to_string(i) + ": ";
    if (row == nullptr || row->size() != width) {
      fail(key, where + "expected an array of " + std::to_string(width) + " numbers");
    }
    std::vector<double> r;
    for (std::size_t j = 0; j < width; ++j) r.push_back(element(*row->get(j), key, where));
    out.push_back(r);
  }
  return out;
}

Vec5d TableReader::vec5(const std::string& key) {
  const std::vector<double> v = numbers(key, 5);
  Vec5d out;
  for (int k = 0; k < 5; ++k) out[k] = v[static_cast<std::size_t>(k)];
  return out;
}

Vec5d TableReader::positive_vec5(const std::string& key) {
  const Vec5d v = vec5(key);
  for (int k = 0; k < 5; ++k) {
    if (!(v[k] > 0)) fail(key, "element " + std::to_string(k) + ": expected > 0, got " + fmt(v[k]));
  }
  return v;
}

Vec5d TableReader::nonneg_vec5(const std::string& key) {
  const Vec5d v = vec5(key);
  for (int k = 0; k < 5; ++k) {
    if (!(v[k] >= 0)) {
      fail(key, "element " + std::to_string(k) + ": expected >= 0, got " + fmt(v[k]));
    }
  }
  return v;
}

Vec5d TableReader::scale5(const std::string& key, double dflt) {
  if (!has(key)) return Vec5d::Constant(dflt);
  if (table_.get(key)->is_array()) return positive_vec5(key);
  return Vec5d::Constant(positive(key));
}

const toml::table& TableReader::table(const std::string& key) {
  const toml::node& n = node(key);
  const toml::table* t = n.as_table();
  if (t == nullptr) fail(key, "expected a table, got " + type_name(n));
  return *t;
}

}  // namespace auv::sim
