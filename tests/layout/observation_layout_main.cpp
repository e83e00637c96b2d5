// hdc_observation_layout — writes or checks training/hdc_training/observation_layout.json, the
// observation layout table of include/hdc/observation.h as JSON (hdc::observation_layout_json()),
// the only copy of it that Python reads.
//
//   hdc_observation_layout --write FILE   rewrite FILE from the library
//   hdc_observation_layout --check FILE   exit 1 (and say how to fix it) if FILE differs
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>

#include "hdc/observation.h"

int main(int argc, char** argv) {
  if (argc != 3 || (std::strcmp(argv[1], "--write") != 0 && std::strcmp(argv[1], "--check") != 0)) {
    std::cerr << "usage: hdc_observation_layout --write|--check FILE\n";
    return 2;
  }
  const std::string want = hdc::observation_layout_json(), path = argv[2];
  if (std::strcmp(argv[1], "--write") == 0) {
    std::ofstream out(path, std::ios::binary);
    out << want;
    if (!out.flush()) {
      std::cerr << path << ": cannot write\n";
      return 1;
    }
    return 0;
  }
  std::ifstream in(path, std::ios::binary);
  std::stringstream have;
  have << in.rdbuf();
  if (!in || have.str() != want) {
    std::cerr << path << ": " << (in ? "differs from" : "missing; it is")
              << " the library's observation layout (include/hdc/observation.h, kObservationTerms).\n"
              << "Regenerate it: cmake --build BUILD --target observation_layout_json\nThe library's:\n"
              << want;
    return 1;
  }
  std::cout << path << ": the library's observation layout\n";
  return 0;
}
