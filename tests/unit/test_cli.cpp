// The command-line convention (tools/cli/cli.h): what Args::parse returns for help, version and
// each usage error, the getters' ranges and messages, the help's one line per option, and
// Progress: plain lines at each tenth without '\r' into a file, a bar redrawn with '\r' on a
// terminal (a pseudo-terminal here).
#include <catch2/catch.hpp>

#include <algorithm>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include <pty.h>
#include <termios.h>
#include <unistd.h>

#include "cli.h"
#include "hdc/error.h"
#include "hdc/version.h"

namespace {

using hdc::cli::Args;

std::vector<hdc::cli::Option> demo_options() {
  return {{"motion", "CSV", "the reference motion", "", true},
          {"fps", "F", "frame rate", "30"},
          {"seed", "S", "the seed", "0"},
          {"model", "FILE", "a model (repeatable)", "", false, false, true},
          {"overwrite", "", "replace the output"}};
}

// Parses `words` (argv[0] added); the return value of Args::parse.
std::optional<int> parse(Args& a, std::vector<std::string> words) {
  words.insert(words.begin(), "tool");
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  return a.parse(static_cast<int>(argv.size()), argv.data());
}

std::string read_all(std::FILE* f) {
  std::rewind(f);
  std::string out;
  char buf[256];
  while (std::fgets(buf, sizeof buf, f)) out += buf;
  return out;
}

}  // namespace

TEST_CASE("cli: help, version and usage errors give their exit status", "[unit][cli]") {
  Args a("tool", "What it does.", demo_options());
  CHECK(parse(a, {"-h"}) == 0);
  CHECK(parse(a, {"--help"}) == 0);
  CHECK(parse(a, {"--version"}) == 0);
  CHECK(a.version() == std::string("tool libhdc ") + HDC_VERSION_STRING);
  CHECK(parse(a, {"--motion", "m.csv", "--bogus"}) == hdc::cli::kExitUsage);
  CHECK(parse(a, {"--bogus"}) == hdc::cli::kExitUsage);           // before the missing required --motion
  CHECK(parse(a, {}) == hdc::cli::kExitUsage);                    // --motion is required
  CHECK(parse(a, {"--motion"}) == hdc::cli::kExitUsage);          // needs a value
  CHECK(parse(a, {"--motion", "a", "--motion", "b"}) == hdc::cli::kExitUsage);  // given twice
  CHECK(parse(a, {"--motion", "a", "--overwrite", "--overwrite"}) == hdc::cli::kExitUsage);
  CHECK(parse(a, {"--motion", "a", "extra"}) == hdc::cli::kExitUsage);
  REQUIRE(parse(a, {"--motion", "m.csv", "--seed", "-1", "--model", "x", "--model", "y", "--overwrite"}) == std::nullopt);
  CHECK(a.get("motion") == "m.csv");
  CHECK(a.get_all("model") == std::vector<std::string>{"x", "y"});
  CHECK(a.has("overwrite"));
  CHECK_FALSE(a.has("fps"));
  CHECK(a.get_double_in("fps", 30, 1, 10000) == 30);
  CHECK_THROWS_WITH(a.get_u64("seed", 0), "--seed needs an integer in [0, 18446744073709551615], got '-1'");
  CHECK_THROWS_AS(a.get("no-such"), hdc::Error);  // not declared: a programming error
}

TEST_CASE("cli: the getters check ranges with one-line messages", "[unit][cli]") {
  Args a("tool", "What it does.", demo_options());
  REQUIRE(parse(a, {"--motion", "m.csv", "--fps", "1e300", "--seed", "7x"}) == std::nullopt);
  CHECK_THROWS_WITH(a.get_double_in("fps", 30, 1, 10000), "--fps needs a number in [1, 10000], got '1e300'");
  CHECK_THROWS_WITH(a.get_long("fps", 30, 1, 100), "--fps needs an integer in [1, 100], got '1e300'");
  CHECK_THROWS_WITH(a.get_u64("seed", 0), "--seed needs an integer in [0, 18446744073709551615], got '7x'");
  REQUIRE(parse(a, {"--motion", "m.csv", "--fps", "nan"}) == std::nullopt);
  CHECK_THROWS_WITH(a.get_double_in("fps", 30, 1, 10000), "--fps needs a number in [1, 10000], got 'nan'");
  try {
    (void)a.get_int("fps", 30, 1, 100);
    FAIL("no throw");
  } catch (const hdc::Error& e) {
    CHECK(e.status() == hdc::Status::InvalidArgument);
  }
}

TEST_CASE("cli: the help has one line per option with its meaning and default", "[unit][cli]") {
  const Args a("tool", "What it does.", demo_options(), "exit status: 0 done");
  const std::string h = a.help();
  CHECK(h.rfind("usage: tool --motion CSV [options]\nWhat it does.\n", 0) == 0);
  CHECK_THAT(h, Catch::Contains("\n  --motion CSV") && Catch::Contains("the reference motion (required)\n"));
  CHECK_THAT(h, Catch::Contains("frame rate (default: 30)\n"));
  CHECK_THAT(h, Catch::Contains("\n  --overwrite ") && Catch::Contains("\n  -h, --help ") &&
                    Catch::Contains("print \"tool libhdc "));
  CHECK(h.substr(h.size() - 21) == "\nexit status: 0 done\n");
}

TEST_CASE("cli: progress is plain lines at each tenth into a file and a redrawn bar on a terminal", "[unit][cli]") {
  std::FILE* f = std::tmpfile();
  REQUIRE(f);
  {
    hdc::cli::Progress p("tool", f);
    for (long i = 0; i <= 100; ++i) p.update(i, 100, "step");
  }
  const std::string log = read_all(f);
  std::fclose(f);
  CHECK(log.find('\r') == std::string::npos);
  CHECK(std::count(log.begin(), log.end(), '\n') == 11);  // 0 %, 10 %, ..., 100 %
  CHECK_THAT(log, Catch::StartsWith("tool: 0/100 (0 %)  step\n") && Catch::EndsWith("tool: 100/100 (100 %)  step\n"));

  int master = -1, slave = -1;
  REQUIRE(::openpty(&master, &slave, nullptr, nullptr, nullptr) == 0);
  termios raw{};
  REQUIRE(::tcgetattr(slave, &raw) == 0);
  ::cfmakeraw(&raw);  // no "\n" -> "\r\n": every '\r' read back is the bar's
  REQUIRE(::tcsetattr(slave, TCSANOW, &raw) == 0);
  std::FILE* tty = ::fdopen(slave, "w");
  REQUIRE(tty);
  {
    hdc::cli::Progress p("tool", tty);
    p.update(1, 4, "step");
    p.update(2, 4, "step");
  }  // an open bar line is ended
  std::fflush(tty);
  char buf[512];
  const ssize_t n = ::read(master, buf, sizeof buf);
  std::fclose(tty);
  ::close(master);
  REQUIRE(n > 0);
  const std::string bar(buf, static_cast<size_t>(n));
  CHECK(std::count(bar.begin(), bar.end(), '\r') == 2);  // one redraw per update
  CHECK_THAT(bar, Catch::StartsWith("\r[") && Catch::Contains("] 2/4  step") && Catch::EndsWith("\n"));
}
