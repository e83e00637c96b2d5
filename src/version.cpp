// Version of the C++ library (the C API reports the same string).
#include "hdc/version.h"

namespace hdc {
const char* version() noexcept { return HDC_VERSION_STRING; }
}  // namespace hdc
