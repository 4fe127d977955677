// Generic signal encoding from the catalogue: physical value <-> bits of a payload buffer.
// Bounded loops only (at most 64 bits per signal); never touches bytes outside [0, size).
#pragma once

#include <cstddef>
#include <cstdint>

#include "firmware/protocol/catalogue.hpp"

namespace auv::can {

// Raw little-endian bit field access. Return false if the field does not fit in size bytes.
bool put_bits(std::uint8_t* buf, std::size_t size, std::size_t start_bit, std::uint8_t bits,
              std::uint64_t raw);
bool get_bits(const std::uint8_t* buf, std::size_t size, std::size_t start_bit, std::uint8_t bits,
              std::uint64_t* raw);

// Physical value inside the signal's range (and finite)? Compared through the binary64 bit
// patterns (ordered as integers), so a float build checks a value without software doubles.
bool in_range(const SignalDef& s, double value);

// An unsigned integer signal with scale 1 and offset 0 (counters, stamps, indices): its
// physical value is its raw field, so these carry it as an integer, exactly, with the range
// checked in integers. False (nothing written / read) for any other signal.
bool is_integer_signal(const SignalDef& s);
bool encode_unsigned(const SignalDef& s, std::uint64_t value, std::uint8_t* buf, std::size_t size,
                     std::size_t base_bit = 0);
bool decode_unsigned(const SignalDef& s, const std::uint8_t* buf, std::size_t size,
                     std::uint64_t* value, std::size_t base_bit = 0);

// Writes value at s (shifted by base_bit). False if out of range, non-finite or not fitting.
bool encode_signal(const SignalDef& s, double value, std::uint8_t* buf, std::size_t size,
                   std::size_t base_bit = 0);
// Reads s (shifted by base_bit). False if it does not fit or decodes outside the range.
bool decode_signal(const SignalDef& s, const std::uint8_t* buf, std::size_t size, double* value,
                   std::size_t base_bit = 0);

}  // namespace auv::can
