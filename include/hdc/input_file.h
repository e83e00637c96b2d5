// hdc/input_file.h — the one way libhdc reads an input file: a regular file (not a FIFO, device,
// socket or directory), at most a stated number of bytes, read whole. Every loader (weights,
// robot spec, URDF, motion CSV) and the tools' manifests go through it, so a FIFO never blocks,
// /dev/zero is refused before a byte is read and a directory is an I/O error, not a format error.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>

namespace hdc {

// Read limits per kind of file (docs/reliability.md "Limits").
constexpr std::uint64_t kMaxWeightsFileBytes = 8ull << 30;  // .safetensors
constexpr std::uint64_t kMaxMotionFileBytes = 1ull << 30;   // motion CSV
constexpr std::uint64_t kMaxUrdfFileBytes = 64ull << 20;    // URDF
constexpr std::uint64_t kMaxJsonFileBytes = 64ull << 20;    // robot spec, manifests and other JSON
constexpr std::uint64_t kMaxSceneFileBytes = 64ull << 20;   // MuJoCo scene (MJCF), checked before MuJoCo reads it
constexpr std::uint64_t kMaxNpyFileBytes = 64ull << 30;     // a dataset shard's .npy (only its header is read)

// The whole content of `path`. `what` names the file's role in messages ("robot spec", ...).
// Throws hdc::Error(IO) naming the path when it cannot be opened (with the system's reason),
// is not a regular file (saying what it is), is larger than max_bytes (with both sizes), or a
// read fails. Opens with O_NONBLOCK so that a FIFO is refused, not waited on.
std::string read_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes);

// The same checks without reading: for a file another library opens itself (MuJoCo's scene).
// Returns the file's size.
std::uint64_t check_input_file(const std::string& path, const std::string& what, std::uint64_t max_bytes);

// The first (at most) head_bytes of `path`, after the same checks (a regular file of at most
// max_bytes): for a large file of which only a header is read (a .npy).
std::string read_input_file_head(const std::string& path, const std::string& what, std::uint64_t max_bytes,
                                 std::uint64_t head_bytes);

}  // namespace hdc
