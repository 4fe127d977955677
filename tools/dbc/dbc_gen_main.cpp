// auv_dbc_gen: writes docs/auv_formation.dbc from the message catalogue.
//   auv_dbc_gen docs/auv_formation.dbc      (no argument: print to stdout)
#include <cstdio>
#include <fstream>
#include <iostream>

#include "tools/dbc/dbc_writer.hpp"

int main(int argc, char** argv) {
  const std::string dbc = auv::can::generate_dbc();
  if (argc < 2) {
    std::cout << dbc;
    return 0;
  }
  std::ofstream f(argv[1], std::ios::binary);
  f << dbc;
  if (!f) {
    std::fprintf(stderr, "error: cannot write %s\n", argv[1]);
    return 1;
  }
  return 0;
}
