// Runs a built tool (build/tools/TOOL ARGS) and returns its exit code and
// its stdout + stderr, for the tools' tests.
#pragma once

#include <cstdio>
#include <string>
#include <utility>

#include <sys/wait.h>

namespace hdc_test {

inline std::pair<int, std::string> run_tool(const std::string& tool, const std::string& args) {
  const std::string cmd = std::string(HDC_BINARY_DIR) + "/tools/" + tool + " " + args + " 2>&1";
  std::FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[512];
  while (std::fgets(buf, sizeof buf, p)) out += buf;
  const int rc = pclose(p);
  return {WIFEXITED(rc) ? WEXITSTATUS(rc) : -1, out};
}

}  // namespace hdc_test
