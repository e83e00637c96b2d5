// cli.h — the command-line convention of every libhdc program (tools/, bench/hdc-bench,
// examples/): options declared once with their meaning and default, parsed by CLI11
// (Debian's libcli11-dev); -h/--help prints one line per option and exits 0, --version prints
// "TOOL libhdc X.Y.Z" and exits 0, a usage error prints "TOOL: reason (run TOOL --help)" and
// exits 2, a failed run prints "TOOL: reason" and exits 1 (docs/tools.md). No MuJoCo here: the
// programs built without the simulator use it too.
#pragma once

#include <chrono>
#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace hdc::cli {

// Exit status of every program (docs/tools.md "Exit status").
constexpr int kExitOk = 0;
constexpr int kExitFailure = 1;  // the run failed: a missing or bad file, I/O, the simulation
constexpr int kExitUsage = 2;    // the command line is wrong
constexpr int kExitNotTracked = 3;  // hdc-track, hdc-track-minimal: the robot fell or lost the motion

// One option of a program. `value` names its value in the help ("CSV"); empty: a flag without
// a value. `fallback` is the default as the help shows it (empty: none). A positional argument
// has a name without dashes that is also its key (e.g. "weights"). Only a repeatable option
// may be given more than once (get_all reads it).
struct Option {
  std::string name;   // without the leading "--": "max-seconds"
  std::string value;  // "T"; "" for a flag
  std::string help;   // what it means, one line
  std::string fallback = {};
  bool required = false;
  bool positional = false;
  bool repeatable = false;
};

// The exit-status line of the help for a program without a status of its own.
extern const char* const kExitStatusHelp;

// A number as the help shows defaults and ranges (%g).
std::string num(double v);

// The command line of one program: declared options, then parse(), then the getters. Every
// getter's error is an hdc::Error(InvalidArgument) with a one-line reason naming the option.
// An option the program does not declare is never given (has() false, the getters' fallback:
// shared helpers read options only some programs take); get() of one is hdc::Error(Internal).
class Args {
 public:
  Args(std::string tool, std::string about, std::vector<Option> options, std::string exit_status = kExitStatusHelp);

  // Parses argv[1..]: nullopt to go on, else the exit status after -h/--help or --version
  // (printed to stdout, 0) or a usage error (one line on stderr, 2): an unknown option, a
  // missing value, an option given twice, a missing required one.
  std::optional<int> parse(int argc, char** argv);
  const std::string& tool() const noexcept { return tool_; }
  std::string help() const;     // what -h prints
  std::string version() const;  // what --version prints: "TOOL libhdc X.Y.Z"

  bool has(const std::string& key) const;
  const std::string& get(const std::string& key) const;  // throws if absent ("missing --key")
  std::string get_or(const std::string& key, const std::string& fallback) const;
  std::vector<std::string> get_all(const std::string& key) const;  // a repeatable option's values, in order
  uint64_t get_u64(const std::string& key, uint64_t fallback) const;  // throws on a non-number
  // An integer in [lo, hi]; throws "--KEY needs an integer in [LO, HI], got 'V'" otherwise.
  long get_long(const std::string& key, long fallback, long lo, long hi) const;
  // The same as an int (the range must lie within int; narrowed by hdc::checked_int).
  int get_int(const std::string& key, int fallback, int lo, int hi) const;
  // A finite number in [lo, hi] (fallback when absent); throws "--KEY needs a number in [LO, HI],
  // got 'V'" otherwise. Every numeric option is read through this or get_long/get_int/get_u64.
  double get_double_in(const std::string& key, double fallback, double lo, double hi) const;

  // Prints "TOOL: reason (run TOOL --help)" to stderr; returns kExitUsage.
  int usage_error(const std::string& reason) const;
  // Prints "TOOL: reason" to stderr; returns kExitFailure.
  int failure(const std::string& reason) const;

 private:
  const Option& declared(const std::string& key) const;
  std::string flag_text(const Option& o) const;  // "--fps F", "WEIGHTS"

  std::string tool_, about_, exit_status_;
  std::vector<Option> options_;
  std::map<std::string, std::vector<std::string>> values_;  // by name; flags: {"1"}
};

// A program's main: parses (help, version, usage errors end here), runs `check` (reads the
// values through the getters: an hdc::Error(InvalidArgument) is a usage error, exit 2; any other
// exception, e.g. a missing input file, exit 1), then `run`, whose return value is the exit
// status (an exception: exit 1). Every message is one line naming the program.
int run_main(Args& args, int argc, char** argv, const std::function<void()>& check, const std::function<int()>& run);

// Progress of a long run on stderr: a bar redrawn in place ('\r') when the stream is a
// terminal; otherwise a plain line at each tenth of the work and at least every 10 s, so that a
// log file gets whole lines and no '\r'. An open bar line is ended by the last update (done ==
// total) or the destructor, so a message after it starts on its own line.
class Progress {
 public:
  explicit Progress(std::string tool, std::FILE* out = stderr);
  ~Progress();
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;
  // `done` of `total` units, then `text` (e.g. "failed 0  train_00002_wave").
  void update(long done, long total, const std::string& text);

 private:
  using Clock = std::chrono::steady_clock;
  std::string tool_;
  std::FILE* out_;
  bool terminal_, open_ = false;
  int last_tenth_ = -1;
  Clock::time_point last_line_;
};

}  // namespace hdc::cli
