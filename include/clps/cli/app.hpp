// Shared scaffolding of the command-line tools: one way to parse, to report errors and to exit.
//   exit 0   success
//   exit 2   bad input or environment (clps::Error: unreadable file, no device, bad option value)
//   exit 1   anything else (a bug)
// Usage errors print CLI11's message and the tool's usage (CLI11's own exit codes, non-zero).
#pragma once

#include <CLI/CLI.hpp>

#include <cstdio>
#include <exception>
#include <functional>
#include <iostream>
#include <string>

#include "clps/runtime/error.hpp"

namespace clps::cli {

constexpr int kExitBadInput = 2;
constexpr int kExitBug = 1;

// Adds the --device option every device-using tool has; see clps/runtime/device.hpp.
inline CLI::Option* addDeviceOption(CLI::App& app, std::string& selector) {
  return app.add_option("-d,--device", selector,
                        "OpenCL device: index from clps-info or a substring of \"platform / device\" "
                        "(default: $CLPS_DEVICE, else the first GPU, else the first device)");
}

// Parses argv into `app` and runs `body`, mapping exceptions to the exit statuses above.
inline int run(CLI::App& app, int argc, char** argv, const std::function<int()>& body) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    if (code != 0) std::cerr << "\n" << app.help();
    return code;
  }
  try {
    return body();
  } catch (const clps::Error& e) {
    std::cerr << app.get_name() << ": error: " << e.what() << "\n";
    return kExitBadInput;
  } catch (const std::exception& e) {
    std::cerr << app.get_name() << ": internal error: " << e.what() << "\n";
    return kExitBug;
  }
}

}  // namespace clps::cli
