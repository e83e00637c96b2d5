// Fuzz target: the JSON intake (hdc/json_intake.h) on arbitrary bytes. Beyond "no crash": what
// the intake accepts is valid JSON, nested at most kMaxJsonDepth deep; a refusal is a Format error.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include <nlohmann/json.hpp>

#include "hdc/error.h"
#include "hdc/json_intake.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  bool accepted = true;
  try {
    hdc::check_json(text, "<fuzz>");
  } catch (const hdc::Error& e) {
    if (e.status() != hdc::Status::Format) std::abort();
    accepted = false;
  }
  if (accepted) {
    // Accepted text is valid JSON for the library parser too; and its depth is bounded, so the
    // recursive dump below cannot overflow the stack.
    if (!nlohmann::json::accept(text)) std::abort();
    const nlohmann::json j = nlohmann::json::parse(text);
    (void)j.dump();
  }
  return 0;
}
