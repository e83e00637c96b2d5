// .safetensors reader/writer (see hdc/safetensors.h for the rules enforced).
#include "hdc/input_file.h"
#include "hdc/safetensors.h"
#include "json_dom.h"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>

namespace hdc {
namespace {

using nlohmann::json;

static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__, "the safetensors reader assumes a little-endian host");

struct Entry {
  std::string name;
  DType dtype;
  std::vector<int64_t> shape;
  uint64_t begin, end;
  size_t numel;
};

size_t dtype_size(DType t) { return t == DType::F32 ? 4 : t == DType::I8 ? 1 : 2; }

std::string entry_field(const std::string& name, const char* field) { return "tensor \"" + name + "\": " + field; }

}  // namespace

const char* dtype_name(DType t) noexcept {
  switch (t) {
    case DType::F32: return "F32";
    case DType::F16: return "F16";
    case DType::BF16: return "BF16";
    case DType::I8: return "I8";
  }
  return "?";
}

std::string shape_str(const std::vector<int64_t>& shape) {
  std::string s = "[";
  for (size_t i = 0; i < shape.size(); ++i) s += (i ? ", " : "") + std::to_string(shape[i]);
  return s + "]";
}

float f16_to_float(uint16_t h) noexcept {
  const uint32_t sign = static_cast<uint32_t>(h & 0x8000u) << 16;
  const uint32_t exp = (h >> 10) & 0x1fu, man = h & 0x3ffu;
  uint32_t bits;
  if (exp == 0) {
    if (man == 0) {
      bits = sign;
    } else {  // subnormal: normalize
      int e = -1;
      uint32_t m = man;
      do {
        ++e;
        m <<= 1;
      } while ((m & 0x400u) == 0);
      bits = sign | static_cast<uint32_t>(127 - 15 - e) << 23 | (m & 0x3ffu) << 13;
    }
  } else if (exp == 0x1f) {
    bits = sign | 0x7f800000u | man << 13;  // inf / nan
  } else {
    bits = sign | (exp + (127 - 15)) << 23 | man << 13;
  }
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

float bf16_to_float(uint16_t h) noexcept {
  const uint32_t bits = static_cast<uint32_t>(h) << 16;
  float f;
  std::memcpy(&f, &bits, 4);
  return f;
}

uint16_t float_to_bf16(float f) noexcept {
  uint32_t b;
  std::memcpy(&b, &f, 4);
  if ((b & 0x7fffffffu) > 0x7f800000u) return static_cast<uint16_t>((b >> 16) | 0x40);  // quiet nan
  b += 0x7fffu + ((b >> 16) & 1u);  // round to nearest even
  return static_cast<uint16_t>(b >> 16);
}

uint16_t float_to_f16(float f) noexcept {
  uint32_t b;
  std::memcpy(&b, &f, 4);
  const uint16_t sign = static_cast<uint16_t>((b >> 16) & 0x8000u);
  const uint32_t abs = b & 0x7fffffffu;
  if (abs > 0x7f800000u) return sign | 0x7e00u;                 // nan
  if (abs >= 0x477ff000u) return sign | 0x7c00u;                // overflow (incl. inf) → inf
  if (abs < 0x38800000u) {                                      // subnormal or zero in f16
    if (abs < 0x33000000u) return sign;                         // below half the smallest subnormal
    const uint32_t m = (abs & 0x7fffffu) | 0x800000u;
    const int shift = 126 - static_cast<int>(abs >> 23);        // 14..24
    uint32_t r = m >> shift;
    const uint32_t rem = m & ((1u << shift) - 1), half = 1u << (shift - 1);
    if (rem > half || (rem == half && (r & 1u))) ++r;
    return static_cast<uint16_t>(sign | r);
  }
  uint32_t r = ((abs >> 23) - 112) << 10 | ((abs >> 13) & 0x3ffu);
  const uint32_t rem = abs & 0x1fffu;
  if (rem > 0x1000u || (rem == 0x1000u && (r & 1u))) ++r;
  return static_cast<uint16_t>(sign | r);
}

SafetensorsFile parse_safetensors(const uint8_t* bytes, size_t size, const std::string& source) {
  auto fail = [&](const std::string& msg) -> void { throw Error(Status::Format, source + ": " + msg); };
  if (size < 8) fail("file is " + std::to_string(size) + " bytes, too short for the 8-byte header length");
  uint64_t n = 0;
  std::memcpy(&n, bytes, 8);
  if (n > kMaxSafetensorsHeader)
    fail("header length " + std::to_string(n) + " exceeds the limit of " + std::to_string(kMaxSafetensorsHeader) +
         " bytes");
  if (n > size - 8)  // size >= 8 here, so no wrap-around
    fail("header length " + std::to_string(n) + " exceeds the " + std::to_string(size - 8) +
         " bytes after the length field");
  if (n == 0 || bytes[8] != '{') fail("header does not start with '{'");

  // The intake refuses duplicate keys at every level, nesting deeper than kMaxJsonDepth and invalid
  // JSON; its byte offsets are offsets in the file (the header starts after the 8-byte length).
  const char* text = reinterpret_cast<const char*>(bytes + 8);
  const json header = parse_json(text, text + n, source + ": JSON header", kMaxSafetensorsHeader, 8,
                                 kMaxSafetensorsTensors + 1, "entries (tensors and __metadata__)");
  if (!header.is_object()) fail("header is not a JSON object");
  const size_t tensor_count = header.size() - (header.contains("__metadata__") ? 1 : 0);
  if (tensor_count > kMaxSafetensorsTensors)
    fail(std::to_string(tensor_count) + " tensors exceed the limit of " + std::to_string(kMaxSafetensorsTensors));

  SafetensorsFile out;
  const uint64_t data_size = size - 8 - n;
  const uint8_t* data = bytes + 8 + n;
  std::vector<Entry> entries;
  entries.reserve(tensor_count);
  for (auto it = header.begin(); it != header.end(); ++it) {
    const std::string& name = it.key();
    const json& v = it.value();
    if (name == "__metadata__") {
      if (!v.is_object()) fail("__metadata__ is not a JSON object");
      for (auto m = v.begin(); m != v.end(); ++m) {
        if (!m.value().is_string()) fail("__metadata__[\"" + m.key() + "\"] is not a string");
        out.metadata[m.key()] = m.value().get<std::string>();
      }
      continue;
    }
    if (!v.is_object()) fail(entry_field(name, "entry is not a JSON object"));
    for (auto f = v.begin(); f != v.end(); ++f)
      if (f.key() != "dtype" && f.key() != "shape" && f.key() != "data_offsets")
        fail(entry_field(name, "unknown field \"") + f.key() + "\"");
    for (const char* f : {"dtype", "shape", "data_offsets"})
      if (!v.contains(f)) fail(entry_field(name, "missing field \"") + f + "\"");
    Entry e;
    e.name = name;
    const json& dt = v.at("dtype");
    if (!dt.is_string()) fail(entry_field(name, "dtype is not a string"));
    const std::string d = dt.get<std::string>();
    if (d == "F32")
      e.dtype = DType::F32;
    else if (d == "F16")
      e.dtype = DType::F16;
    else if (d == "BF16")
      e.dtype = DType::BF16;
    else if (d == "I8")
      e.dtype = DType::I8;
    else
      fail(entry_field(name, "unsupported dtype \"") + d + "\" (F32, F16, BF16 and I8 are accepted)");
    const json& sh = v.at("shape");
    if (!sh.is_array()) fail(entry_field(name, "shape is not an array"));
    uint64_t numel = 1;
    for (const json& s : sh) {
      if (!s.is_number_unsigned()) fail(entry_field(name, "shape entry ") + s.dump() + " is not an unsigned integer");
      const uint64_t x = s.get<uint64_t>();
      if (x > static_cast<uint64_t>(std::numeric_limits<int64_t>::max()) ||
          (x != 0 && numel > std::numeric_limits<uint64_t>::max() / x))
        fail(entry_field(name, "shape ") + sh.dump() + " overflows the element count");
      numel *= x;
      e.shape.push_back(static_cast<int64_t>(x));
    }
    const json& off = v.at("data_offsets");
    if (!off.is_array() || off.size() != 2 || !off[0].is_number_unsigned() || !off[1].is_number_unsigned())
      fail(entry_field(name, "data_offsets must be two unsigned integers, got ") + off.dump());
    e.begin = off[0].get<uint64_t>();
    e.end = off[1].get<uint64_t>();
    if (e.begin > e.end) fail(entry_field(name, "data_offsets ") + off.dump() + " end before they begin");
    if (e.end > data_size)
      fail(entry_field(name, "data_offsets ") + off.dump() + " exceed the data section of " +
           std::to_string(data_size) + " bytes");
    const uint64_t elsize = dtype_size(e.dtype);
    if (numel > std::numeric_limits<uint64_t>::max() / elsize || numel * elsize != e.end - e.begin)
      fail(entry_field(name, "shape ") + sh.dump() + " of " + d + " needs " +
           (numel > std::numeric_limits<uint64_t>::max() / elsize ? std::string("too many")
                                                                   : std::to_string(numel * elsize)) +
           " bytes but data_offsets " + off.dump() + " span " + std::to_string(e.end - e.begin));
    e.numel = static_cast<size_t>(numel);
    entries.push_back(std::move(e));
  }

  // The tensors must tile the data section: sorted by offset, no gaps, no overlaps.
  std::sort(entries.begin(), entries.end(),
            [](const Entry& a, const Entry& b) { return a.begin != b.begin ? a.begin < b.begin : a.end < b.end; });
  uint64_t pos = 0;
  const Entry* prev = nullptr;
  for (const Entry& e : entries) {
    if (e.begin < pos)
      fail("tensor \"" + e.name + "\" [" + std::to_string(e.begin) + ", " + std::to_string(e.end) +
           ") overlaps tensor \"" + prev->name + "\" [" + std::to_string(prev->begin) + ", " +
           std::to_string(prev->end) + ")");
    if (e.begin > pos)
      fail("gap of " + std::to_string(e.begin - pos) + " bytes in the data section before tensor \"" + e.name +
           "\" (previous data ends at " + std::to_string(pos) + ")");
    pos = e.end;
    prev = &e;
  }
  if (pos != data_size)
    fail("data section has " + std::to_string(data_size - pos) + " bytes after the last tensor (" +
         std::to_string(data_size) + " bytes, tensors cover " + std::to_string(pos) + ")");

  for (Entry& e : entries) {
    Tensor t;
    t.shape = std::move(e.shape);
    t.stored = e.dtype;
    t.data.resize(e.numel);
    const uint8_t* src = data + e.begin;
    if (e.dtype == DType::F32) {
      if (e.numel) std::memcpy(t.data.data(), src, e.numel * 4);
    } else if (e.dtype == DType::I8) {
      for (size_t i = 0; i < e.numel; ++i) t.data[i] = static_cast<float>(static_cast<int8_t>(src[i]));
    } else {
      for (size_t i = 0; i < e.numel; ++i) {
        uint16_t h;
        std::memcpy(&h, src + 2 * i, 2);
        t.data[i] = e.dtype == DType::F16 ? f16_to_float(h) : bf16_to_float(h);
      }
    }
    out.tensors.emplace(std::move(e.name), std::move(t));
  }
  return out;
}

SafetensorsFile read_safetensors(const std::string& path) {
  const std::string bytes = read_input_file(path, "weights file", kMaxWeightsFileBytes);
  return parse_safetensors(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), path);
}

std::vector<uint8_t> serialize_safetensors(const std::map<std::string, Tensor>& tensors,
                                           const std::map<std::string, std::string>& metadata, DType dtype) {
  json header = json::object();
  if (!metadata.empty()) header["__metadata__"] = metadata;
  uint64_t offset = 0;
  auto dtype_of = [dtype](const Tensor& t) { return t.stored == DType::I8 ? DType::I8 : dtype; };
  for (const auto& [name, t] : tensors) {
    int64_t numel = 1;
    for (int64_t s : t.shape) numel *= s;
    if (numel != t.numel())
      throw Error(Status::Shape, "tensor \"" + name + "\": shape " + shape_str(t.shape) + " does not hold " +
                                     std::to_string(t.numel()) + " values");
    const DType dt = dtype_of(t);
    if (dt == DType::I8)
      for (float v : t.data)
        if (!(v >= -128.0f && v <= 127.0f && v == std::nearbyint(v)))
          throw Error(Status::Format, "tensor \"" + name + "\": I8 value " + std::to_string(v) +
                                          " is not an integer in [-128, 127]");
    const uint64_t bytes = static_cast<uint64_t>(numel) * dtype_size(dt);
    header[name] = {{"dtype", dtype_name(dt)}, {"shape", t.shape}, {"data_offsets", {offset, offset + bytes}}};
    offset += bytes;
  }
  std::string h = header.dump();
  h.append((8 - h.size() % 8) % 8, ' ');  // the data section starts 8-byte aligned
  std::vector<uint8_t> out(8 + h.size() + offset);
  const uint64_t n = h.size();
  std::memcpy(out.data(), &n, 8);
  std::memcpy(out.data() + 8, h.data(), h.size());
  uint8_t* p = out.data() + 8 + h.size();
  for (const auto& kv : tensors) {
    const Tensor& t = kv.second;
    const DType dt = dtype_of(t);
    for (float v : t.data) {
      if (dt == DType::F32) {
        std::memcpy(p, &v, 4);
      } else if (dt == DType::I8) {
        *p = static_cast<uint8_t>(static_cast<int8_t>(v));
      } else {
        const uint16_t b = dt == DType::F16 ? float_to_f16(v) : float_to_bf16(v);
        std::memcpy(p, &b, 2);
      }
      p += dtype_size(dt);
    }
  }
  return out;
}

void write_safetensors(const std::string& path, const std::map<std::string, Tensor>& tensors,
                       const std::map<std::string, std::string>& metadata) {
  const std::vector<uint8_t> bytes = serialize_safetensors(tensors, metadata);
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  if (!f) throw Error(Status::IO, path + ": cannot create: " + std::strerror(errno));
  f.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!f) throw Error(Status::IO, path + ": write failed");
}

}  // namespace hdc
