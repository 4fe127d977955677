#include "sim_host/compare/summary_reader.hpp"

#include <cctype>
#include <cmath>
#include <fstream>
#include <map>
#include <sstream>
#include <stdexcept>
#include <vector>

namespace auv::sim {
namespace {

struct Value {
  enum Kind { kNull, kNumber, kBool, kString, kArray } kind = kNull;
  double number = 0;
  bool boolean = false;
  std::string text;
  std::vector<Value> items;
};

class Parser {
 public:
  Parser(const std::string& path, const std::string& text) : path_(path), s_(text) {}

  std::map<std::string, Value> object() {
    std::map<std::string, Value> out;
    expect('{');
    skip();
    if (peek() == '}') {
      ++i_;
      return out;
    }
    while (true) {
      skip();
      const std::string key = string();
      expect(':');
      out[key] = value();
      skip();
      if (peek() == ',') {
        ++i_;
        continue;
      }
      expect('}');
      return out;
    }
  }

 private:
  [[noreturn]] void fail(const std::string& what) const {
    throw std::runtime_error(path_ + ": malformed summary at byte " + std::to_string(i_) + ": " +
                             what);
  }
  void skip() {
    while (i_ < s_.size() && std::isspace(static_cast<unsigned char>(s_[i_]))) ++i_;
  }
  char peek() const { return i_ < s_.size() ? s_[i_] : '\0'; }
  void expect(char c) {
    skip();
    if (peek() != c) fail(std::string("expected '") + c + "'");
    ++i_;
  }
  std::string string() {
    expect('"');
    std::string out;
    while (i_ < s_.size() && s_[i_] != '"') {
      if (s_[i_] == '\\' && i_ + 1 < s_.size()) ++i_;
      out += s_[i_++];
    }
    if (i_ >= s_.size()) fail("unterminated string");
    ++i_;
    return out;
  }
  bool word(const char* w) {
    const std::string ws(w);
    if (s_.compare(i_, ws.size(), ws) == 0) {
      i_ += ws.size();
      return true;
    }
    return false;
  }
  Value value() {
    skip();
    Value v;
    const char c = peek();
    if (c == '"') {
      v.kind = Value::kString;
      v.text = string();
    } else if (c == '[') {
      ++i_;
      v.kind = Value::kArray;
      skip();
      if (peek() == ']') {
        ++i_;
        return v;
      }
      while (true) {
        v.items.push_back(value());
        skip();
        if (peek() == ',') {
          ++i_;
          continue;
        }
        expect(']');
        break;
      }
    } else if (word("null")) {
      v.kind = Value::kNull;
    } else if (word("true")) {
      v.kind = Value::kBool;
      v.boolean = true;
    } else if (word("false")) {
      v.kind = Value::kBool;
    } else {
      const char* begin = s_.c_str() + i_;
      char* end = nullptr;
      v.number = std::strtod(begin, &end);
      if (end == begin) fail("expected a value");
      i_ += static_cast<std::size_t>(end - begin);
      v.kind = Value::kNumber;
    }
    return v;
  }

  std::string path_;
  const std::string& s_;
  std::size_t i_ = 0;
};

}  // namespace

SchemeRow read_summary_row(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::stringstream buf;
  buf << in.rdbuf();
  const std::string text = buf.str();
  const std::map<std::string, Value> obj = Parser(path, text).object();

  auto get = [&](const std::string& key) -> const Value& {
    auto it = obj.find(key);
    if (it == obj.end()) throw std::runtime_error(path + ": missing field '" + key + "'");
    return it->second;
  };
  auto number = [&](const std::string& key) {
    const Value& v = get(key);
    if (v.kind != Value::kNumber) throw std::runtime_error(path + ": '" + key + "' not a number");
    return v.number;
  };
  const Value& scheme = get("scheme");
  if (scheme.kind != Value::kString) throw std::runtime_error(path + ": 'scheme' not a string");
  auto av = obj.find("available");
  if (av != obj.end() && av->second.kind == Value::kBool && !av->second.boolean) {
    auto why = obj.find("reason");
    return unavailable_row(scheme.text, why != obj.end() ? why->second.text : "not available");
  }
  Summary s;
  s.duration = number("duration_s");
  const Value& ct = get("convergence_time_s");
  s.convergence_time = ct.kind == Value::kNull ? -1 : number("convergence_time_s");
  const Value& te = get("tracked_mean_error_m");
  s.tracked_mean_error = te.kind == Value::kNull ? -1 : number("tracked_mean_error_m");
  s.rms_position_error = number("rms_position_error_m");
  s.steady_max_error = number("steady_max_error_m");
  const Value& tau = get("max_abs_tau");
  if (tau.kind != Value::kArray || tau.items.size() != 5) {
    throw std::runtime_error(path + ": 'max_abs_tau' must be an array of 5 numbers");
  }
  for (int a = 0; a < 5; ++a) s.max_abs_tau[a] = tau.items[static_cast<std::size_t>(a)].number;
  s.control_energy = number("control_energy_N2s");
  s.total_variation = number("total_variation_N");
  s.force_violations = static_cast<long>(number("force_violations"));
  s.velocity_violations = static_cast<long>(number("velocity_violations"));
  s.state_violations = static_cast<long>(number("state_violations"));
  s.controller_faults = static_cast<long>(number("controller_faults"));
  s.force_time_outside = number("force_time_outside_s");
  s.velocity_time_outside = number("velocity_time_outside_s");
  s.velocity_excess_share = number("velocity_excess_share");
  s.state_time_outside = number("state_time_outside_s");
  s.lyapunov_checked = static_cast<long>(number("lyapunov_checked"));
  s.lyapunov_violations = static_cast<long>(number("lyapunov_violations"));
  // Per-vehicle times (null: never converged / limit unknown); the limit is optional.
  auto times = [&](const std::string& key, double null_value, std::vector<double>* out) {
    auto it = obj.find(key);
    if (it == obj.end()) return;
    if (it->second.kind != Value::kArray) {
      throw std::runtime_error(path + ": '" + key + "' must be an array");
    }
    for (const Value& v : it->second.items) {
      if (v.kind != Value::kNull && v.kind != Value::kNumber) {
        throw std::runtime_error(path + ": '" + key + "' must hold numbers or null");
      }
      out->push_back(v.kind == Value::kNull ? null_value : v.number);
    }
  };
  times("vehicle_convergence_time_s", -1.0, &s.vehicle_convergence_time);
  times("vehicle_limit_time_s", std::nan(""), &s.vehicle_limit_time);
  return row_from_summary(scheme.text, s);
}

}  // namespace auv::sim
