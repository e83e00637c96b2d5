// The safetensors reader treats files as untrusted: every format rule has its own message.
#include <catch2/catch.hpp>

#include <cmath>
#include <cstring>
#include <limits>
#include <string>
#include <vector>

#include "hdc/safetensors.h"

namespace {

std::vector<uint8_t> file_with(uint64_t header_len, const std::string& header, size_t data_bytes = 0) {
  std::vector<uint8_t> b(8 + header.size() + data_bytes, 0);
  std::memcpy(b.data(), &header_len, 8);
  std::memcpy(b.data() + 8, header.data(), header.size());
  return b;
}
std::vector<uint8_t> file_with(const std::string& header, size_t data_bytes = 0) {
  return file_with(header.size(), header, data_bytes);
}

// Expects a Format error whose message contains every fragment.
void rejects(const std::vector<uint8_t>& b, std::initializer_list<const char*> fragments) {
  try {
    hdc::parse_safetensors(b.data(), b.size(), "bad.safetensors");
    FAIL("accepted a malformed file");
  } catch (const hdc::Error& e) {
    const std::string msg = e.what();
    INFO(msg);
    CHECK(e.status() == hdc::Status::Format);
    CHECK(msg.find("bad.safetensors") != std::string::npos);
    for (const char* f : fragments) CHECK(msg.find(f) != std::string::npos);
  }
}

const std::string kA = R"("a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]})";

}  // namespace

TEST_CASE("safetensors: a valid file round-trips (F32, scalar and empty tensors, metadata)", "[safetensors]") {
  std::map<std::string, hdc::Tensor> t;
  t["w"] = {{2, 3}, {1, 2, 3, 4, 5, 6.5f}, hdc::DType::F32};
  t["s"] = {{}, {-7.25f}, hdc::DType::F32};
  t["e"] = {{0, 4}, {}, hdc::DType::F32};
  const auto bytes = hdc::serialize_safetensors(t, {{"k", "v"}});
  const auto f = hdc::parse_safetensors(bytes.data(), bytes.size(), "x");
  REQUIRE(f.tensors.size() == 3);
  CHECK(f.tensors.at("w").shape == std::vector<int64_t>{2, 3});
  CHECK(f.tensors.at("w").data == t["w"].data);
  CHECK(f.tensors.at("s").data == std::vector<float>{-7.25f});
  CHECK(f.tensors.at("e").numel() == 0);
  CHECK(f.metadata.at("k") == "v");
}

TEST_CASE("safetensors: header length rules", "[safetensors]") {
  rejects(std::vector<uint8_t>(5, 0), {"too short"});
  rejects(file_with(200ull * 1000 * 1000, "{}"), {"exceeds the limit"});
  rejects(file_with(100, "{}"), {"header length 100", "exceeds the 2 bytes"});
  // n + 8 would wrap around to a small number; must still be caught.
  rejects(file_with(std::numeric_limits<uint64_t>::max() - 3, "{}"), {"exceeds"});
  rejects(file_with(0, ""), {"does not start with '{'"});
  rejects(file_with(" {}"), {"does not start with '{'"});
  rejects(file_with("[1,2]"), {"does not start with '{'"});
}

TEST_CASE("safetensors: JSON rules (valid object, no duplicate keys, metadata str -> str)", "[safetensors]") {
  rejects(file_with("{\"a\":"), {"not valid JSON"});
  rejects(file_with("{} trailing"), {"not valid JSON"});
  rejects(file_with("{" + kA + "," + kA + "}", 8), {"duplicate key \"a\""});
  rejects(file_with(R"({"__metadata__":{"k":"1","k":"2"}})"), {"duplicate key \"k\""});
  rejects(file_with(R"({"__metadata__":{"k":1}})"), {"__metadata__[\"k\"] is not a string"});
  rejects(file_with(R"({"__metadata__":"x"})"), {"__metadata__ is not a JSON object"});
  // Padding with spaces after the object is allowed (the format's own alignment padding).
  const auto ok = file_with(std::string("{}") + "      ");
  CHECK_NOTHROW(hdc::parse_safetensors(ok.data(), ok.size(), "ok"));
}

TEST_CASE("safetensors: entry fields", "[safetensors]") {
  rejects(file_with(R"({"t":[1]})"), {"tensor \"t\"", "not a JSON object"});
  rejects(file_with(R"({"t":{"shape":[2],"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "missing field \"dtype\""});
  rejects(file_with(R"({"t":{"dtype":"F32","data_offsets":[0,8]}})", 8), {"tensor \"t\"", "missing field \"shape\""});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2]}})", 8), {"tensor \"t\"", "missing field \"data_offsets\""});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[0,8],"x":1}})", 8),
          {"tensor \"t\"", "unknown field \"x\""});
  rejects(file_with(R"({"t":{"dtype":3,"shape":[2],"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "dtype is not a string"});
  rejects(file_with(R"({"t":{"dtype":"F64","shape":[1],"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "unsupported dtype \"F64\""});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":2,"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "shape is not an array"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "not an unsigned integer"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2.0],"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "not an unsigned integer"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[0]}})", 8), {"tensor \"t\"", "two unsigned integers"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[-1,8]}})", 8), {"tensor \"t\"", "two unsigned integers"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[0,"8"]}})", 8), {"tensor \"t\"", "two unsigned integers"});
}

TEST_CASE("safetensors: byte counts and offsets", "[safetensors]") {
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "needs 12 bytes", "span 8"});
  rejects(file_with(R"({"t":{"dtype":"F16","shape":[2],"data_offsets":[0,8]}})", 8), {"tensor \"t\"", "needs 4 bytes"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[4294967296,4294967296,4294967296],"data_offsets":[0,8]}})", 8),
          {"tensor \"t\"", "overflows"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[4611686018427387904],"data_offsets":[0,8]}})", 8),
          {"tensor \"t\"", "too many"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[8,0]}})", 8), {"tensor \"t\"", "end before they begin"});
  rejects(file_with(R"({"t":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})", 8), {"tensor \"t\"", "exceed the data section of 8"});
  // Two tensors: overlap, gap, trailing bytes, and a valid out-of-name-order layout.
  rejects(file_with(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},"b":{"dtype":"F32","shape":[2],"data_offsets":[4,12]}})", 12),
          {"tensor \"b\"", "overlaps tensor \"a\""});
  rejects(file_with(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[0,4]},"b":{"dtype":"F32","shape":[1],"data_offsets":[8,12]}})", 12),
          {"gap of 4 bytes", "before tensor \"b\""});
  rejects(file_with(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})", 8), {"gap of 4 bytes", "tensor \"a\""});
  rejects(file_with("{" + kA + "}", 12), {"4 bytes after the last tensor"});
  const auto ok = file_with(R"({"a":{"dtype":"F32","shape":[1],"data_offsets":[4,8]},"b":{"dtype":"F32","shape":[1],"data_offsets":[0,4]}})", 8);
  CHECK_NOTHROW(hdc::parse_safetensors(ok.data(), ok.size(), "ok"));
}

TEST_CASE("safetensors: F16 and BF16 convert to float32", "[safetensors]") {
  CHECK(hdc::f16_to_float(0x3c00) == 1.0f);
  CHECK(hdc::f16_to_float(0xc000) == -2.0f);
  CHECK(hdc::f16_to_float(0x7bff) == 65504.0f);
  CHECK(hdc::f16_to_float(0x0001) == std::ldexp(1.0f, -24));  // smallest subnormal
  CHECK(hdc::f16_to_float(0x03ff) == std::ldexp(1023.0f, -24));  // largest subnormal
  CHECK(hdc::f16_to_float(0x8000) == 0.0f);
  CHECK(std::signbit(hdc::f16_to_float(0x8000)));
  CHECK(std::isinf(hdc::f16_to_float(0x7c00)));
  CHECK(std::isnan(hdc::f16_to_float(0x7e00)));
  CHECK(hdc::bf16_to_float(0x3f80) == 1.0f);
  CHECK(hdc::bf16_to_float(0xc0a0) == -5.0f);
  CHECK(hdc::float_to_bf16(1.0f + std::ldexp(1.0f, -8)) == 0x3f80);  // tie rounds to even
  CHECK(hdc::float_to_f16(1.0f + std::ldexp(1.0f, -11)) == 0x3c00);  // tie rounds to even
  CHECK(hdc::float_to_f16(1e6f) == 0x7c00);
  // Every finite half round-trips exactly through float.
  for (uint32_t h = 0; h < 0x10000; ++h) {
    if ((h & 0x7c00) == 0x7c00) continue;
    const float f = hdc::f16_to_float(static_cast<uint16_t>(h));
    if (hdc::float_to_f16(f) != h) FAIL("f16 0x" << std::hex << h << " does not round-trip");
  }
  // Files stored as F16 / BF16 load as float32.
  std::map<std::string, hdc::Tensor> t;
  t["x"] = {{3}, {0.5f, -1.25f, 3.0f}, hdc::DType::F32};
  for (hdc::DType dt : {hdc::DType::F16, hdc::DType::BF16}) {
    const auto b = hdc::serialize_safetensors(t, {}, dt);
    const auto f = hdc::parse_safetensors(b.data(), b.size(), "h");
    CHECK(f.tensors.at("x").stored == dt);
    CHECK(f.tensors.at("x").data == t["x"].data);  // exactly representable values
  }
}

TEST_CASE("safetensors: I8 tensors hold their integers and the writer keeps them I8", "[safetensors][int8]") {
  std::map<std::string, hdc::Tensor> t;
  t["q"] = {{2, 3}, {-128.0f, -1.0f, 0.0f, 1.0f, 64.0f, 127.0f}, hdc::DType::I8};
  t["q.scale"] = {{2}, {0.5f, 0.25f}, hdc::DType::F32};
  const auto b = hdc::serialize_safetensors(t, {}, hdc::DType::BF16);
  const auto f = hdc::parse_safetensors(b.data(), b.size(), "q");
  CHECK(f.tensors.at("q").stored == hdc::DType::I8);
  CHECK(f.tensors.at("q").data == t["q"].data);
  CHECK(f.tensors.at("q.scale").stored == hdc::DType::BF16);  // the others as asked
  const std::string hdr(b.begin() + 8, b.end());
  CHECK(hdr.find("\"dtype\":\"I8\",\"shape\":[2,3]") != std::string::npos);
  // Six bytes for six values; a size that is not the element count is refused.
  rejects(file_with(R"({"q":{"dtype":"I8","shape":[5],"data_offsets":[0,6]}})", 6), {"tensor \"q\"", "needs 5 bytes"});
  auto raw = file_with(R"({"q":{"dtype":"I8","shape":[2],"data_offsets":[0,2]}})", 2);
  raw[raw.size() - 2] = 0xFF;  // two's complement: -1, -128
  raw[raw.size() - 1] = 0x80;
  CHECK(hdc::parse_safetensors(raw.data(), raw.size(), "raw").tensors.at("q").data == std::vector<float>{-1.0f, -128.0f});
  for (float bad : {128.0f, -129.0f, 0.5f, NAN}) {
    INFO(bad);
    t["q"].data[2] = bad;
    CHECK_THROWS_WITH(hdc::serialize_safetensors(t, {}), Catch::Contains("tensor \"q\": I8 value"));
  }
}

TEST_CASE("safetensors: read_safetensors reports I/O errors with the path", "[safetensors]") {
  try {
    hdc::read_safetensors("/nonexistent/dir/model.safetensors");
    FAIL("no error");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::IO);
    CHECK(std::string(e.what()).find("/nonexistent/dir/model.safetensors") != std::string::npos);
  }
  try {  // a directory opens but cannot be read as a file
    hdc::read_safetensors("/");
    FAIL("no error");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::IO);
    CHECK(std::string(e.what()).find("not a regular file") != std::string::npos);
  }
}

namespace {

// A header of `count` zero-size F32 tensors "t0", "t1", ... (all at offset 0, no data section).
std::string zero_size_entries(size_t count, bool metadata) {
  std::string h = metadata ? "{\"__metadata__\":{\"k\":\"v\"}" : "{";
  for (size_t i = 0; i < count; ++i)
    h += ((i || metadata) ? ",\"t" : "\"t") + std::to_string(i) + "\":{\"dtype\":\"F32\",\"shape\":[0],\"data_offsets\":[0,0]}";
  return h + "}";
}

}  // namespace

TEST_CASE("safetensors: nesting deeper than the JSON intake's limit is refused without a crash", "[safetensors][json]") {
  // 200 KB of '[' where a shape goes: the dump of it in an error message overflowed the stack.
  const std::string prefix = "{\"a\":{\"dtype\":\"F32\",\"shape\":";
  // The 65th '[' (the shape is level 3), as an offset in the file (the header starts at byte 8).
  const std::string want = "JSON header: nesting deeper than 64 levels (the limit) at byte " +
                           std::to_string(8 + prefix.size() + 62) + " in \"a.shape[0][0]";
  rejects(file_with(prefix + std::string(200000, '[') + "]}}"), {want.c_str()});
  rejects(file_with("{\"a\":" + std::string(200000, '[') + std::string(200000, ']') + "}"),
          {"nesting deeper than 64 levels"});
  std::string objects = "{";
  for (int i = 0; i < 40000; ++i) objects += "\"a\":{";
  rejects(file_with(objects), {"nesting deeper than 64 levels"});
}

TEST_CASE("safetensors: duplicate keys inside an entry are refused with the tensor and byte", "[safetensors][json]") {
  const std::string h = R"({"a":{"dtype":"F32","shape":[2],"dtype":"F32","data_offsets":[0,8]}})";
  const std::string want = "duplicate key \"dtype\" in \"a\" at byte " + std::to_string(8 + h.rfind("\"dtype\""));
  rejects(file_with(h, 8), {want.c_str()});
}

TEST_CASE("safetensors: many entries parse in linear time, up to kMaxSafetensorsTensors", "[safetensors]") {
  REQUIRE(hdc::kMaxSafetensorsTensors == 65536);
  // 20k zero-size tensors took 2.7 s before (the parser callback rescanned the header per entry).
  const auto many = file_with(zero_size_entries(20000, true));
  const auto f = hdc::parse_safetensors(many.data(), many.size(), "many");
  CHECK(f.tensors.size() == 20000);
  CHECK(f.tensors.at("t19999").numel() == 0);
  CHECK(f.metadata.at("k") == "v");
  const auto at_limit = file_with(zero_size_entries(hdc::kMaxSafetensorsTensors, true));
  CHECK(hdc::parse_safetensors(at_limit.data(), at_limit.size(), "limit").tensors.size() == hdc::kMaxSafetensorsTensors);
  rejects(file_with(zero_size_entries(hdc::kMaxSafetensorsTensors + 1, false)),
          {"65537 tensors exceed the limit of 65536"});
  // 200k: refused while the header is read, once the limit is passed (not after building all of it).
  rejects(file_with(zero_size_entries(200000, true)),
          {"JSON header: more than 65537 entries (tensors and __metadata__) in the top-level object (the limit)"});
}
