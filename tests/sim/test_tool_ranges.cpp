// Issue 27, classes 6 and 7: every numeric flag of the tools has a range checked at parse time
// (exit 2, the range in a one-line message), and a motion with absurd finite values is refused
// at load (file, line, column, range) instead of "running" with 0 ticks.
#include <catch2/catch.hpp>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "run_tool.h"

using hdc_test::run_tool;
namespace fs = std::filesystem;

namespace {

const std::string kWave = HDC_SOURCE_DIR "/examples/motions/train_00002_wave.csv";
const std::string kMotions = HDC_SOURCE_DIR "/examples/motions";

struct Bad {
  std::string tool, args, needle;
};

void expect_usage_errors(const std::vector<Bad>& cases) {
  for (const Bad& b : cases) {
    const auto [rc, out] = run_tool(b.tool, b.args);
    INFO(b.tool << " " << b.args << "\n" << out);
    CHECK(rc == 2);
    CHECK_THAT(out, Catch::Contains(b.needle));
    CHECK(std::count(out.begin(), out.end(), '\n') == 1);  // one line
  }
}

}  // namespace

TEST_CASE("tool ranges: time flags out of range exit 2 with the range", "[sim][tools]") {
  const std::string tmp = (fs::temp_directory_path() / "hdc_tool_ranges").string();
  expect_usage_errors({
      {"hdc-soak", "--policy oracle --motion " + kWave + " --minutes 1e300", "--minutes needs a number in [0.001, 1440], got '1e300'"},
      {"hdc-soak", "--policy oracle --motion " + kWave + " --minutes 1e-300", "--minutes needs a number in [0.001, 1440]"},
      {"hdc-soak", "--policy oracle --motion " + kWave + " --minutes nan", "--minutes needs a number"},
      {"hdc-track", "--policy reference_pd --motion " + kWave + " --max-seconds 1e300", "--max-seconds needs a number in [0.1, 86400], got '1e300'"},
      {"hdc-track", "--policy reference_pd --motion " + kWave + " --max-seconds 1e-300", "--max-seconds needs a number in [0.1, 86400], got '1e-300'"},
      {"hdc-eval", "--policy reference_pd --motions " + kMotions + " --max-seconds 1e300", "--max-seconds needs a number in [0.1, 86400]"},
      {"hdc-eval", "--policy reference_pd --motions " + kMotions + " --max-seconds 0", "--max-seconds needs a number in [0.1, 86400]"},
      {"hdc-eval", "--policy reference_pd --motions " + kMotions + " --policy-latency-ms 1e9", "--policy-latency-ms needs a number in [0, 1000]"},
      {"hdc-eval", "--policy reference_pd --motions " + kMotions + " --env dr_noise --obs-noise-level 1e300", "--obs-noise-level needs a number in [0, 10]"},
      {"hdc-eval", "--policy reference_pd --motions " + kMotions + " --seed 18446744073709551616", "--seed needs an integer in [0, 18446744073709551615]"},
      {"hdc-track", "--policy reference_pd --motion " + kWave + " --seed -1", "--seed needs an integer in [0, 18446744073709551615]"},
      {"hdc-motions", "--out " + tmp + " --min-seconds 1e300", "--min-seconds needs a number in [1, 600]"},
      {"hdc-motions", "--out " + tmp + " --max-seconds 0.5", "--max-seconds needs a number in [1, 600]"},
      {"hdc-motions", "--out " + tmp + " --count 4294967297", "--count needs an integer in [1, 1000000]"},
      {"hdc-oracle-probe", "--seconds 1e300", "--seconds needs a number in [0.1, 3600]"},
      {"hdc-oracle-probe", "--latency-ms 1e9", "--latency-ms needs a number in [0, 1000]"},
      {"hdc-oracle-probe", "--mass-scale 0", "--mass-scale needs a number in [0.01, 100]"},
      {"hdc-oracle-probe", "--push -1e308", "--push needs a number in [0, 100]"},
  });
  CHECK_FALSE(fs::exists(tmp));  // refused before anything was written
}

TEST_CASE("tool ranges: hdc-collect's numbers and every --dr-range term have ranges", "[sim][tools]") {
  const std::string tmp = (fs::temp_directory_path() / "hdc_tool_ranges_collect").string();
  const std::string base = "--motions " + kMotions + " --out " + tmp + " --stage pretrain ";
  expect_usage_errors({
      // latency_ms=0:1e9 once ended in std::bad_alloc (a 1e6-step delay line).
      {"hdc-collect", base + "--dr-range latency_ms=0:1e9", "--dr-range 'latency_ms=0:1e9': latency [ms]: LO and HI must lie in [0, 1000]"},
      {"hdc-collect", base + "--dr-range friction=0:1e300", "friction scale: LO and HI must lie in [0, 10]"},
      {"hdc-collect", base + "--dr-range mass=0.5:1e6", "mass scale: LO and HI must lie in [1e-06, 100]"},
      {"hdc-collect", base + "--dr-range gain=-1:1", "kp/kd scale: LO and HI must lie in [0, 10]"},
      {"hdc-collect", base + "--dr-range com_offset=0:1e3", "COM offset [m]: LO and HI must lie in [0, 0.5]"},
      {"hdc-collect", base + "--max-seconds 1e-300", "--max-seconds needs 0 (the whole motion) or a number in [0.1, 86400]"},
      {"hdc-collect", base + "--max-seconds 1e300", "--max-seconds needs a number in [0, 86400]"},
      {"hdc-collect", base + "--action-noise 1e300", "--action-noise needs a number in [-1, 0.5]"},
      {"hdc-collect", base + "--action-noise-tau 1e300", "--action-noise-tau needs a number in [0, 60]"},
      {"hdc-collect", base + "--obs-noise-level 1e300", "--obs-noise-level needs a number in [-1, 10]"},
      {"hdc-collect", base + "--push-max-vel 1e300", "--push-max-vel needs a number in [0, 5]"},
      {"hdc-collect", base + "--fall-trim-s 1e300", "--fall-trim-s needs a number in [0, 60]"},
      {"hdc-collect", base + "--jobs 4294967297", "--jobs needs an integer in [1, 256]"},
      {"hdc-collect", base + "--repeats 4294967297", "--repeats needs an integer in [1, 10000]"},
  });
  CHECK_FALSE(fs::exists(tmp));
}

TEST_CASE("tool ranges: a motion with 1e308 at frame 0 or mid-motion is refused at load", "[sim][tools]") {
  const fs::path dir = fs::temp_directory_path() / "hdc_tool_ranges_motions";
  fs::remove_all(dir);
  fs::create_directories(dir);
  std::ifstream in(kWave);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  REQUIRE(lines.size() > 20);
  const auto write = [&](const std::string& name, size_t line, const std::string& first_value) {
    std::ofstream out(dir / name);
    for (size_t i = 0; i < lines.size(); ++i)
      out << (i == line ? first_value + lines[i].substr(lines[i].find(',')) : lines[i]) << "\n";
  };
  write("frame0.csv", 0, "1e308");
  write("mid.csv", 10, "-1e300");
  for (const auto& [tool, args, needle] : std::vector<Bad>{
           {"hdc-track", "--policy reference_pd --motion " + (dir / "frame0.csv").string(),
            "frame0.csv:1: column 1: root position [m] 1e308 is outside [-1000, 1000]"},
           {"hdc-eval", "--policy reference_pd --motions " + dir.string(), "frame0.csv:1: column 1: root position"},
           {"hdc-track", "--policy reference_pd --motion " + (dir / "mid.csv").string(),
            "mid.csv:11: column 1: root position [m] -1e300 is outside [-1000, 1000]"},
       }) {
    const auto [rc, out] = run_tool(tool, args);
    INFO(tool << " " << args << "\n" << out);
    CHECK(rc == 1);  // a bad input file, not a bad command line
    CHECK_THAT(out, Catch::Contains(needle));
    CHECK_THAT(out, !Catch::Contains("nan"));
  }
  fs::remove_all(dir);
}
