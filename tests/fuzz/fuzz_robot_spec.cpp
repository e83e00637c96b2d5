// Fuzz target: the robot spec JSON parser (without resolving its URDF).
#include <cstddef>
#include <cstdint>
#include <string>

#include "hdc/error.h"
#include "hdc/robot.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  try {
    const hdc::RobotSpec s =
        hdc::RobotSpec::parse(std::string(reinterpret_cast<const char*>(data), size), "<fuzz>", "/nonexistent");
    (void)s;
  } catch (const hdc::Error&) {
  }
  return 0;
}
