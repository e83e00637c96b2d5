// hdc::data_path: $HDC_DATA_DIR first, the source tree last, every place named when none has it.
#include <catch2/catch.hpp>

#include <cstdlib>
#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "hdc/data_path.h"
#include "hdc/error.h"

namespace fs = std::filesystem;

namespace {
// Sets $HDC_DATA_DIR for one test and restores it.
struct EnvDataDir {
  explicit EnvDataDir(const char* value) {
    if (const char* old = std::getenv(hdc::kDataDirEnv)) saved = old, had = true;
    if (value) setenv(hdc::kDataDirEnv, value, 1);
    else unsetenv(hdc::kDataDirEnv);
  }
  ~EnvDataDir() {
    if (had) setenv(hdc::kDataDirEnv, saved.c_str(), 1);
    else unsetenv(hdc::kDataDirEnv);
  }
  std::string saved;
  bool had = false;
};
}  // namespace

TEST_CASE("data_path: the source tree's robot without $HDC_DATA_DIR") {
  EnvDataDir env(nullptr);
  CHECK(fs::equivalent(hdc::data_path("robots/h1/h1.json"), fs::path(HDC_SOURCE_DIR) / "robots/h1/h1.json"));
  const auto dirs = hdc::data_dirs();
  REQUIRE(dirs.size() >= 2);
  CHECK(dirs.front().what == "next to the executable");
  CHECK(dirs.back().path == HDC_SOURCE_DIR);
}

TEST_CASE("data_path: $HDC_DATA_DIR goes first, a folder without the file is passed over") {
  const fs::path dir = fs::temp_directory_path() / ("hdc_data_path_" + std::to_string(::getpid()));
  fs::create_directories(dir / "robots/h1");
  std::ofstream(dir / "robots/h1/h1.json") << "{}";
  {
    EnvDataDir env(dir.c_str());
    CHECK(hdc::data_path("robots/h1/h1.json") == (dir / "robots/h1/h1.json").string());
    CHECK(fs::equivalent(hdc::data_path("robots/h1/h1.xml"), fs::path(HDC_SOURCE_DIR) / "robots/h1/h1.xml"));
    CHECK(hdc::data_dirs().front().what == "$HDC_DATA_DIR");
  }
  fs::remove_all(dir);
}

TEST_CASE("data_path: nothing found names every place looked") {
  EnvDataDir env("/nonexistent/hdc-data");
  try {
    (void)hdc::data_path("weights/no-such-model.safetensors");
    FAIL("no error");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::IO);
    const std::string m = e.what();
    CHECK(m.find("weights/no-such-model.safetensors") == 0);
    for (const hdc::DataDir& d : hdc::data_dirs()) CHECK(m.find(d.path + " (" + d.what + ")") != std::string::npos);
    CHECK(m.find("/nonexistent/hdc-data ($HDC_DATA_DIR)") != std::string::npos);
  }
}
