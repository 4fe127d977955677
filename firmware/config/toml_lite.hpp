// A reader of the TOML subset that vehicle configuration files use, for targets without a heap
// (the Linux vehicle program today, a microcontroller later).
//
// Parses a caller-owned text buffer (not modified, need not be NUL-terminated) and hands every
// `key = value` to a handler with its table name and line. Nothing is allocated: values live in
// one fixed-size TomlValue owned by the parser.
//
// Supported: comments, blank lines, [table] and [table.sub] headers, bare keys, basic "..." and
// literal '...' strings (one line), integers and floats (decimal, '_' separators, exponents,
// inf/nan), true/false, arrays of numbers and arrays of arrays of numbers (multi-line, trailing
// comma). Refused with a clear error (the file is not half-read): arrays of tables, inline
// tables, dotted or quoted keys, multi-line strings, dates, hex/octal/binary integers, mixed
// arrays, a table defined twice.
//
// Decimal to binary: exact (correctly rounded) when the significand has at most 15 digits and
// the decimal exponent is within +-22, as for every value a configuration file holds; longer
// numbers are rounded to about 1e-15 relative.
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/config/config_error.hpp"
#include "firmware/core/config.hpp"

namespace auv::config {

inline constexpr std::size_t kMaxTomlString = 64;                            // bytes, decoded
inline constexpr std::size_t kMaxTomlRows = kMaxVehicles;                    // rows of a 2-D array
inline constexpr std::size_t kMaxTomlNumbers = kMaxVehicles * kMaxVehicles;  // numbers in all
inline constexpr std::size_t kMaxTomlName = 48;                              // table or key name

enum class TomlKind : std::uint8_t { kString, kInteger, kFloat, kBool, kArray, kArrayOfArrays };

struct TomlValue {
  TomlKind kind = TomlKind::kInteger;
  char string[kMaxTomlString + 1] = {};
  std::int64_t integer = 0;
  double number = 0;  // kInteger and kFloat: the value as a double
  bool boolean = false;
  // kArray: numbers[0, count). kArrayOfArrays: rows row_count, row r has row_length[r] numbers
  // starting at numbers[row_start[r]].
  std::size_t count = 0;
  double numbers[kMaxTomlNumbers] = {};
  std::size_t row_count = 0;
  std::size_t row_start[kMaxTomlRows] = {};
  std::size_t row_length[kMaxTomlRows] = {};
};

// What a value's kind is called in an error ("a string", "an integer", ...).
const char* toml_kind_name(TomlKind k);

// Called for every key in document order; `table` is "" before the first header. Returns false
// to stop the parse (after filling *error).
using TomlHandler = bool (*)(void* context, const char* table, const char* key, unsigned line,
                             const TomlValue& value, ConfigError* error);

// Called for every [table] header (may be nullptr): lets a schema refuse an unknown table even
// when it holds no key.
using TomlTableHandler = bool (*)(void* context, const char* table, unsigned line,
                                  ConfigError* error);

// Parses text[0, size). `file` names the buffer in error messages. Returns true when the whole
// text was read and the handlers accepted every table and key; false with *error filled
// otherwise.
bool parse_toml(const char* text, std::size_t size, const char* file, TomlHandler handler,
                TomlTableHandler table_handler, void* context, ConfigError* error);

}  // namespace auv::config
