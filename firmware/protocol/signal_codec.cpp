#include "firmware/protocol/signal_codec.hpp"

#include <cmath>
#include <cstring>

namespace auv::can {

namespace {
// A field of at most 64 bits spans at most 9 bytes: each pass handles the bits of one byte, so
// a byte-aligned field is a byte copy and a float64 signal takes 8 passes instead of 64.
constexpr int kMaxFieldBytes = 9;
}  // namespace

bool put_bits(std::uint8_t* buf, std::size_t size, std::size_t start_bit, std::uint8_t bits,
              std::uint64_t raw) {
  if (bits == 0 || bits > 64 || start_bit + bits > size * 8) return false;
  std::uint64_t v = raw;
  if (start_bit % 8 == 0 && bits % 8 == 0) {
    // Whole bytes (every float64 signal of the catalogue): the loop below would write the same
    // bytes with a full mask each, little-endian.
    for (std::size_t i = start_bit / 8; i < (start_bit + bits) / 8; ++i) {
      buf[i] = static_cast<std::uint8_t>(v & 0xFFu);
      v >>= 8;
    }
    return true;
  }
  std::size_t pos = start_bit;
  unsigned left = bits;
  for (int i = 0; i < kMaxFieldBytes && left > 0; ++i) {
    const unsigned off = static_cast<unsigned>(pos % 8);
    const unsigned n = left < 8 - off ? left : 8 - off;
    const auto mask = static_cast<std::uint8_t>(((1u << n) - 1u) << off);
    const auto field = static_cast<std::uint8_t>((static_cast<unsigned>(v & 0xFFu) << off) & mask);
    buf[pos / 8] = static_cast<std::uint8_t>((buf[pos / 8] & ~mask) | field);
    v >>= n;
    pos += n;
    left -= n;
  }
  return true;
}

bool get_bits(const std::uint8_t* buf, std::size_t size, std::size_t start_bit, std::uint8_t bits,
              std::uint64_t* raw) {
  if (bits == 0 || bits > 64 || start_bit + bits > size * 8) return false;
  std::uint64_t v = 0;
  std::size_t pos = start_bit;
  unsigned got = 0;
  for (int i = 0; i < kMaxFieldBytes && got < bits; ++i) {
    const unsigned off = static_cast<unsigned>(pos % 8);
    const unsigned n = bits - got < 8 - off ? bits - got : 8 - off;
    const std::uint64_t chunk = (static_cast<unsigned>(buf[pos / 8]) >> off) & ((1u << n) - 1u);
    v |= chunk << got;
    pos += n;
    got += n;
  }
  *raw = v;
  return true;
}

namespace {

constexpr std::uint64_t kSignBit = std::uint64_t{1} << 63;

// Binary64 bits as an integer that orders like the values: -0 and +0 both map to 0, a NaN lies
// beyond the infinity of its sign, so it is outside every range [min, max] of ordered values.
std::int64_t order_key(double v) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  const auto magnitude = static_cast<std::int64_t>(b & ~kSignBit);
  return (b & kSignBit) != 0 ? -magnitude : magnitude;
}

// floor(v) for v >= 0 (v < 0 or NaN: false), saturated at 2^64 - 1; *exact when v is whole.
// Integer operations on the bit pattern only.
bool floor_u64(double v, std::uint64_t* out, bool* exact) {
  std::uint64_t b = 0;
  std::memcpy(&b, &v, sizeof b);
  const int biased = static_cast<int>((b >> 52) & 0x7FF);
  const std::uint64_t mantissa = b & ((std::uint64_t{1} << 52) - 1u);
  if ((b & kSignBit) != 0 && (biased != 0 || mantissa != 0)) return false;  // negative
  if (biased == 0x7FF) {
    if (mantissa != 0) return false;  // NaN
    *out = ~std::uint64_t{0};         // +inf
    *exact = false;
    return true;
  }
  const int e = biased - 1023;
  if (e < 0) {
    *out = 0;
    *exact = biased == 0 && mantissa == 0;
    return true;
  }
  if (e >= 64) {
    *out = ~std::uint64_t{0};
    *exact = false;
    return true;
  }
  const std::uint64_t significand = mantissa | (std::uint64_t{1} << 52);
  if (e >= 52) {
    *out = significand << (e - 52);
    *exact = true;
  } else {
    *out = significand >> (52 - e);
    *exact = (significand & ((std::uint64_t{1} << (52 - e)) - 1u)) == 0;
  }
  return true;
}

// Integer v inside [s.min, s.max] as real numbers: v >= ceil(min) and v <= floor(max).
bool integer_in_range(const SignalDef& s, std::uint64_t v) {
  std::uint64_t hi = 0, lo = 0;
  bool hi_exact = false, lo_exact = false;
  if (!floor_u64(s.max, &hi, &hi_exact) || v > hi) return false;
  if (!floor_u64(s.min, &lo, &lo_exact)) return order_key(s.min) <= 0;  // min < 0 (or NaN)
  return lo_exact ? v >= lo : v > lo;
}

}  // namespace

bool in_range(const SignalDef& s, double value) {
  // The same as value >= s.min && value <= s.max (NaN fails) for the finite bounds of the
  // catalogue, in integer operations.
  const std::int64_t k = order_key(value);
  return k >= order_key(s.min) && k <= order_key(s.max);
}

bool is_integer_signal(const SignalDef& s) {
  // scale == 1 and offset == 0 (either zero), compared as bit patterns.
  constexpr std::int64_t kOneKey = std::int64_t{0x3FF} << 52;
  return s.type == SignalType::kUnsigned && order_key(s.scale) == kOneKey &&
         order_key(s.offset) == 0;
}

bool encode_unsigned(const SignalDef& s, std::uint64_t value, std::uint8_t* buf, std::size_t size,
                     std::size_t base_bit) {
  if (!is_integer_signal(s) || !integer_in_range(s, value)) return false;
  if (s.bits < 64 && (value >> s.bits) != 0) return false;
  return put_bits(buf, size, base_bit + s.start_bit, s.bits, value);
}

bool decode_unsigned(const SignalDef& s, const std::uint8_t* buf, std::size_t size,
                     std::uint64_t* value, std::size_t base_bit) {
  std::uint64_t raw = 0;
  if (!is_integer_signal(s) || !get_bits(buf, size, base_bit + s.start_bit, s.bits, &raw)) {
    return false;
  }
  if (!integer_in_range(s, raw)) return false;
  *value = raw;
  return true;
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
