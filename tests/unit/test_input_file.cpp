// Input files (hdc/input_file.h): only regular files, read whole up to a limit; special files are
// refused before a byte is read (a FIFO must not block the loader), through every loader.
#include <catch2/catch.hpp>

#include <cstdint>
#include <cstdio>
#include <functional>
#include <filesystem>
#include <fstream>
#include <string>

#include <sys/stat.h>
#include <unistd.h>

#include "hdc/error.h"
#include "hdc/input_file.h"
#include "hdc/kinematics.h"
#include "hdc/motion.h"
#include "hdc/robot.h"
#include "hdc/safetensors.h"

namespace fs = std::filesystem;

namespace {

// A fresh folder under the temp dir, removed at the end of the test.
struct TempDir {
  fs::path path;
  TempDir() {
    path = fs::temp_directory_path() / ("hdc_input_file_" + std::to_string(::getpid()) + "_" +
                                        std::to_string(reinterpret_cast<std::uintptr_t>(this)));
    fs::create_directories(path);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
};

hdc::Status status_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const hdc::Error& e) {
    return e.status();
  }
  return hdc::Status::Ok;
}

}  // namespace

TEST_CASE("input file: a regular file is read whole, within its limit", "[input_file]") {
  TempDir d;
  const std::string p = (d.path / "a.txt").string();
  std::ofstream(p) << "hello\n";
  CHECK(hdc::read_input_file(p, "test file", 6) == "hello\n");
  CHECK_THROWS_WITH(hdc::read_input_file(p, "test file", 5),
                    Catch::Contains(p) && Catch::Contains("6 bytes, more than the limit of 5"));
  std::ofstream(d.path / "empty.txt");
  CHECK(hdc::read_input_file((d.path / "empty.txt").string(), "test file", 0).empty());
}

TEST_CASE("input file: missing, directory, FIFO, device and NUL paths are I/O errors", "[input_file]") {
  TempDir d;
  const std::string missing = (d.path / "missing.json").string();
  CHECK_THROWS_WITH(hdc::read_input_file(missing, "robot spec", 100),
                    Catch::Contains(missing) && Catch::Contains("cannot open robot spec"));
  CHECK(status_of([&] { hdc::read_input_file(missing, "x", 100); }) == hdc::Status::IO);

  CHECK_THROWS_WITH(hdc::read_input_file(d.path.string(), "motion file", 100), Catch::Contains("is a directory"));
  CHECK(status_of([&] { hdc::read_input_file(d.path.string(), "x", 100); }) == hdc::Status::IO);

  const std::string fifo = (d.path / "pipe.csv").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Nobody writes to the FIFO: a blocking open or read would hang the test here.
  CHECK_THROWS_WITH(hdc::read_input_file(fifo, "motion file", 100), Catch::Contains("is a FIFO"));

  CHECK_THROWS_WITH(hdc::read_input_file("/dev/zero", "weights file", hdc::kMaxWeightsFileBytes),
                    Catch::Contains("/dev/zero") && Catch::Contains("a character device"));
  CHECK_THROWS_WITH(hdc::read_input_file(std::string("a\0b", 3), "URDF", 100), Catch::Contains("NUL"));
}

TEST_CASE("input file: every loader refuses a FIFO and a directory with an I/O error", "[input_file]") {
  TempDir d;
  const std::string fifo = (d.path / "pipe").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  for (const std::string& p : {fifo, d.path.string()}) {
    CHECK(status_of([&] { hdc::RobotSpec::load(p); }) == hdc::Status::IO);
    CHECK(status_of([&] { hdc::read_motion_csv(p, 19, 30.0); }) == hdc::Status::IO);
    CHECK(status_of([&] { hdc::read_safetensors(p); }) == hdc::Status::IO);
  }
  // A spec whose URDF is a FIFO: the URDF read is refused too.
  const std::string spec_text = hdc::read_input_file(std::string(HDC_SOURCE_DIR) + "/robots/h1/h1.json", "robot spec",
                                                     hdc::kMaxJsonFileBytes);
  hdc::RobotSpec spec = hdc::RobotSpec::parse(spec_text, "h1.json", std::string(HDC_SOURCE_DIR) + "/robots/h1");
  spec.urdf_path = fifo;
  CHECK_THROWS_WITH(hdc::RobotModel(spec), Catch::Contains("is a FIFO"));
}
