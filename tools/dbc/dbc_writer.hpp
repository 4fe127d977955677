// Writes the DBC description of the CAN FD bus from the message catalogue
// (firmware/protocol/catalogue.hpp). docs/auv_formation.dbc is this function's output; a unit
// test checks that the committed file equals it.
#pragma once

#include <string>

namespace auv::can {

std::string generate_dbc();

}  // namespace auv::can
