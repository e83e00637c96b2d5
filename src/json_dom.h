// json_dom.h — private to the core: the JSON intake (hdc/json_intake.h) returning the parsed value.
#pragma once

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

#include "hdc/json_intake.h"

namespace hdc {

// The value of `text`, built by the intake's SAX pass (depth, size and duplicate-key checks as in
// check_json). Byte offsets in messages are offsets in `text` plus `base_offset` (the position of
// the text inside its file, e.g. 8 for a safetensors header). A top-level object with more than
// max_top_members members is refused while it is read ("more than N <members_what> in the
// top-level object"), so that a format with an entry limit never builds more than that.
nlohmann::json parse_json(const std::string& text, const std::string& source,
                          std::uint64_t max_bytes = kMaxJsonTextBytes, std::uint64_t base_offset = 0);
nlohmann::json parse_json(const char* begin, const char* end, const std::string& source,
                          std::uint64_t max_bytes = kMaxJsonTextBytes, std::uint64_t base_offset = 0,
                          std::size_t max_top_members = SIZE_MAX, const char* members_what = "members");

}  // namespace hdc
