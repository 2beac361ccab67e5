#include "support/run_tool.hpp"

#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <unistd.h>
#include <stdexcept>

namespace clps::testing {

std::string toolPath(const std::string& tool) {
  namespace fs = std::filesystem;
  for (const fs::path& p : {fs::path(CLPS_BIN_DIR) / tool, fs::path(CLPS_BIN_DIR) / "bench" / tool})
    if (fs::exists(p)) return p.string();
  throw std::runtime_error("tool " + tool + " not built under " CLPS_BIN_DIR);
}

ToolResult runTool(const std::string& tool, const std::string& args, const std::string& envPrefix) {
  return runCommand(envPrefix + "'" + toolPath(tool) + "' " + args);
}

ToolResult runCommand(const std::string& commandLine) {
  namespace fs = std::filesystem;
  static int counter = 0;
  const fs::path errFile =
      fs::temp_directory_path() / ("clps-tool-stderr-" + std::to_string(getpid()) + "-" + std::to_string(counter++));
  const std::string cmd = commandLine + " 2>'" + errFile.string() + "'";
  FILE* pipe = popen(cmd.c_str(), "r");
  if (!pipe) throw std::runtime_error("popen failed for: " + cmd);
  std::string out;
  std::array<char, 4096> buf;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  std::ifstream errIn(errFile);
  std::string err((std::istreambuf_iterator<char>(errIn)), std::istreambuf_iterator<char>());
  fs::remove(errFile);
  return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, out, err, out + err};
}

}  // namespace clps::testing
