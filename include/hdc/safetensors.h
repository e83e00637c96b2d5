// hdc/safetensors.h — reading (and writing) .safetensors files, treated as untrusted input.
//
// Layout: 8-byte little-endian header length n, an n-byte JSON object
//   {"NAME": {"dtype": "F32", "shape": [..], "data_offsets": [begin, end]}, ...,
//    "__metadata__": {"key": "value", ...}}
// then the data section (offsets are relative to it). The reader checks every rule of the
// format (header length bounds, JSON object, no duplicate keys, metadata str → str, exactly
// dtype/shape/data_offsets per entry, byte counts, offsets in bounds and tiling the data
// section) and converts F16/BF16 to float32. The header goes through the JSON intake
// (hdc/json_intake.h: no duplicate keys at any level, nesting at most kMaxJsonDepth) and holds at
// most kMaxSafetensorsTensors tensors; its parse is O(n log n) in the number of entries. Errors are hdc::Error(Format or IO) whose
// message names the file and the tensor or field. The file is read fully, then closed.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "hdc/error.h"

namespace hdc {

enum class DType { F32, F16, BF16, I8 };
const char* dtype_name(DType t) noexcept;

struct Tensor {
  std::vector<int64_t> shape;
  std::vector<float> data;    // converted to float32, row-major (I8: the integers themselves)
  DType stored = DType::F32;  // dtype in the file
  int64_t numel() const noexcept { return static_cast<int64_t>(data.size()); }
};

struct SafetensorsFile {
  std::map<std::string, Tensor> tensors;
  std::map<std::string, std::string> metadata;
};

// Header length limit (bytes).
constexpr uint64_t kMaxSafetensorsHeader = 100ull * 1000 * 1000;
// Tensor count limit: an hdc model has about a hundred tensors, the largest public checkpoints a
// few thousand per file. The header parse refuses more while it reads, so its cost is bounded.
constexpr size_t kMaxSafetensorsTensors = 65536;

// Reads and validates a whole file. `source` names it in messages (normally the path).
SafetensorsFile read_safetensors(const std::string& path);
SafetensorsFile parse_safetensors(const uint8_t* bytes, size_t size, const std::string& source);

// Writes float32 tensors (sorted by name, contiguous) with string metadata. For tests/tools.
void write_safetensors(const std::string& path, const std::map<std::string, Tensor>& tensors,
                       const std::map<std::string, std::string>& metadata);
// The same file as bytes, optionally storing every tensor as `dtype` (F16/BF16 round to nearest even);
// tensors whose `stored` is I8 are written as I8 whatever `dtype` says (each value must be an integer in
// [-128, 127], else Error(Format) naming the tensor), so quantized models round-trip.
std::vector<uint8_t> serialize_safetensors(const std::map<std::string, Tensor>& tensors,
                                           const std::map<std::string, std::string>& metadata,
                                           DType dtype = DType::F32);

// IEEE binary16 / bfloat16 bit patterns ↔ float.
float f16_to_float(uint16_t h) noexcept;
float bf16_to_float(uint16_t h) noexcept;
uint16_t float_to_f16(float f) noexcept;
uint16_t float_to_bf16(float f) noexcept;

// Shape as "[a, b]" for messages.
std::string shape_str(const std::vector<int64_t>& shape);

}  // namespace hdc
