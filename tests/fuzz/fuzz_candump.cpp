// libFuzzer target: the candump log reader (hal/linux/candump_log). Any byte string is
// one line. Oracle: a line is refused with a message, or it parses to a record that formats
// back to a line that parses to the same record, whose time stamp is the one written in the
// line (no silent wrap) and whose frame is a valid classic or FD data frame.
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "hal/linux/candump_log.hpp"

namespace {

[[noreturn]] void finding(const char* what, const std::string& line) {
  std::fprintf(stderr, "candump oracle: %s: \"%s\"\n", what, line.c_str());
  std::abort();
}

bool same(const auv::hal::LogRecord& a, const auv::hal::LogRecord& b) {
  if (a.stamp_us != b.stamp_us || a.iface != b.iface) return false;
  const auv::can::CanFrame &f = a.frame, &g = b.frame;
  if (f.id != g.id || f.extended != g.extended || f.fd != g.fd || f.len != g.len) return false;
  if (f.fd && f.brs != g.brs) return false;
  for (std::size_t k = 0; k < f.len; ++k) {
    if (f.data[k] != g.data[k]) return false;
  }
  return true;
}

// The seconds written in "(SSS.FFF...)" without leading zeros ("0" for none).
std::string seconds_text(const std::string& line) {
  const std::size_t dot = line.find('.');
  std::string s = line.substr(1, dot - 1);
  s.erase(0, s.find_first_not_of('0'));
  return s.empty() ? "0" : s;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string line(reinterpret_cast<const char*>(data), size);
  auv::hal::LogRecord r;
  std::string error;
  if (!auv::hal::parse_candump(line, &r, &error)) {
    if (error.empty()) finding("refused without a message", line);
    return 0;
  }
  const auv::can::CanFrame& f = r.frame;
  if (f.fd ? !auv::can::valid_fd_length(f.len) : f.len > auv::can::kClassicMaxLen) {
    finding("accepted an invalid data length", line);
  }
  if (f.id > (f.extended ? 0x1FFFFFFFu : 0x7FFu)) finding("accepted an id out of range", line);
  if (seconds_text(line) != std::to_string(r.stamp_us / 1000000)) {
    finding("time stamp seconds changed on reading", line);
  }
  const std::string again = auv::hal::format_candump(r);
  auv::hal::LogRecord back;
  if (!auv::hal::parse_candump(again, &back, &error)) {
    finding(("its own formatting does not parse back (" + error + ")").c_str(), again);
  }
  if (!same(r, back)) finding("formatting and reading back changes the record", again);
  return 0;
}
