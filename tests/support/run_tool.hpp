// Runs one of the built command-line tools (found in CLPS_BIN_DIR) through the shell and captures
// its exit status and combined output, so tool tests exercise the real executables.
#pragma once

#include <string>

namespace clps::testing {

struct ToolResult {
  int exitCode;        // the tool's exit status (-1 when it did not exit normally)
  std::string out;     // stdout
  std::string err;     // stderr
  std::string output;  // stdout then stderr, for messages and failure output
};

// `args` is appended to the tool's path as shell text; `envPrefix` (e.g. "CLPS_DEVICE=x ") goes before it.
ToolResult runTool(const std::string& tool, const std::string& args, const std::string& envPrefix = {});

// Runs any shell command line the same way (e.g. python3 as an independent file reader).
ToolResult runCommand(const std::string& commandLine);

// Path of a built tool: "clps-info" -> "<build>/clps-info", "clps-bench" -> "<build>/bench/clps-bench".
std::string toolPath(const std::string& tool);

}  // namespace clps::testing
