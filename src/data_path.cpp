#include "hdc/data_path.h"

#include <dlfcn.h>

#include <cstdlib>
#include <filesystem>
#include <system_error>

#include "hdc/error.h"

// Set by cmake/install.cmake: GNUInstallDirs' bin → share/hdc and lib → share/hdc as relative
// paths, and the source tree.
#if !defined(HDC_DATA_FROM_BINDIR) || !defined(HDC_DATA_FROM_LIBDIR) || !defined(HDC_DATA_SOURCE_DIR)
#error "data_path.cpp needs HDC_DATA_FROM_BINDIR, HDC_DATA_FROM_LIBDIR and HDC_DATA_SOURCE_DIR"
#endif

namespace hdc {

namespace fs = std::filesystem;

namespace {

fs::path canonical_or_empty(const fs::path& p) {
  std::error_code ec;
  fs::path c = fs::canonical(p, ec);
  return ec ? fs::path() : c;
}

// The binary this code was linked into: the executable for the static library, libhdc.so for
// C API users (dladdr on a function of this file). Empty when unknown or not absolute.
fs::path this_binary() {
  Dl_info info{};
  if (!dladdr(reinterpret_cast<void*>(&this_binary), &info) || !info.dli_fname || info.dli_fname[0] != '/') return {};
  return canonical_or_empty(info.dli_fname);
}

}  // namespace

std::vector<DataDir> data_dirs() {
  std::vector<DataDir> dirs;
  if (const char* env = std::getenv(kDataDirEnv); env && *env) dirs.push_back({env, std::string("$") + kDataDirEnv});
  const fs::path exe = canonical_or_empty("/proc/self/exe");
  if (!exe.empty())
    dirs.push_back({(exe.parent_path() / HDC_DATA_FROM_BINDIR).lexically_normal().string(), "next to the executable"});
  const fs::path lib = this_binary();
  if (!lib.empty() && lib != exe)
    dirs.push_back({(lib.parent_path() / HDC_DATA_FROM_LIBDIR).lexically_normal().string(), "next to libhdc.so"});
  dirs.push_back({HDC_DATA_SOURCE_DIR, "source tree"});
  return dirs;
}

std::string data_path(const std::string& relative) {
  std::string looked;
  for (const DataDir& d : data_dirs()) {
    const fs::path p = fs::path(d.path) / relative;
    std::error_code ec;
    if (fs::is_regular_file(p, ec)) return p.string();
    looked += (looked.empty() ? "" : ", ") + d.path + " (" + d.what + ")";
  }
  throw Error(Status::IO, relative + ": not found in any data folder (looked in " + looked + "; set " + kDataDirEnv +
                              " to a folder holding it, e.g. <prefix>/share/hdc)");
}

}  // namespace hdc
