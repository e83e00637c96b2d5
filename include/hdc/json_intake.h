// hdc/json_intake.h — the one way libhdc parses JSON: the safetensors header, hdc.config, the
// robot spec, and the JSON files the simulation library and tools read (manifests, shard metadata).
//
// The intake is a SAX pass (nlohmann::json::sax_parse, which keeps its own stack instead of
// recursing) with three limits checked while it reads, before any later code walks the value:
//   - the text is at most a stated number of bytes (default kMaxJsonTextBytes);
//   - arrays and objects nest at most kMaxJsonDepth deep (the top-level value is depth 1), so no
//     later walk (dump, copy, compare, destructor) recurses deeper than that;
//   - no object holds the same key twice, at any level (JSON libraries keep the last silently).
// An error is hdc::Error(Format) naming the source, the rule, where possible the key path
// ("inference", "joints[3]") and the byte offset in the text:
//   h1.json: duplicate key "sampling" in "inference" at byte 812
// nlohmann-json stays private to the core: inside src/ the intake returns the parsed value
// (src/json_dom.h); this header offers the checks to code outside the core (sim/, tools/), which
// then hands the checked text to its own parser.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

#include "hdc/input_file.h"

namespace hdc {

// Nesting limit: the deepest file libhdc reads or writes nests 4 levels (a dataset manifest).
constexpr std::size_t kMaxJsonDepth = 64;
// Default size limit of a JSON text (the same as a JSON file's read limit).
constexpr std::uint64_t kMaxJsonTextBytes = kMaxJsonFileBytes;

// Throws hdc::Error(Format) "<source>: ..." unless `text` is one valid JSON value within the limits
// above (max_bytes for the size). `source` names the text in messages (a path, "hdc.config").
void check_json(const std::string& text, const std::string& source, std::uint64_t max_bytes = kMaxJsonTextBytes);

// read_input_file(path, what, max_bytes) followed by check_json(text, path, max_bytes): the text of
// a JSON file that any JSON parser may then parse without recursion or duplicate-key surprises.
std::string read_json_file(const std::string& path, const std::string& what,
                           std::uint64_t max_bytes = kMaxJsonFileBytes);

}  // namespace hdc
