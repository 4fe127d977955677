// `candump -l` log files: one frame per line,
//   (1609779922.655421) vcan0 343#B2040000        classic CAN (3 hex digits: standard id)
//   (1609779922.655421) vcan0 343##1B2040000      CAN FD: "##", one hex digit of flags
//                                                 (1 = BRS, 2 = ESI), then the data
// so that a recorded run replays with canplayer and reads with the usual tools.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "hal/can_frame.hpp"

namespace auv::hal {

struct LogRecord {
  std::uint64_t stamp_us = 0;  // the log's time stamp (s.us), here in microseconds
  std::string iface = "vcan0";
  can::CanFrame frame;
};

std::string format_candump(const LogRecord& r);
// Parses one line; false with *error set for anything that is not a well-formed data frame.
bool parse_candump(const std::string& line, LogRecord* r, std::string* error);
// All records of a file; throws std::runtime_error naming file and line on a bad line.
std::vector<LogRecord> read_candump_file(const std::string& path);

class CandumpWriter {
 public:
  CandumpWriter() = default;
  ~CandumpWriter();
  CandumpWriter(const CandumpWriter&) = delete;
  CandumpWriter& operator=(const CandumpWriter&) = delete;
  bool open(const std::string& path, const std::string& iface);
  bool is_open() const { return f_ != nullptr; }
  void write(const can::CanFrame& f, std::uint64_t stamp_us);
  void close();

 private:
  std::FILE* f_ = nullptr;
  std::string iface_;
};

}  // namespace auv::hal
