// Fuzz target: the motion CSV reader (19 joints, the H1 schema).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>

#include "hdc/error.h"
#include "hdc/motion.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
  try {
    const hdc::MotionClip clip = hdc::parse_motion_csv(in, "<fuzz>", 19);
    (void)clip;
  } catch (const hdc::Error&) {
  }
  return 0;
}
