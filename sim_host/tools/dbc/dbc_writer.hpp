// Writes the DBC description of the CAN FD bus from the message catalogue
// (firmware/protocol/catalogue.hpp). docs/auv_formation.dbc is this function's output; a unit
// test checks that the committed file equals it.
#pragma once

#include <string>

namespace auv::can {

std::string generate_dbc();
// The message tables of docs/protocol.md (between its "catalogue:begin/end" markers), from
// the same catalogue; a unit test checks the document contains exactly this text.
std::string generate_markdown_tables();

}  // namespace auv::can
