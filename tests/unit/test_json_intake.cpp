// The JSON intake (hdc/json_intake.h): size, nesting depth and duplicate keys are checked while the
// text is read, without recursion, and every error names the source, the key path and the byte.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "hdc/error.h"
#include "hdc/json_intake.h"

namespace {

// The message of the Format error check_json throws ("" when it accepts).
std::string refusal(const std::string& text, std::uint64_t max_bytes = hdc::kMaxJsonTextBytes) {
  try {
    hdc::check_json(text, "t.json", max_bytes);
    return "";
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::Format);
    return e.what();
  }
}

std::string nested(std::size_t depth, char open = '[', char close = ']') {
  return std::string(depth, open) + std::string(depth, close);
}

}  // namespace

TEST_CASE("json intake: valid JSON within the limits is accepted", "[json]") {
  CHECK(refusal("{}").empty());
  CHECK(refusal(" [1, -2, 3.5, \"x\", true, false, null, {\"a\": {\"b\": []}}] ").empty());
  CHECK(refusal(R"({"a": 1, "b": {"a": 2}, "c": [{"a": 3}, {"a": 4}]})").empty());  // same key in other objects
  CHECK(refusal(nested(hdc::kMaxJsonDepth)).empty());
  std::string objects;
  for (std::size_t i = 1; i < hdc::kMaxJsonDepth; ++i) objects += "{\"k\":";
  objects += "{}" + std::string(hdc::kMaxJsonDepth - 1, '}');
  CHECK(refusal(objects).empty());
}

TEST_CASE("json intake: nesting deeper than kMaxJsonDepth is refused, at any size, without a crash", "[json]") {
  REQUIRE(hdc::kMaxJsonDepth == 64);
  const std::string over = refusal(nested(hdc::kMaxJsonDepth + 1));
  CHECK_THAT(over, Catch::Contains("t.json: nesting deeper than 64 levels (the limit) at byte 64"));
  // 200 KB of '[' (and of {"a": ...), the inputs that overflowed the stack before the intake.
  CHECK_THAT(refusal(std::string(200000, '[')), Catch::Contains("nesting deeper than 64 levels"));
  CHECK_THAT(refusal(nested(100000)), Catch::Contains("nesting deeper than 64 levels"));
  std::string objects;
  for (int i = 0; i < 40000; ++i) objects += "{\"a\":";
  CHECK_THAT(refusal(objects), Catch::Contains("at byte 320 in \"a.a.a"));
  // The path names where the limit was reached.
  CHECK_THAT(refusal("{\"x\": [1, " + nested(70) + "]}"), Catch::Contains("in \"x[1][0][0]"));
}

TEST_CASE("json intake: duplicate keys are refused at every level, with the path and the byte", "[json]") {
  CHECK(refusal(R"({"a": 1, "a": 2})") == "t.json: duplicate key \"a\" in the top-level object at byte 9");
  const std::string cfg = R"({"inference": {"sampling": "deterministic", "sampling": "stochastic"}})";
  CHECK(refusal(cfg) == "t.json: duplicate key \"sampling\" in \"inference\" at byte " +
                            std::to_string(cfg.rfind("\"sampling\"")));
  const std::string spec = R"({"joints": [{"kp": 1}, {"kp": 1, "kd": 2, "kp": 3}]})";
  CHECK(refusal(spec) == "t.json: duplicate key \"kp\" in \"joints[1]\" at byte " + std::to_string(spec.rfind("\"kp\"")));
  // Keys are compared after unescaping: "\u0061" is "a".
  CHECK_THAT(refusal(R"({"a": 1, "\u0061": 2})"), Catch::Contains("duplicate key \"a\" in the top-level object at byte 9"));
  CHECK_THAT(refusal(R"({"q\"": 1, "q\"": 2})"), Catch::Contains("at byte 11"));
}

TEST_CASE("json intake: invalid JSON and the size limit", "[json]") {
  CHECK_THAT(refusal("{\"a\": "), Catch::StartsWith("t.json: not valid JSON"));
  CHECK_THAT(refusal("{} trailing"), Catch::Contains("not valid JSON"));
  CHECK_THAT(refusal(""), Catch::Contains("not valid JSON"));
  CHECK_THAT(refusal("[5E555]"), Catch::Contains("not valid JSON"));  // out of double range
  CHECK_THAT(refusal("[1, 2]", 5), Catch::Contains("t.json: JSON text of 6 bytes exceeds the limit of 5 bytes"));
  CHECK(refusal("[1, 2]", 6).empty());
  // A huge key is quoted clipped, not whole.
  const std::string key(100000, 'k');
  CHECK(refusal("{\"" + key + "\": 1, \"" + key + "\": 2}").size() < 400);
}

TEST_CASE("json intake: read_json_file reads a regular file and checks it", "[json]") {
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("hdc_json_intake_" + std::to_string(::getpid()) + ".json")).string();
  {
    std::ofstream f(path);
    f << R"({"a": [1, 2], "b": "c"})";
  }
  CHECK(hdc::read_json_file(path, "test file") == R"({"a": [1, 2], "b": "c"})");
  {
    std::ofstream f(path);
    f << R"({"a": 1, "a": 1})";
  }
  CHECK_THROWS_WITH(hdc::read_json_file(path, "test file"), Catch::StartsWith(path + ": duplicate key \"a\""));
  std::remove(path.c_str());
  try {
    hdc::read_json_file(path, "test file");
    FAIL("read a missing file");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::IO);
  }
}
