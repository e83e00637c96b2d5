// The tools' files (issue 27, classes 5 and 8; docs/reliability.md "Special files and outputs"):
// a FIFO, /dev/zero or a directory given as any input file is a one-line error naming it (every
// tool runs under `timeout 20`, so a returning hang fails the test instead of blocking it); a
// motions folder is read by its manifest and a stale, broken or FIFO .csv is an error; hdc-motions
// and hdc-collect refuse a used output folder unless --overwrite, which removes only their own
// files; output files are checked before any simulation.
#include <catch2/catch.hpp>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <utility>

#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <nlohmann/json.hpp>

#include "collect.h"
#include "hdc/error.h"
#include "sim.h"
#include "tool_support.h"

namespace fs = std::filesystem;

namespace {

const std::string kMotions = HDC_SOURCE_DIR "/examples/motions";
const std::string kMotion = kMotions + "/train_00000_punch.csv";

// A fresh scratch folder for one test.
fs::path scratch(const std::string& name) {
  const fs::path p = fs::path(HDC_BINARY_DIR) / "test_tool_files" / name;
  fs::remove_all(p);
  fs::create_directories(p);
  return p;
}

void make_fifo(const fs::path& p) { REQUIRE(::mkfifo(p.c_str(), 0600) == 0); }

// Runs build/tools/TOOL ARGS under `timeout 20`: exit code (124 = it hung), stdout + stderr, seconds.
struct ToolRun {
  int rc;
  std::string out;
  double seconds;
};
ToolRun run_timed(const std::string& tool, const std::string& args) {
  const std::string cmd = "timeout 20 " + std::string(HDC_BINARY_DIR) + "/tools/" + tool + " " + args + " 2>&1";
  const auto t0 = std::chrono::steady_clock::now();
  std::FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out,
          std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count()};
}

// A failure: not a hang, non-zero, one line naming `needle`.
void check_refused(const std::string& tool, const std::string& args, const std::string& needle) {
  const ToolRun r = run_timed(tool, args);
  INFO(tool << " " << args << "\n" << r.out);
  CHECK(r.rc != 124);
  CHECK(r.rc != 0);
  CHECK_THAT(r.out, Catch::Contains(needle));
  CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
}

// A copy of examples/motions (three CSVs and their hdc-motions manifest).
fs::path copy_of_example_motions(const fs::path& dir) {
  const fs::path d = dir / "motions";
  fs::create_directories(d);
  for (const auto& e : fs::directory_iterator(kMotions)) fs::copy_file(e.path(), d / e.path().filename());
  return d;
}

}  // namespace

TEST_CASE("tools: a FIFO or /dev/zero or a directory as an input file is refused at once and named", "[sim][tools]") {
  const fs::path dir = scratch("special");
  const fs::path fifo_csv = dir / "motion.csv", fifo_json = dir / "spec.json", fifo_xml = dir / "scene.xml",
                 fifo_st = dir / "w.safetensors";
  for (const auto& f : {fifo_csv, fifo_json, fifo_xml, fifo_st}) make_fifo(f);
  const fs::path a_dir = dir / "adir.csv";
  fs::create_directories(a_dir);
  const std::string track = "--policy reference_pd --max-seconds 0.5 --motion ";
  // The motion.
  check_refused("hdc-track", track + fifo_csv.string(), fifo_csv.string() + ": motion file is a FIFO");
  check_refused("hdc-track", track + "/dev/zero", "/dev/zero: motion file is a character device");
  check_refused("hdc-track", track + a_dir.string(), a_dir.string() + ": motion file is a directory");
  check_refused("hdc-soak", "--policy reference_pd --minutes 0.01 --motion " + fifo_csv.string(), fifo_csv.string());
  // The weights.
  check_refused("hdc-track", "--policy " + fifo_st.string() + " --motion " + kMotion, fifo_st.string());
  check_refused("hdc-collect", "--motions " + kMotions + " --out " + (dir / "ds").string() +
                                   " --stage pretrain --max-episodes 1 --executor " + fifo_st.string(),
                fifo_st.string());
  // The robot spec and the MuJoCo scene (hdc-collect, hdc-motions, hdc-oracle-probe).
  for (const std::string& bad : {fifo_json.string(), std::string("/dev/zero"), dir.string()})
    check_refused("hdc-motions", "--out " + (dir / "gen").string() + " --count 1 --robot " + bad, bad);
  for (const std::string& bad : {fifo_xml.string(), std::string("/dev/zero"), dir.string()}) {
    check_refused("hdc-motions", "--out " + (dir / "gen").string() + " --count 1 --scene " + bad,
                  bad + ": MuJoCo scene is");
    check_refused("hdc-collect", "--motions " + kMotions + " --out " + (dir / "ds").string() +
                                     " --stage pretrain --max-episodes 1 --scene " + bad,
                  bad + ": MuJoCo scene is");
    check_refused("hdc-oracle-probe", "--seconds 0.1 --scene " + bad, bad + ": MuJoCo scene is");
  }
  check_refused("hdc-collect", "--motions " + kMotions + " --out " + (dir / "ds").string() +
                                   " --stage pretrain --max-episodes 1 --robot " + fifo_json.string(),
                fifo_json.string());
  CHECK_FALSE(fs::exists(dir / "ds" / "manifest.json"));  // refused before anything was written
  // The --motions folder itself.
  for (const std::string& bad : {fifo_csv.string(), std::string("/dev/zero")}) {
    check_refused("hdc-eval", "--policy reference_pd --motions " + bad, "motion folder '" + bad + "' is");
    check_refused("hdc-soak", "--policy reference_pd --minutes 0.01 --motions " + bad, "not a directory");
    check_refused("hdc-collect", "--motions " + bad + " --out " + (dir / "ds").string() + " --stage pretrain",
                  "not a directory");
  }
  fs::remove_all(dir);
}

TEST_CASE("sim: a FIFO scene or .npy is refused without blocking", "[sim][tools][collect]") {
  const fs::path dir = scratch("special_lib");
  make_fifo(dir / "scene.xml");
  make_fifo(dir / "a.npy");
  const auto robot = hdc::RobotModel::load(hdc::sim::default_spec_path());
  try {
    hdc::sim::SimModel m((dir / "scene.xml").string(), hdc::sim::RobotConfig::from_spec(robot->spec()));
    FAIL("a FIFO scene was loaded");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::IO);
    CHECK_THAT(e.what(), Catch::Contains("scene.xml: MuJoCo scene is a FIFO"));
  }
  CHECK_THROWS_WITH(hdc::sim::read_npy_header((dir / "a.npy").string()), Catch::Contains("a.npy: npy file is a FIFO"));
  CHECK_THROWS_WITH(hdc::sim::read_npy_header("/dev/zero"), Catch::Contains("character device"));
  fs::remove_all(dir);
}

TEST_CASE("tools: a motions folder is read by its manifest and a stale or broken or FIFO .csv is an error", "[sim][tools]") {
  const fs::path dir = scratch("folders");
  const fs::path m = copy_of_example_motions(dir);
  const std::string eval = "--policy reference_pd --max-seconds 0.5 --motions " + m.string();
  // As shipped: the manifest lists the three CSVs.
  REQUIRE(hdc::sim::list_motions(m.string()).size() == 3);
  ToolRun r = run_timed("hdc-eval", eval);
  INFO(r.out);
  CHECK(r.rc == 0);
  // A stale CSV next to the manifest (an earlier, larger run into the same folder).
  fs::copy_file(m / "train_00000_punch.csv", m / "train_00007_walk.csv");
  check_refused("hdc-eval", eval, "'train_00007_walk.csv' not listed in its manifest.json");
  check_refused("hdc-soak", "--policy reference_pd --minutes 0.01 --motions " + m.string(), "train_00007_walk.csv");
  check_refused("hdc-collect", "--motions " + m.string() + " --out " + (dir / "ds").string() + " --stage pretrain",
                "train_00007_walk.csv");
  fs::remove(m / "train_00007_walk.csv");
  // A listed file missing.
  fs::rename(m / "train_00002_wave.csv", dir / "wave.csv");
  check_refused("hdc-eval", eval, "'train_00002_wave.csv' listed in its manifest.json but missing");
  fs::rename(dir / "wave.csv", m / "train_00002_wave.csv");
  // An unfinished hdc-motions run, and a manifest of something else.
  const std::string manifest = [&] {
    std::ifstream f(m / "manifest.json");
    return std::string(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  }();
  std::ofstream(m / "manifest.json") << R"({"format": "hdc-motions-v1", "complete": false, "motions": []})";
  check_refused("hdc-eval", eval, "has not finished");
  std::ofstream(m / "manifest.json") << R"({"format": "hdc-dataset-v1", "shards": []})";
  check_refused("hdc-eval", eval, "not an hdc-motions-v1 manifest");
  std::ofstream(m / "manifest.json") << manifest;

  // Without a manifest every *.csv counts, and one that is not a regular file is named.
  const fs::path plain = dir / "plain";
  fs::create_directories(plain);
  fs::copy_file(kMotion, plain / "a.csv");
  make_fifo(plain / "b.csv");
  const std::string plain_eval = "--policy reference_pd --max-seconds 0.5 --motions " + plain.string();
  check_refused("hdc-eval", plain_eval, "'b.csv' is a FIFO, not a regular file");
  check_refused("hdc-soak", "--policy reference_pd --minutes 0.01 --motions " + plain.string(), "'b.csv' is a FIFO");
  check_refused("hdc-collect", "--motions " + plain.string() + " --out " + (dir / "ds").string() + " --stage pretrain",
                "'b.csv' is a FIFO");
  fs::remove(plain / "b.csv");
  fs::create_symlink(plain / "gone.csv", plain / "b.csv");
  check_refused("hdc-eval", plain_eval, "'b.csv' is a broken link");
  fs::remove(plain / "b.csv");
  fs::create_directories(plain / "b.csv");
  check_refused("hdc-eval", plain_eval, "'b.csv' is a directory");
  fs::remove(plain / "b.csv");
  // A broken CSV's content is an error naming it too (never skipped).
  std::ofstream(plain / "b.csv") << "1,2,3\n";
  check_refused("hdc-eval", plain_eval, "b.csv");
  fs::remove(plain / "b.csv");
  r = run_timed("hdc-eval", plain_eval);
  CHECK(r.rc == 0);
  fs::remove_all(dir);
}

TEST_CASE("tools: hdc-motions refuses a used folder and --overwrite replaces only its own output", "[sim][tools]") {
  const fs::path dir = scratch("motions_out");
  const fs::path out = dir / "gen";
  const std::string gen = "--out " + out.string() + " --split train --seed 11 --jobs 1 --min-seconds 2 --max-seconds 3";
  ToolRun r = run_timed("hdc-motions", gen + " --count 2");
  INFO(r.out);
  REQUIRE(r.rc == 0);
  const auto listed = [&] { return hdc::sim::read_motions_manifest((out / "manifest.json").string()).files; };
  REQUIRE(listed().size() == 2);
  // Into the used folder: refused without --overwrite, nothing touched.
  check_refused("hdc-motions", gen + " --count 1", "not empty");
  CHECK(listed().size() == 2);
  // --overwrite with fewer motions: the folder then holds exactly what its manifest lists.
  r = run_timed("hdc-motions", gen + " --count 1 --overwrite");
  INFO(r.out);
  REQUIRE(r.rc == 0);
  REQUIRE(listed().size() == 1);
  long csvs = 0;
  for (const auto& e : fs::directory_iterator(out)) csvs += e.path().extension() == ".csv";
  CHECK(csvs == 1);
  CHECK(hdc::sim::list_motions(out.string()).size() == 1);
  CHECK_FALSE(fs::exists(out / "manifest.json.tmp"));
  // A file hdc-motions did not write is never removed: refused, even with --overwrite.
  std::ofstream(out / "notes.txt") << "mine\n";
  check_refused("hdc-motions", gen + " --count 1 --overwrite", "'notes.txt', not listed in its manifest.json");
  CHECK(fs::exists(out / "notes.txt"));
  CHECK(listed().size() == 1);
  // A folder without an hdc-motions manifest, and an --out that is a file.
  const fs::path other = dir / "other";
  fs::create_directories(other);
  std::ofstream(other / "x.csv") << "t\n";
  check_refused("hdc-motions", "--out " + other.string() + " --count 1 --overwrite", "has no manifest.json");
  CHECK(fs::exists(other / "x.csv"));
  check_refused("hdc-motions", "--out " + (other / "x.csv").string() + " --count 1", "is not a directory");
  fs::remove_all(dir);
}

TEST_CASE("collect: an output folder with foreign files or another dataset is refused and --overwrite replaces",
          "[collect]") {
  using namespace hdc::sim;
  const fs::path dir = scratch("collect_out");
  const std::vector<std::string> motions = {kMotion};
  CollectOptions o;
  o.seed = 4;
  o.max_seconds = 0.5;
  o.episodes_per_shard = 1;
  const auto throws_with = [&](const fs::path& out, const CollectOptions& opt, const std::string& needle) {
    try {
      collect_dataset(motions, out.string(), opt);
      FAIL("collected into " << out);
    } catch (const hdc::Error& e) {
      CHECK_THAT(e.what(), Catch::Contains(needle));
    }
  };
  // A foreign file: refused (with and without overwrite), nothing written.
  const fs::path foreign = dir / "foreign";
  fs::create_directories(foreign);
  std::ofstream(foreign / "notes.txt") << "mine\n";
  throws_with(foreign, o, "'notes.txt', not written by a collection");
  auto ow = o;
  ow.overwrite = true;
  throws_with(foreign, ow, "'notes.txt'");
  CHECK_FALSE(fs::exists(foreign / "manifest.json"));
  // Shards but no manifest: not ours.
  const fs::path orphan = dir / "orphan";
  fs::create_directories(orphan / "shard-00000");
  throws_with(orphan, ow, "but no manifest.json");
  // A dataset: resumes with equal settings, refuses others, --overwrite replaces it.
  const fs::path out = dir / "ds";
  const CollectResult first = collect_dataset(motions, out.string(), o);
  CHECK(first.frames > 0);
  CHECK(collect_dataset(motions, out.string(), o).frames_this_run == 0);  // resumed
  fs::create_directories(out / "shard-00009");                              // beyond its one shard
  throws_with(out, o, "'shard-00009', beyond the 1 shards");
  fs::remove_all(out / "shard-00009");
  auto other = o;
  other.seed = 5;
  throws_with(out, other, "other settings");
  other.overwrite = true;
  const CollectResult replaced = collect_dataset(motions, out.string(), other);
  CHECK(replaced.frames_this_run == replaced.frames);  // collected afresh, nothing resumed
  std::ifstream mf(out / "manifest.json");
  CHECK(nlohmann::json::parse(mf)["collect"]["settings"]["seed"] == 5);
  fs::remove_all(dir);
}

TEST_CASE("tools: output files are checked before any simulation runs", "[sim][tools]") {
  const fs::path dir = scratch("outputs");
  const std::string missing = (dir / "no_such_dir" / "out.json").string();
  const std::string a_dir = dir.string();
  // Long runs: if the check came after the run, these would take minutes (and time out).
  const std::string eval = "--policy oracle --motions " + kMotions;
  const std::string track = "--policy oracle --motion " + kMotion;
  const std::string soak = "--policy oracle --minutes 600 --motions " + kMotions;
  const std::pair<std::string, std::string> cases[] = {
      {"hdc-eval " + eval + " --json " + missing, "--json '" + missing + "': folder"},
      {"hdc-eval " + eval + " --json " + a_dir, "--json '" + a_dir + "' is a directory"},
      {"hdc-track " + track + " --json " + missing, "--json"},
      {"hdc-track " + track + " --trajectory " + missing, "--trajectory '" + missing + "'"},
      {"hdc-track " + track + " --trajectory " + a_dir, "is a directory"},
      {"hdc-track " + track + " --video " + (dir / "no_such_dir" / "v.mp4").string(), "--video"},
      {"hdc-soak " + soak + " --json " + missing, "--json '" + missing + "': folder"},
      {"hdc-soak " + soak + " --json " + a_dir, "is a directory"},
  };
  for (const auto& [cmd, needle] : cases) {
    const auto sp = cmd.find(' ');
    const ToolRun r = run_timed(cmd.substr(0, sp), cmd.substr(sp + 1));
    INFO(cmd << "\n" << r.out);
    CHECK(r.rc == 1);  // a file that cannot be written: a failed run (not a hang, 124), before any simulation
    CHECK_THAT(r.out, Catch::Contains(needle));
    CHECK(std::count(r.out.begin(), r.out.end(), '\n') == 1);
    CHECK(r.seconds < 10);
  }
  // A writable new file in an existing folder is fine.
  const ToolRun ok = run_timed("hdc-track", track + " --max-seconds 0.5 --json " + (dir / "t.json").string());
  INFO(ok.out);
  CHECK(ok.rc == 0);
  CHECK(fs::exists(dir / "t.json"));
  fs::remove_all(dir);
}
