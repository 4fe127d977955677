#include "hal/linux/candump_log.hpp"

#include <cctype>
#include <cstdint>
#include <fstream>
#include <stdexcept>

namespace auv::hal {
namespace {

// Largest seconds field whose stamp, in microseconds, fits a uint64.
constexpr std::uint64_t kMaxSeconds = (UINT64_MAX - 999999) / 1000000;

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

}  // namespace

std::string format_candump(const LogRecord& r) {
  char head[48];
  std::snprintf(head, sizeof head, "(%llu.%06llu) ",
                static_cast<unsigned long long>(r.stamp_us / 1000000),
                static_cast<unsigned long long>(r.stamp_us % 1000000));
  std::string s = head + r.iface + " ";
  char id[16];
  if (r.frame.extended) {
    std::snprintf(id, sizeof id, "%08X", static_cast<unsigned>(r.frame.id & 0x1FFFFFFF));
  } else {
    std::snprintf(id, sizeof id, "%03X", static_cast<unsigned>(r.frame.id & 0x7FF));
  }
  s += id;
  if (r.frame.fd) {
    s += "##";
    s += "0123456789ABCDEF"[r.frame.brs ? 1 : 0];
  } else {
    s += "#";
  }
  static const char* hex = "0123456789ABCDEF";
  for (std::size_t k = 0; k < r.frame.len && k < can::kFdMaxLen; ++k) {
    s += hex[r.frame.data[k] >> 4];
    s += hex[r.frame.data[k] & 0xF];
  }
  return s;
}

bool parse_candump(const std::string& line, LogRecord* r, std::string* error) {
  auto fail = [&](const char* why) {
    *error = why;
    return false;
  };
  std::size_t p = 0;
  if (line.empty() || line[0] != '(') return fail("missing '(' time stamp");
  const std::size_t close = line.find(')');
  const std::size_t dot = line.find('.');
  if (close == std::string::npos || dot == std::string::npos || dot > close)
    return fail("time stamp is not (seconds.micros)");
  std::uint64_t sec = 0, frac = 0;
  std::size_t frac_digits = 0;
  for (p = 1; p < dot; ++p) {
    if (!std::isdigit(static_cast<unsigned char>(line[p]))) return fail("bad time stamp seconds");
    sec = sec * 10 + static_cast<std::uint64_t>(line[p] - '0');
    // The stamp is held in microseconds: seconds beyond what that holds are refused, not
    // wrapped.
    if (sec > kMaxSeconds) return fail("time stamp seconds out of range");
  }
  for (p = dot + 1; p < close; ++p) {
    if (!std::isdigit(static_cast<unsigned char>(line[p]))) return fail("bad time stamp fraction");
    if (frac_digits < 6) {
      frac = frac * 10 + static_cast<std::uint64_t>(line[p] - '0');
      ++frac_digits;
    }
  }
  if (frac_digits == 0) return fail("bad time stamp fraction");
  for (; frac_digits < 6; ++frac_digits) frac *= 10;
  p = close + 1;
  if (p >= line.size() || line[p] != ' ') return fail("missing interface");
  ++p;
  const std::size_t sp = line.find(' ', p);
  if (sp == std::string::npos || sp == p) return fail("missing interface");
  LogRecord out;
  out.stamp_us = sec * 1000000 + frac;
  out.iface = line.substr(p, sp - p);
  p = sp + 1;
  const std::size_t hash = line.find('#', p);
  if (hash == std::string::npos) return fail("missing '#'");
  const std::size_t id_digits = hash - p;
  if (id_digits != 3 && id_digits != 8) return fail("id must have 3 or 8 hex digits");
  std::uint32_t id = 0;
  for (std::size_t k = p; k < hash; ++k) {
    const int v = hex_value(line[k]);
    if (v < 0) return fail("bad id");
    id = id * 16 + static_cast<std::uint32_t>(v);
  }
  out.frame.extended = id_digits == 8;
  if (!out.frame.extended && id > 0x7FF) return fail("standard id above 0x7FF");
  if (out.frame.extended && id > 0x1FFFFFFF) return fail("extended id above 29 bits");
  out.frame.id = id;
  p = hash + 1;
  std::size_t end = line.size();
  while (end > p && (line[end - 1] == '\r' || line[end - 1] == '\n' || line[end - 1] == ' ')) --end;
  if (p < end && line[p] == '#') {
    out.frame.fd = true;
    ++p;
    if (p >= end) return fail("missing FD flags");
    const int flags = hex_value(line[p]);
    if (flags < 0) return fail("bad FD flags");
    out.frame.brs = (flags & 1) != 0;
    ++p;
  } else if (p < end && (line[p] == 'R' || line[p] == 'r')) {
    return fail("remote frames are not supported");
  }
  const std::size_t digits = end - p;
  if (digits % 2 != 0) return fail("odd number of data hex digits");
  const std::size_t len = digits / 2;
  if (out.frame.fd ? !can::valid_fd_length(len) : len > can::kClassicMaxLen)
    return fail("data length is not a valid (FD) length");
  for (std::size_t k = 0; k < len; ++k) {
    const int hi = hex_value(line[p + 2 * k]);
    const int lo = hex_value(line[p + 2 * k + 1]);
    if (hi < 0 || lo < 0) return fail("bad data hex digit");
    out.frame.data[k] = static_cast<std::uint8_t>(hi * 16 + lo);
  }
  out.frame.len = static_cast<std::uint8_t>(len);
  out.frame.stamp_us = out.stamp_us;
  *r = out;
  return true;
}

std::vector<LogRecord> read_candump_file(const std::string& path) {
  std::ifstream in(path);
  if (!in) throw std::runtime_error(path + ": cannot open");
  std::vector<LogRecord> out;
  std::string line;
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    LogRecord r;
    std::string err;
    if (!parse_candump(line, &r, &err)) {
      throw std::runtime_error(path + ":" + std::to_string(n) + ": " + err);
    }
    out.push_back(r);
  }
  return out;
}

CandumpWriter::~CandumpWriter() {
  close();
}

bool CandumpWriter::open(const std::string& path, const std::string& iface) {
  close();
  f_ = std::fopen(path.c_str(), "w");
  iface_ = iface;
  return f_ != nullptr;
}

void CandumpWriter::write(const can::CanFrame& f, std::uint64_t stamp_us) {
  if (f_ == nullptr) return;
  LogRecord r;
  r.stamp_us = stamp_us;
  r.iface = iface_;
  r.frame = f;
  const std::string s = format_candump(r);
  std::fputs(s.c_str(), f_);
  std::fputc('\n', f_);
}

void CandumpWriter::close() {
  if (f_ != nullptr) std::fclose(f_);
  f_ = nullptr;
}

}  // namespace auv::hal
