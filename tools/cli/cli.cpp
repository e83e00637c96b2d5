#include "cli.h"

#include <algorithm>
#include <cmath>
#include <exception>
#include <utility>

#include <unistd.h>

#include <CLI/CLI.hpp>

#include "hdc/checked.h"
#include "hdc/error.h"
#include "hdc/version.h"
#include "parse_whole.h"

namespace hdc::cli {

const char* const kExitStatusHelp =
    "exit status: 0 done, 1 the run failed (a missing or bad file, I/O), 2 a usage error";

std::string num(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%g", v);
  return b;
}

Args::Args(std::string tool, std::string about, std::vector<Option> options, std::string exit_status)
    : tool_(std::move(tool)), about_(std::move(about)), exit_status_(std::move(exit_status)), options_(std::move(options)) {}

std::string Args::flag_text(const Option& o) const {
  if (o.positional) return o.value.empty() ? o.name : o.value;
  return "--" + o.name + (o.value.empty() ? "" : " " + o.value);
}

std::string Args::help() const {
  std::string usage = "usage: " + tool_;
  bool optional = false;
  for (const Option& o : options_)
    if (o.required && !o.positional) usage += " " + flag_text(o);
    else if (!o.positional) optional = true;
  if (optional) usage += " [options]";
  for (const Option& o : options_)
    if (o.positional) usage += o.required ? " " + flag_text(o) : " [" + flag_text(o) + "]";
  std::size_t width = 12;
  for (const Option& o : options_) width = std::max(width, flag_text(o).size());
  width = std::min<std::size_t>(width, 26) + 2;
  const auto line = [&](const std::string& flag, const std::string& what) {
    std::string l = "  " + flag;
    l += flag.size() < width ? std::string(width - flag.size(), ' ') : "  ";
    return l + what + "\n";
  };
  std::string out = usage + "\n" + about_ + "\n\n";
  if (std::any_of(options_.begin(), options_.end(), [](const Option& o) { return o.positional; })) {
    out += "arguments:\n";
    for (const Option& o : options_)
      if (o.positional) out += line(flag_text(o), o.help + (o.fallback.empty() ? "" : " (default: " + o.fallback + ")"));
    out += "\n";
  }
  out += "options:\n";
  for (const Option& o : options_) {
    if (o.positional) continue;
    std::string what = o.help;
    if (o.required) what += " (required)";
    else if (!o.fallback.empty()) what += " (default: " + o.fallback + ")";
    out += line(flag_text(o), what);
  }
  out += line("-h, --help", "print this help and exit");
  out += line("--version", "print \"" + version() + "\" and exit");
  return out + "\n" + exit_status_ + "\n";
}

std::string Args::version() const { return tool_ + " libhdc " + hdc::version(); }

namespace {

// CLI11's reason in the convention's words where it has its own ("--seed: 1 required S missing").
// An unknown option goes first: a missing required one is often its misspelling.
std::string usage_reason(const CLI::ParseError& e, const CLI::App& app) {
  const std::string what = e.what();
  const std::vector<std::string> extra = app.remaining();
  if (!extra.empty()) {
    const std::string& a = extra.front();
    std::string out = a.rfind("-", 0) == 0 ? "unknown option '" + a + "'" : "unexpected argument '" + a + "'";
    if (extra.size() > 1) out += " (and " + std::to_string(extra.size() - 1) + " more)";
    return out;
  }
  if (dynamic_cast<const CLI::ArgumentMismatch*>(&e) && what.size() > 8 &&
      what.compare(what.size() - 8, 8, " missing") == 0 && what.find(':') != std::string::npos)
    return "option " + what.substr(0, what.find(':')) + " needs a value";
  return what;
}

}  // namespace

std::optional<int> Args::parse(int argc, char** argv) {
  CLI::App app{about_, tool_};
  app.set_help_flag("-h,--help", "print this help and exit");
  app.set_version_flag("--version", version());
  std::vector<std::pair<const Option*, CLI::Option*>> parsed;
  for (const Option& o : options_) {
    CLI::Option* p = nullptr;
    if (o.positional)  // named as the help shows it, for CLI11's "WEIGHTS.safetensors is required"
      p = app.add_option(flag_text(o), o.help);
    else if (o.value.empty())
      p = app.add_flag("--" + o.name, o.help);
    else  // every occurrence is kept: a repeatable option's values, else an error below
      p = app.add_option("--" + o.name, o.help)->multi_option_policy(CLI::MultiOptionPolicy::TakeAll);
    if (o.required) p->required();
    parsed.emplace_back(&o, p);
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::fputs(help().c_str(), stdout);
    return kExitOk;
  } catch (const CLI::CallForVersion&) {
    std::printf("%s\n", version().c_str());
    return kExitOk;
  } catch (const CLI::ParseError& e) {
    return usage_error(usage_reason(e, app));
  }
  values_.clear();
  for (const auto& [o, p] : parsed) {
    if (p->count() == 0) continue;
    if (!o->repeatable && (p->count() > 1 || p->results().size() > 1))
      return usage_error("option --" + o->name + " given twice");
    values_[o->name] = o->value.empty() && !o->positional ? std::vector<std::string>{"1"} : p->results();
  }
  return std::nullopt;
}

const Option& Args::declared(const std::string& key) const {
  for (const Option& o : options_)
    if (o.name == key) return o;
  throw Error(Status::Internal, tool_ + " reads option --" + key + ", which it does not declare");
}

bool Args::has(const std::string& key) const { return values_.count(key) > 0; }

const std::string& Args::get(const std::string& key) const {
  const Option& o = declared(key);
  const auto it = values_.find(key);
  if (it == values_.end()) throw Error(Status::InvalidArgument, "missing " + (o.positional ? o.name : "--" + key));
  return it->second.front();
}

std::vector<std::string> Args::get_all(const std::string& key) const {
  (void)declared(key);
  const auto it = values_.find(key);
  return it == values_.end() ? std::vector<std::string>{} : it->second;
}

std::string Args::get_or(const std::string& key, const std::string& fallback) const {
  return has(key) ? get(key) : fallback;
}

long Args::get_long(const std::string& key, long fallback, long lo, long hi) const {
  if (!has(key)) return fallback;
  const std::string& v = get(key);
  long out = 0;
  if (!parse_whole(v, [](const std::string& s, size_t* n) { return std::stol(s, n); }, out) || out < lo || out > hi)
    throw Error(Status::InvalidArgument,
                "--" + key + " needs an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "], got '" + v + "'");
  return out;
}

int Args::get_int(const std::string& key, int fallback, int lo, int hi) const {
  return checked_int<int>(get_long(key, fallback, lo, hi), ("--" + key).c_str(), lo, hi);
}

double Args::get_double_in(const std::string& key, double fallback, double lo, double hi) const {
  if (!has(key)) return fallback;
  const std::string& v = get(key);
  double out = 0;
  if (!parse_whole(v, [](const std::string& s, size_t* n) { return std::stod(s, n); }, out) || !(out >= lo && out <= hi))
    throw Error(Status::InvalidArgument, "--" + key + " needs a number in [" + num(lo) + ", " + num(hi) + "], got '" + v + "'");
  return out;
}

uint64_t Args::get_u64(const std::string& key, uint64_t fallback) const {
  if (!has(key)) return fallback;
  const std::string& v = get(key);
  uint64_t out = 0;
  // stoull accepts " -1" (and wraps it), so any minus sign is rejected up front
  if (v.find('-') != std::string::npos || !parse_whole(v, [](const std::string& s, size_t* n) { return std::stoull(s, n); }, out))
    throw Error(Status::InvalidArgument, "--" + key + " needs an integer in [0, 18446744073709551615], got '" + v + "'");
  return out;
}

int Args::usage_error(const std::string& reason) const {
  std::fprintf(stderr, "%s: %s (run %s --help)\n", tool_.c_str(), reason.c_str(), tool_.c_str());
  return kExitUsage;
}

int Args::failure(const std::string& reason) const {
  std::fprintf(stderr, "%s: %s\n", tool_.c_str(), reason.c_str());
  return kExitFailure;
}

int run_main(Args& args, int argc, char** argv, const std::function<void()>& check, const std::function<int()>& run) {
  if (const std::optional<int> rc = args.parse(argc, argv)) return *rc;
  try {
    check();
  } catch (const Error& e) {
    return e.status() == Status::InvalidArgument ? args.usage_error(e.what()) : args.failure(e.what());
  } catch (const std::exception& e) {
    return args.failure(e.what());
  }
  try {
    return run();
  } catch (const std::exception& e) {
    return args.failure(e.what());
  }
}

Progress::Progress(std::string tool, std::FILE* out)
    : tool_(std::move(tool)), out_(out), terminal_(::isatty(::fileno(out)) == 1), last_line_(Clock::now()) {}

Progress::~Progress() {
  if (open_) std::fputc('\n', out_);
}

void Progress::update(long done, long total, const std::string& text) {
  total = std::max(total, 1L);
  done = std::clamp(done, 0L, total);
  if (terminal_) {
    constexpr int kWidth = 30;
    const int fill = static_cast<int>(kWidth * done / total);
    std::fprintf(out_, "\r[%.*s%*s] %ld/%ld  %s\x1b[K", fill, "##############################", kWidth - fill, "", done,
                 total, text.c_str());
    open_ = done < total;
    if (!open_) std::fputc('\n', out_);
  } else {
    const int tenth = static_cast<int>(10 * done / total);
    const Clock::time_point now = Clock::now();
    if (tenth == last_tenth_ && now - last_line_ < std::chrono::seconds(10)) return;
    last_tenth_ = tenth;
    last_line_ = now;
    std::fprintf(out_, "%s: %ld/%ld (%.0f %%)  %s\n", tool_.c_str(), done, total, 100.0 * static_cast<double>(done) / static_cast<double>(total),
                 text.c_str());
  }
  std::fflush(out_);
}

}  // namespace hdc::cli
