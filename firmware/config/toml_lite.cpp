#include "firmware/config/toml_lite.hpp"

#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <limits>

namespace auv::config {
namespace {

constexpr std::size_t kMaxTables = 32;  // distinct [table] headers per file

bool is_bare_key_char(char c) {
  return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' ||
         c == '-';
}
bool is_digit(char c) {
  return c >= '0' && c <= '9';
}

// 10^k for k in [0, 22]: every one is exactly representable in a double.
double exact_power_of_ten(int k) {
  double p = 1.0;
  for (int i = 0; i < k; ++i) p *= 10.0;
  return p;
}

class Parser {
 public:
  Parser(const char* text, std::size_t size, const char* file, TomlHandler handler,
         TomlTableHandler table_handler, void* context, ConfigError* error)
      : p_(text),
        end_(text + size),
        file_(file),
        handler_(handler),
        table_handler_(table_handler),
        context_(context),
        error_(error) {}

  bool run() {
    while (p_ < end_) {
      skip_blank();
      if (p_ >= end_) break;
      const char c = *p_;
      if (c == '#') {
        skip_comment();
      } else if (c == '\n') {
        ++p_;
        ++line_;
      } else if (c == '[') {
        if (!table_header()) return false;
      } else if (is_bare_key_char(c)) {
        if (!key_value()) return false;
      } else if (c == '"' || c == '\'') {
        return fail("quoted keys are not supported (use a bare key: letters, digits, _ and -)");
      } else {
        return fail("expected a key, a [table] header or a comment, got '%c'", c);
      }
    }
    return true;
  }

 private:
  bool fail(const char* what, ...) __attribute__((format(printf, 2, 3)));

  void skip_blank() {
    while (p_ < end_ && (*p_ == ' ' || *p_ == '\t' || *p_ == '\r')) ++p_;
  }
  void skip_comment() {
    while (p_ < end_ && *p_ != '\n') ++p_;
  }
  // After a header or a value: blanks, an optional comment, then a newline or the end.
  bool end_of_line() {
    skip_blank();
    if (p_ < end_ && *p_ == '#') skip_comment();
    if (p_ >= end_) return true;
    if (*p_ != '\n') return fail("expected the end of the line, got '%c'", *p_);
    ++p_;
    ++line_;
    return true;
  }
  // Inside arrays: blanks, comments and newlines.
  void skip_space_in_array() {
    for (;;) {
      skip_blank();
      if (p_ < end_ && *p_ == '#') skip_comment();
      if (p_ < end_ && *p_ == '\n') {
        ++p_;
        ++line_;
        continue;
      }
      return;
    }
  }

  bool table_header() {
    ++p_;  // '['
    if (p_ < end_ && *p_ == '[') return fail("arrays of tables ([[...]]) are not supported");
    skip_blank();
    std::size_t n = 0;
    while (p_ < end_ && (is_bare_key_char(*p_) || *p_ == '.')) {
      if (n >= kMaxTomlName) return fail("table name longer than %zu characters", kMaxTomlName);
      table_[n++] = *p_++;
    }
    table_[n] = '\0';
    skip_blank();
    if (n == 0 || table_[0] == '.' || table_[n - 1] == '.' || std::strstr(table_, "..")) {
      return fail("expected a table name (bare keys separated by '.') after '['");
    }
    if (p_ >= end_ || *p_ != ']') return fail("expected ']' after the table name");
    ++p_;
    for (std::size_t i = 0; i < table_count_; ++i) {
      if (std::strcmp(tables_[i], table_) == 0) return fail("table [%s] defined twice", table_);
    }
    if (table_count_ >= kMaxTables) return fail("more than %zu tables", kMaxTables);
    std::memcpy(tables_[table_count_++], table_, n + 1);
    if (table_handler_ != nullptr && !table_handler_(context_, table_, line_, error_)) return false;
    return end_of_line();
  }

  bool key_value() {
    char key[kMaxTomlName + 1];
    std::size_t n = 0;
    while (p_ < end_ && is_bare_key_char(*p_)) {
      if (n >= kMaxTomlName) return fail("key longer than %zu characters", kMaxTomlName);
      key[n++] = *p_++;
    }
    key[n] = '\0';
    skip_blank();
    if (p_ < end_ && *p_ == '.') {
      return fail("dotted keys are not supported (write [%s%s%s] and then the key)", table_,
                  table_[0] ? "." : "", key);
    }
    if (p_ >= end_ || *p_ != '=') return fail("expected '=' after the key '%s'", key);
    ++p_;
    skip_blank();
    const unsigned key_line = line_;
    if (!value()) return false;
    if (!handler_(context_, table_, key, key_line, value_, error_)) return false;
    return end_of_line();
  }

  bool value() {
    value_.count = 0;
    value_.row_count = 0;
    if (p_ >= end_ || *p_ == '\n' || *p_ == '#') return fail("expected a value after '='");
    const char c = *p_;
    if (c == '"' || c == '\'') return string_value();
    if (c == '[') return array_value();
    if (c == '{') return fail("inline tables ({...}) are not supported");
    if (starts_with("true")) {
      p_ += 4;
      value_.kind = TomlKind::kBool;
      value_.boolean = true;
      return true;
    }
    if (starts_with("false")) {
      p_ += 5;
      value_.kind = TomlKind::kBool;
      value_.boolean = false;
      return true;
    }
    bool is_integer = false;
    std::int64_t integer = 0;
    double number = 0;
    if (!number_token(&is_integer, &integer, &number)) return false;
    value_.kind = is_integer ? TomlKind::kInteger : TomlKind::kFloat;
    value_.integer = integer;
    value_.number = number;
    return true;
  }

  bool starts_with(const char* word) const {
    const std::size_t n = std::strlen(word);
    if (static_cast<std::size_t>(end_ - p_) < n || std::memcmp(p_, word, n) != 0) return false;
    return p_ + n == end_ || !is_bare_key_char(p_[n]);
  }

  bool string_value() {
    const char quote = *p_;
    if (end_ - p_ >= 3 && p_[1] == quote && p_[2] == quote) {
      return fail("multi-line strings are not supported");
    }
    ++p_;
    std::size_t n = 0;
    for (;;) {
      if (p_ >= end_ || *p_ == '\n') return fail("unterminated string");
      char c = *p_++;
      if (c == quote) break;
      if (c == '\\' && quote == '"') {
        if (p_ >= end_) return fail("unterminated string");
        const char e = *p_++;
        switch (e) {
          case '"':
          case '\\':
            c = e;
            break;
          case 'n':
            c = '\n';
            break;
          case 't':
            c = '\t';
            break;
          default:
            return fail("unsupported escape '\\%c' in a string", e);
        }
      }
      if (n >= kMaxTomlString) return fail("string longer than %zu bytes", kMaxTomlString);
      value_.string[n++] = c;
    }
    value_.string[n] = '\0';
    value_.kind = TomlKind::kString;
    return true;
  }

  // One number inside an array (must be a number: arrays hold numbers only).
  bool array_number() {
    if (p_ < end_ && (*p_ == '"' || *p_ == '\'' || *p_ == 't' || *p_ == 'f' || *p_ == '{')) {
      return fail("arrays may hold numbers only");
    }
    bool is_integer = false;
    std::int64_t integer = 0;
    double number = 0;
    if (!number_token(&is_integer, &integer, &number)) return false;
    if (value_.count >= kMaxTomlNumbers) return fail("more than %zu numbers", kMaxTomlNumbers);
    value_.numbers[value_.count++] = number;
    return true;
  }

  // [a, b, ...] of numbers, or [[...], [...]] of rows of numbers.
  bool array_value() {
    ++p_;  // '['
    skip_space_in_array();
    const bool nested = p_ < end_ && *p_ == '[';
    value_.kind = nested ? TomlKind::kArrayOfArrays : TomlKind::kArray;
    for (;;) {
      skip_space_in_array();
      if (p_ >= end_) return fail("unterminated array");
      if (*p_ == ']') {
        ++p_;
        return true;
      }
      if (nested) {
        if (*p_ != '[') return fail("expected '[' (a row of numbers) in an array of arrays");
        if (value_.row_count >= kMaxTomlRows) return fail("more than %zu rows", kMaxTomlRows);
        const std::size_t r = value_.row_count++;
        value_.row_start[r] = value_.count;
        ++p_;
        for (;;) {
          skip_space_in_array();
          if (p_ >= end_) return fail("unterminated array");
          if (*p_ == ']') {
            ++p_;
            break;
          }
          if (*p_ == '[') return fail("arrays nested deeper than two levels are not supported");
          if (!array_number()) return false;
          if (!separator()) return false;
        }
        value_.row_length[r] = value_.count - value_.row_start[r];
      } else {
        if (*p_ == '[') return fail("mixed arrays (numbers and arrays) are not supported");
        if (!array_number()) return false;
      }
      if (!separator()) return false;
    }
  }

  // After an array element: ',' or the closing ']' (left for the caller).
  bool separator() {
    skip_space_in_array();
    if (p_ < end_ && *p_ == ',') {
      ++p_;
      return true;
    }
    if (p_ >= end_) return fail("unterminated array");
    if (*p_ == ']') return true;
    return fail("expected ',' or ']' in the array");
  }

  // A decimal integer or float: [+-] digits [. digits] [e [+-] digits], '_' between digits;
  // also inf and nan.
  bool number_token(bool* is_integer, std::int64_t* integer, double* number) {
    bool negative = false;
    if (p_ < end_ && (*p_ == '+' || *p_ == '-')) negative = *p_++ == '-';
    if (starts_with("inf") || starts_with("nan")) {
      const bool inf = *p_ == 'i';
      p_ += 3;
      *is_integer = false;
      *number =
          inf ? std::numeric_limits<double>::infinity() : std::numeric_limits<double>::quiet_NaN();
      if (negative) *number = -*number;
      return true;
    }
    if (p_ >= end_ || !is_digit(*p_))
      return fail("expected a value (number, string, boolean or array)");
    if (*p_ == '0' && p_ + 1 < end_ && (p_[1] == 'x' || p_[1] == 'o' || p_[1] == 'b')) {
      return fail("hexadecimal, octal and binary integers are not supported");
    }
    std::uint64_t significand = 0;
    int digits = 0;    // significant digits kept in `significand`
    int dropped = 0;   // integer-part digits beyond those kept (scale up by 10^dropped)
    int fraction = 0;  // fraction digits kept (scale down)
    bool any_digit = false;
    bool overflow = false;
    bool is_int = true;
    auto read_digits = [&](bool in_fraction) -> bool {
      bool previous_digit = false;
      while (p_ < end_ && (is_digit(*p_) || *p_ == '_')) {
        if (*p_ == '_') {
          if (!previous_digit || p_ + 1 >= end_ || !is_digit(p_[1])) {
            return fail("'_' in a number must stand between two digits");
          }
          ++p_;
          previous_digit = false;
          continue;
        }
        const auto d = static_cast<std::uint64_t>(*p_ - '0');
        any_digit = true;
        previous_digit = true;
        if (digits < 19) {
          if (significand != 0 || d != 0) ++digits;
          significand = significand * 10 + d;
          if (in_fraction) ++fraction;
        } else {
          overflow = true;
          if (!in_fraction) ++dropped;
        }
        ++p_;
      }
      return true;
    };
    const char* int_start = p_;
    if (!read_digits(false)) return false;
    if (p_ - int_start > 1 && *int_start == '0') return fail("leading zeros are not allowed");
    if (p_ < end_ && (*p_ == '-' || *p_ == ':')) return fail("dates and times are not supported");
    if (p_ < end_ && *p_ == '.') {
      is_int = false;
      ++p_;
      if (p_ >= end_ || !is_digit(*p_)) return fail("expected a digit after '.'");
      if (!read_digits(true)) return false;
    }
    int exponent = 0;
    if (p_ < end_ && (*p_ == 'e' || *p_ == 'E')) {
      is_int = false;
      ++p_;
      bool exp_negative = false;
      if (p_ < end_ && (*p_ == '+' || *p_ == '-')) exp_negative = *p_++ == '-';
      if (p_ >= end_ || !is_digit(*p_)) return fail("expected digits in the exponent");
      while (p_ < end_ && is_digit(*p_)) {
        if (exponent < 10000) exponent = exponent * 10 + (*p_ - '0');
        ++p_;
      }
      if (exp_negative) exponent = -exponent;
    }
    if (!any_digit) return fail("expected a number");
    if (p_ < end_ && is_bare_key_char(*p_)) return fail("unexpected '%c' in a number", *p_);

    if (is_int) {
      const std::uint64_t limit =
          negative ? static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()) + 1
                   : static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max());
      if (overflow || significand > limit) return fail("integer out of the 64-bit range");
      *is_integer = true;
      *integer = negative ? static_cast<std::int64_t>(0 - significand)
                          : static_cast<std::int64_t>(significand);
      *number = static_cast<double>(*integer);
      return true;
    }
    *is_integer = false;
    const int scale = exponent + dropped - fraction;
    double v = 0;
    if (significand == 0) {
      v = 0;
    } else if (significand <= (std::uint64_t{1} << 53) && scale >= -22 && scale <= 22) {
      // Both operands exact: one correctly rounded multiplication or division.
      const auto m = static_cast<double>(significand);
      v = scale >= 0 ? m * exact_power_of_ten(scale) : m / exact_power_of_ten(-scale);
    } else {
      long double m = static_cast<long double>(significand);
      int s = scale;
      while (s > 0 && m < static_cast<long double>(std::numeric_limits<double>::max())) {
        m *= 10.0L;
        --s;
      }
      while (s < 0 && m != 0.0L) {
        m /= 10.0L;
        ++s;
      }
      v = static_cast<double>(m);
    }
    *number = negative ? -v : v;
    return true;
  }

  const char* p_;
  const char* end_;
  const char* file_;
  TomlHandler handler_;
  TomlTableHandler table_handler_;
  void* context_;
  ConfigError* error_;
  unsigned line_ = 1;
  char table_[kMaxTomlName + 1] = {};
  char tables_[kMaxTables][kMaxTomlName + 1] = {};
  std::size_t table_count_ = 0;
  TomlValue value_{};
};

bool Parser::fail(const char* what, ...) {
  char text[ConfigError::kMaxMessage];
  va_list args;
  va_start(args, what);
  std::vsnprintf(text, sizeof text, what, args);
  va_end(args);
  set_error(error_, file_, line_, "TOML syntax error: %s", text);
  return false;
}

}  // namespace

const char* toml_kind_name(TomlKind k) {
  switch (k) {
    case TomlKind::kString:
      return "a string";
    case TomlKind::kInteger:
      return "an integer";
    case TomlKind::kFloat:
      return "a floating-point number";
    case TomlKind::kBool:
      return "a boolean";
    case TomlKind::kArray:
      return "an array";
    case TomlKind::kArrayOfArrays:
      return "an array of arrays";
  }
  return "a value";
}

bool parse_toml(const char* text, std::size_t size, const char* file, TomlHandler handler,
                TomlTableHandler table_handler, void* context, ConfigError* error) {
  if (text == nullptr || handler == nullptr) {
    set_error(error, file, 0, "no text to parse");
    return false;
  }
  Parser parser(text, size, file, handler, table_handler, context, error);
  return parser.run();
}

}  // namespace auv::config
