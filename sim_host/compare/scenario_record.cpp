#include "sim_host/compare/scenario_record.hpp"

#include <toml++/toml.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace auv::sim {

std::string ScenarioOverrides::flags() const {
  std::string out;
  if (duration > 0) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "--duration %.17g", duration);
    out += buf;
  }
  if (seed >= 0) out += std::string(out.empty() ? "" : " ") + "--seed " + std::to_string(seed);
  return out;
}

namespace {

std::string number_text(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  std::string t = buf;
  if (t.find_first_of(".eEn") == std::string::npos) t += ".0";  // a TOML float
  return t;
}

// The file's text with `key = value` in its [scenario] table: the file's own line for the key
// commented out, the new one right after the table's header. Empty if the file has no
// [scenario] header line of its own (the caller then writes the parsed table instead).
std::string with_key(const std::string& text, const std::string& key, const std::string& value,
                     const std::string& why) {
  std::istringstream in(text);
  std::ostringstream out;
  std::string line;
  bool in_scenario = false, found = false;
  auto trimmed = [](const std::string& l) {
    const std::size_t a = l.find_first_not_of(" \t");
    return a == std::string::npos ? std::string() : l.substr(a);
  };
  while (std::getline(in, line)) {
    const std::string t = trimmed(line);
    if (!t.empty() && t[0] == '[') {
      in_scenario = t.rfind("[scenario]", 0) == 0;
      out << line << "\n";
      if (in_scenario && !found) {
        out << key << " = " << value << "  # " << why << "\n";
        found = true;
      }
      continue;
    }
    if (in_scenario && t.rfind(key, 0) == 0 && trimmed(t.substr(key.size())).rfind("=", 0) == 0) {
      out << "# " << line << "  (overridden)\n";
      continue;
    }
    out << line << "\n";
  }
  return found ? out.str() : std::string();
}

}  // namespace

bool write_scenario_record(const std::string& scenario_path, const ScenarioOverrides& o,
                           const std::string& out_path) {
  if (!o.any()) {
    std::error_code ec;
    std::filesystem::copy_file(scenario_path, out_path,
                               std::filesystem::copy_options::overwrite_existing, ec);
    return !ec;
  }
  std::ifstream in(scenario_path);
  std::stringstream buf;
  buf << in.rdbuf();
  if (!in) return false;
  // The file as given with the overridden keys replaced in place; kept if it reads back with
  // the overrides in force, else (an unusual layout) the parsed table is written instead.
  std::string text = buf.str();
  if (o.duration > 0) text = with_key(text, "duration", number_text(o.duration), "--duration");
  if (!text.empty() && o.seed >= 0) text = with_key(text, "seed", std::to_string(o.seed), "--seed");
  bool kept = !text.empty();
  if (kept) {
    try {
      const toml::table t = toml::parse(text, scenario_path);
      if (o.duration > 0 && t["scenario"]["duration"].value<double>() != o.duration) kept = false;
      if (o.seed >= 0 && t["scenario"]["seed"].value<std::int64_t>() != o.seed) kept = false;
    } catch (const toml::parse_error&) {
      kept = false;
    }
  }
  std::ofstream out(out_path, std::ios::trunc);
  out << "# " << scenario_path << " as run, with the command-line overrides " << o.flags()
      << " in [scenario].\n";
  if (kept) {
    out << text;
    return static_cast<bool>(out);
  }
  toml::table root;
  try {
    root = toml::parse_file(scenario_path);  // (loaded and validated before the run)
  } catch (const toml::parse_error&) {
    return false;
  }
  toml::table* sc = root["scenario"].as_table();
  if (sc == nullptr) return false;
  if (o.duration > 0) sc->insert_or_assign("duration", o.duration);
  if (o.seed >= 0) sc->insert_or_assign("seed", static_cast<std::int64_t>(o.seed));
  out << "# (the file's comments and layout are not kept)\n\n" << root << "\n";
  return static_cast<bool>(out);
}

}  // namespace auv::sim
