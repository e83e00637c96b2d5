// Every file of the malformed-input corpus (tests/fuzz/corpus, written by make_corpus.py)
// is rejected with its own status and message, and the valid ones load.
#include <catch2/catch.hpp>

#include <fstream>
#include <sstream>
#include <string>

#include "hdc/error.h"
#include "hdc/json_intake.h"
#include "hdc/kinematics.h"
#include "hdc/model.h"
#include "hdc/model_config.h"
#include "hdc/motion.h"
#include "hdc/robot.h"

namespace {

const std::string kCorpus = HDC_SOURCE_DIR "/tests/fuzz/corpus";

std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

void load(const std::string& kind, const std::string& path) {
  if (kind == "safetensors") {
    (void)hdc::Model::load(path);
  } else if (kind == "hdc_config") {
    (void)hdc::parse_hdc_config(slurp(path));
  } else if (kind == "robot_spec") {
    hdc::RobotModel model(hdc::RobotSpec::parse(slurp(path), path, HDC_SOURCE_DIR "/robots/h1"));
  } else if (kind == "urdf") {
    hdc::RobotSpec spec = hdc::RobotSpec::load(HDC_SOURCE_DIR "/robots/h1/h1.json");
    spec.urdf_path = path;
    hdc::RobotModel model(std::move(spec));
  } else if (kind == "json_intake") {
    hdc::check_json(slurp(path), path);
  } else if (kind == "motion_csv") {
    (void)hdc::read_motion_csv(path, 19);
  } else {
    FAIL("unknown corpus kind " << kind);
  }
}

const char* status_word(hdc::Status s) {
  switch (s) {
    case hdc::Status::Ok: return "ok";
    case hdc::Status::Format: return "format";
    case hdc::Status::Shape: return "shape";
    case hdc::Status::NonFinite: return "nonfinite";
    case hdc::Status::IO: return "io";
    case hdc::Status::InvalidArgument: return "invalid";
    default: return "other";
  }
}

}  // namespace

TEST_CASE("each malformed input gives its specific error", "[reliability][corpus]") {
  std::ifstream table(kCorpus + "/expected.tsv");
  REQUIRE(table.good());
  std::string line;
  int rows = 0, rejected = 0, valid = 0;
  while (std::getline(table, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream in(line);
    std::string kind, file, status, fragment;
    std::getline(in, kind, '\t');
    std::getline(in, file, '\t');
    std::getline(in, status, '\t');
    std::getline(in, fragment);
    const std::string path = kCorpus + "/" + kind + "/" + file;
    INFO(kind << "/" << file);
    ++rows;
    if (status == "ok") ++valid;
    try {
      load(kind, path);
      CHECK(status == "ok");
    } catch (const hdc::Error& e) {
      INFO("message: " << e.what());
      CHECK(status == status_word(e.status()));
      CHECK_THAT(e.what(), Catch::Contains(fragment));
      if (kind != "hdc_config") CHECK_THAT(e.what(), Catch::Contains(file));  // names the file
      ++rejected;
    }
  }
  CHECK(rows >= 60);
  CHECK(rejected == rows - valid);  // each row's own outcome is checked above; this counts them
}
