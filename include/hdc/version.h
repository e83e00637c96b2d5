// hdc/version.h — library version.
#pragma once

#define HDC_VERSION_STRING "0.1.0"

namespace hdc {
const char* version() noexcept;
}  // namespace hdc
