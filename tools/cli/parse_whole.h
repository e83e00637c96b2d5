// parse_whole.h — a whole-string number parse for the tools' option values (std::sto* that must
// consume every character), shared by the argument parser (cli.h) and the --dr-range spec (sim/).
#pragma once

#include <cstddef>
#include <string>

namespace hdc::cli {

// Parses all of `v` with `parse` (a std::sto* call); false when it throws or leaves characters.
template <class T, class Parse>
bool parse_whole(const std::string& v, Parse parse, T& out) {
  std::size_t used = 0;
  try {
    out = parse(v, &used);
  } catch (...) {
    return false;
  }
  return !v.empty() && used == v.size();
}

}  // namespace hdc::cli
