// hdc/data_path.h — where the data libhdc ships (robots/, weights/) is found, so that tools,
// examples and programs on the installed library run from any working directory.
#pragma once

#include <string>
#include <vector>

namespace hdc {

// The environment variable that names a data folder (a copy of <prefix>/share/hdc).
inline constexpr const char* kDataDirEnv = "HDC_DATA_DIR";

// A place data_path() looks, in order, and what it is (for messages).
struct DataDir {
  std::string path;
  std::string what;  // "$HDC_DATA_DIR", "next to the executable", "next to libhdc.so", "source tree"
};
// The folders looked in, in order: $HDC_DATA_DIR (when set), the installed share/hdc relative to
// the running executable (<bin>/../share/hdc) and, for libhdc.so, relative to the library
// (<lib>/../share/hdc), then the source tree libhdc was built from. Relative, so that a moved
// install still finds its own data.
std::vector<DataDir> data_dirs();
// The path of `relative` (e.g. "robots/h1/h1.json", "weights/h1-full.safetensors") in the first
// of data_dirs() that has it. An explicit path from the command line goes before this: callers
// look up only what the user did not name. Throws hdc::Error(IO) naming every place looked.
std::string data_path(const std::string& relative);

}  // namespace hdc
