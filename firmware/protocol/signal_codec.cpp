#include "firmware/protocol/signal_codec.hpp"

#include <cmath>
#include <cstring>

namespace auv::can {

bool put_bits(std::uint8_t* buf, std::size_t size, std::size_t start_bit, std::uint8_t bits,
              std::uint64_t raw) {
  if (bits == 0 || bits > 64 || start_bit + bits > size * 8) return false;
  for (std::uint8_t b = 0; b < bits; ++b) {
    const std::size_t pos = start_bit + b;
    const auto mask = static_cast<std::uint8_t>(1u << (pos % 8));
    if ((raw >> b) & 1u) {
      buf[pos / 8] = static_cast<std::uint8_t>(buf[pos / 8] | mask);
    } else {
      buf[pos / 8] = static_cast<std::uint8_t>(buf[pos / 8] & ~mask);
    }
  }
  return true;
}

bool get_bits(const std::uint8_t* buf, std::size_t size, std::size_t start_bit, std::uint8_t bits,
              std::uint64_t* raw) {
  if (bits == 0 || bits > 64 || start_bit + bits > size * 8) return false;
  std::uint64_t v = 0;
  for (std::uint8_t b = 0; b < bits; ++b) {
    const std::size_t pos = start_bit + b;
    if ((buf[pos / 8] >> (pos % 8)) & 1u) v |= (std::uint64_t{1} << b);
  }
  *raw = v;
  return true;
}

bool in_range(const SignalDef& s, double value) {
  // Written so that NaN fails (every comparison with NaN is false).
  return value >= s.min && value <= s.max;
}

bool encode_signal(const SignalDef& s, double value, std::uint8_t* buf, std::size_t size,
                   std::size_t base_bit) {
  if (!in_range(s, value)) return false;
  std::uint64_t raw = 0;
  switch (s.type) {
    case SignalType::kFloat64:
      std::memcpy(&raw, &value, sizeof raw);
      break;
    case SignalType::kUnsigned: {
      const double r = std::nearbyint((value - s.offset) / s.scale);
      const double top = s.bits == 64 ? 18446744073709551615.0 : std::ldexp(1.0, s.bits) - 1.0;
      if (r < 0 || r > top) return false;
      raw = static_cast<std::uint64_t>(r);
      break;
    }
    case SignalType::kSigned: {
      const double r = std::nearbyint((value - s.offset) / s.scale);
      const double half = std::ldexp(1.0, s.bits - 1);
      if (r < -half || r > half - 1.0) return false;
      raw = static_cast<std::uint64_t>(static_cast<std::int64_t>(r));
      if (s.bits < 64) raw &= (std::uint64_t{1} << s.bits) - 1u;
      break;
    }
  }
  return put_bits(buf, size, base_bit + s.start_bit, s.bits, raw);
}

bool decode_signal(const SignalDef& s, const std::uint8_t* buf, std::size_t size, double* value,
                   std::size_t base_bit) {
  std::uint64_t raw = 0;
  if (!get_bits(buf, size, base_bit + s.start_bit, s.bits, &raw)) return false;
  double v = 0;
  switch (s.type) {
    case SignalType::kFloat64:
      std::memcpy(&v, &raw, sizeof v);
      break;
    case SignalType::kUnsigned:
      v = static_cast<double>(raw) * s.scale + s.offset;
      break;
    case SignalType::kSigned: {
      std::int64_t sv = 0;
      if (s.bits < 64 && ((raw >> (s.bits - 1)) & 1u)) {
        raw |= ~((std::uint64_t{1} << s.bits) - 1u);  // sign-extend
      }
      std::memcpy(&sv, &raw, sizeof sv);
      v = static_cast<double>(sv) * s.scale + s.offset;
      break;
    }
  }
  if (!in_range(s, v)) return false;
  *value = v;
  return true;
}

}  // namespace auv::can
