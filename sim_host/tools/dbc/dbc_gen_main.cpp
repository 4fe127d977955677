// auv_dbc_gen: writes docs/auv_formation.dbc from the message catalogue.
//   auv_dbc_gen docs/auv_formation.dbc      (no argument: print to stdout)
//   auv_dbc_gen --markdown                  (the message tables of docs/protocol.md)
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>

#include "sim_host/tools/dbc/dbc_writer.hpp"

int main(int argc, char** argv) {
  if (argc == 2 && std::strcmp(argv[1], "--markdown") == 0) {
    std::cout << auv::can::generate_markdown_tables();
    return 0;
  }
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
