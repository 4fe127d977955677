# Writes a binary file as a C++ byte array (the replay recording the image embeds).
# Run as: cmake -DIN=<file> -DOUT=<file.cpp> -P bin_to_cpp.cmake
file(READ ${IN} hex HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "0x\\1," bytes "${hex}")
string(REGEX REPLACE "((0x..,){32})" "\\1\n" bytes "${bytes}")
file(WRITE ${OUT} "// Generated from ${IN} by bin_to_cpp.cmake; do not edit.
#include \"firmware/baremetal/replay_data.hpp\"

namespace auv::replay {
alignas(8) const std::uint8_t kRecording[] = {
${bytes}
};
const std::size_t kRecordingSize = sizeof kRecording;
}  // namespace auv::replay
")
