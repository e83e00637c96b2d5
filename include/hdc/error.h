// hdc/error.h — status codes and the exception the C++ API throws on bad input.
//
// The C++ layer reports construction/loading failures with hdc::Error; the C API
// (capi/) catches them and returns the status. Hot paths (Controller::step,
// ActionBuffer::tick) never throw: they return a Status.
#pragma once

#include <stdexcept>
#include <string>

namespace hdc {

// Mirrors hdc_status in capi/hdc.h (same values).
enum class Status : int {
  Ok = 0,
  InvalidArgument,
  IO,
  Format,
  Shape,
  NonFinite,
  State,
  Internal,
};

inline const char* status_name(Status s) noexcept {
  switch (s) {
    case Status::Ok: return "ok";
    case Status::InvalidArgument: return "invalid argument";
    case Status::IO: return "i/o error";
    case Status::Format: return "format error";
    case Status::Shape: return "shape mismatch";
    case Status::NonFinite: return "non-finite value";
    case Status::State: return "invalid state";
    case Status::Internal: return "internal error";
  }
  return "unknown status";
}

class Error : public std::runtime_error {
 public:
  Error(Status status, const std::string& message) : std::runtime_error(message), status_(status) {}
  Status status() const noexcept { return status_; }

 private:
  Status status_;
};

}  // namespace hdc
