#include "sim_host/tools/dbc/dbc_writer.hpp"

#include <cstdio>
#include <sstream>

#include "firmware/protocol/catalogue.hpp"
#include "hal/can_frame.hpp"

namespace auv::can {
namespace {

std::string num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

const char* sender_of(MessageKind k) {
  switch (k) {
    case MessageKind::kForceCommand:
    case MessageKind::kControllerStatus:
    case MessageKind::kTrajectory:
    case MessageKind::kMissionAck:
      return "AUV";
    default:
      return "SIM";
  }
}

// Frame length of a single-frame CAN FD transfer of d: payload + tail, rounded to a valid DLC.
std::size_t single_frame_len(const MessageDef& d) {
  return round_up_fd_length(static_cast<std::size_t>(d.fixed_bytes) + 1);
}

bool single_frame(const MessageDef& d) {
  return d.group == nullptr && d.fixed_bytes + 1u <= kFdMaxLen;
}

}  // namespace

std::string generate_dbc() {
  std::ostringstream o;
  o << "VERSION \"auv_formation 1\"\n\n";
  o << "NS_ :\n\tCM_\n\tBA_DEF_\n\tBA_\n\tSIG_VALTYPE_\n\n";
  o << "BS_:\n\n";
  o << "BU_: SIM AUV\n\n";
  std::ostringstream comments, attrs, valtypes;
  for (const MessageDef& d : kCatalogue) {
    const std::size_t copies = d.per_vehicle ? kIdVehicles : 1;
    for (std::size_t v = 0; v < copies; ++v) {
      const unsigned id = can_id(d.kind, static_cast<std::uint8_t>(v));
      std::string name = d.name;
      if (d.per_vehicle) name += "_v" + std::to_string(v);
      const std::size_t len = single_frame(d) ? single_frame_len(d) : kFdMaxLen;
      o << "BO_ " << id << " " << name << ": " << len << " " << sender_of(d.kind) << "\n";
      if (single_frame(d)) {
        for (std::uint8_t s = 0; s < d.signal_count; ++s) {
          const SignalDef& sig = d.signals[s];
          const bool is_signed = sig.type != SignalType::kUnsigned;
          o << " SG_ " << sig.name << " : " << sig.start_bit << "|" << unsigned{sig.bits} << "@1"
            << (is_signed ? "-" : "+") << " (" << num(sig.scale) << "," << num(sig.offset) << ") ["
            << num(sig.min) << "|" << num(sig.max) << "] \"" << sig.unit << "\" Vector__XXX\n";
          if (sig.type == SignalType::kFloat64) {
            valtypes << "SIG_VALTYPE_ " << id << " " << sig.name << " : 2;\n";
          }
        }
      }
      o << " SG_ tail : " << (len - 1) * 8 << "|8@1+ (1,0) [0|255] \"\" Vector__XXX\n\n";
      std::string comment = d.comment;
      if (!single_frame(d)) {
        comment +=
            ". Multi-frame transfer (tail byte + CRC-16/CCITT-FALSE, see "
            "docs/protocol.md); only the tail byte is at a fixed place";
      }
      comments << "CM_ BO_ " << id << " \"" << comment << "\";\n";
      attrs << "BA_ \"VFrameFormat\" BO_ " << id << " 14;\n";
    }
  }
  o << comments.str() << "\n";
  o << "BA_DEF_ BO_ \"VFrameFormat\" ENUM \"StandardCAN\",\"ExtendedCAN\",\"reserved\","
       "\"J1939PG\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\","
       "\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"reserved\",\"StandardCAN_FD\","
       "\"ExtendedCAN_FD\";\n";
  o << "BA_DEF_DEF_ \"VFrameFormat\" \"StandardCAN\";\n";
  o << attrs.str() << "\n";
  o << valtypes.str();
  return o.str();
}

std::string generate_markdown_tables() {
  std::ostringstream o;
  auto type_name = [](const SignalDef& sig) {
    switch (sig.type) {
      case SignalType::kFloat64:
        return "float64";
      case SignalType::kSigned:
        return "int";
      case SignalType::kUnsigned:
        return "uint";
    }
    return "?";
  };
  auto table = [&](const SignalDef* sigs, std::uint8_t count) {
    o << "| signal | start bit | bits | type | scale | offset | min | max | unit |\n";
    o << "|---|---|---|---|---|---|---|---|---|\n";
    for (std::uint8_t s = 0; s < count; ++s) {
      const SignalDef& sig = sigs[s];
      o << "| " << sig.name << " | " << sig.start_bit << " | " << unsigned{sig.bits} << " | "
        << type_name(sig) << " | " << num(sig.scale) << " | " << num(sig.offset) << " | "
        << num(sig.min) << " | " << num(sig.max) << " | " << sig.unit << " |\n";
    }
  };
  for (const MessageDef& d : kCatalogue) {
    char id[32];
    std::snprintf(id, sizeof id, d.per_vehicle ? "0x%03X + vehicle" : "0x%03X", d.base_id);
    o << "### " << d.name << " (id " << id << ")\n\n";
    o << d.comment << ". Payload " << d.fixed_bytes << " bytes";
    if (d.group != nullptr) {
      o << " + `length` x " << d.group_bytes << " bytes (at most " << unsigned{d.group_max}
        << " samples, " << d.fixed_bytes + d.group_bytes * d.group_max << " bytes)";
    }
    o << "; CAN FD: "
      << (single_frame(d) ? "single frame of " + std::to_string(single_frame_len(d)) + " bytes"
                          : std::string("multi-frame"))
      << "; classic CAN: " << ((d.fixed_bytes + 1u <= kClassicMaxLen) ? "single" : "multi-frame")
      << ".\n\n";
    table(d.signals, d.signal_count);
    if (d.group != nullptr) {
      o << "\nEach sample k (bits counted from byte " << d.fixed_bytes << " + " << d.group_bytes
        << " k):\n\n";
      table(d.group, d.group_count);
    }
    o << "\n";
  }
  return o.str();
}

}  // namespace auv::can
