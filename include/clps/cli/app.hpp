// Shared scaffolding of the command-line tools: one way to parse, to report errors and to exit.
//   exit 0   success
//   exit 2   bad input or environment (clps::Error: unreadable file, no device, bad option value)
//   exit 1   anything else (a bug)
// Usage errors (an unknown option, a missing argument, a value out of range) print the message and
// the tool's usage, and exit 2 too; --help exits 0.
#pragma once

#include <CLI/CLI.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <functional>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <string>

#include "clps/runtime/error.hpp"
#include "clps/runtime/kernel_params.hpp"

namespace clps::cli {

constexpr int kExitBadInput = 2;
constexpr int kExitBug = 1;

// ---- option values ----------------------------------------------------------------------------
// Validators for numeric options, checked on the text as given (so "eight" is "not a number" and
// not "out of range"); CLI11 prefixes the option's name: "--batch: must be an integer >= 1, got 0".

// An integer in [lo, hi] (no fraction, no exponent, no trailing text).
inline CLI::Validator integerIn(long long lo, long long hi) {
  const std::string want = hi == std::numeric_limits<long long>::max()
                               ? (lo == 1 ? "a positive integer" : "an integer >= " + std::to_string(lo))
                               : "an integer from " + std::to_string(lo) + " to " + std::to_string(hi);
  return CLI::Validator(
      [lo, hi, want](std::string& text) -> std::string {
        errno = 0;
        char* end = nullptr;
        const long long v = std::strtoll(text.c_str(), &end, 10);
        if (end == text.c_str() || *end != '\0') {
          char* realEnd = nullptr;
          std::strtod(text.c_str(), &realEnd);
          return realEnd != text.c_str() && *realEnd == '\0' ? "must be " + want + ", got " + text
                                                              : "not a number: '" + text + "'";
        }
        if (errno == ERANGE || v < lo || v > hi) return "must be " + want + ", got " + text;
        return "";
      },
      want);
}
inline CLI::Validator integerAtLeast(long long lo) { return integerIn(lo, std::numeric_limits<long long>::max()); }

// A finite real number in [lo, hi] (lowOpen: lo itself excluded). NaN and infinities are refused.
inline CLI::Validator numberIn(double lo, double hi, bool lowOpen = false) {
  auto fmt = [](double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return std::string(buf);
  };
  const std::string want = lo == std::numeric_limits<double>::lowest() && hi == std::numeric_limits<double>::max()
                               ? "a finite number"
                           : hi == std::numeric_limits<double>::max()
                               ? (lo == 0 && lowOpen ? "a positive number" : std::string("a number ") + (lowOpen ? "> " : ">= ") + fmt(lo))
                               : std::string("a number in ") + (lowOpen ? "(" : "[") + fmt(lo) + ", " + fmt(hi) + "]";
  return CLI::Validator(
      [lo, hi, lowOpen, want](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(text.c_str(), &end);
        if (end == text.c_str() || *end != '\0') return "not a number: '" + text + "'";
        if (!std::isfinite(v) || v < lo || (lowOpen && v == lo) || v > hi) return "must be " + want + ", got " + text;
        return "";
      },
      want);
}
inline CLI::Validator positiveNumber() { return numberIn(0, std::numeric_limits<double>::max(), true); }
inline CLI::Validator nonNegativeNumber() { return numberIn(0, std::numeric_limits<double>::max()); }
// Any number but NaN and the infinities (an angle, a principal point).
inline CLI::Validator finiteNumber() { return numberIn(std::numeric_limits<double>::lowest(), std::numeric_limits<double>::max()); }

// ---- output text --------------------------------------------------------------------------------

// JSON text of a tool's output file. Names come from the file system, where any bytes are allowed:
// bytes that are not UTF-8 are written as U+FFFD instead of failing the dump.
inline std::string dumpJson(const nlohmann::json& j) {
  return j.dump(2, ' ', false, nlohmann::json::error_handler_t::replace) + "\n";
}

// One CSV field (RFC 4180): quoted, with quotes doubled, when it holds a comma, a quote or a line break.
inline std::string csvField(const std::string& s) {
  if (s.find_first_of(",\"\r\n") == std::string::npos) return s;
  std::string out = "\"";
  for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
  return out + "\"";
}

// Adds the --device option every device-using tool has; see clps/runtime/device.hpp.
inline CLI::Option* addDeviceOption(CLI::App& app, std::string& selector) {
  return app.add_option("-d,--device", selector,
                        "OpenCL device: index from clps-info or a substring of \"platform / device\" "
                        "(default: $CLPS_DEVICE, else the first GPU, else the first device)");
}

// Adds --conv direct|winograd|auto, the algorithm of the 3x3 convolutions (docs/winograd.md): on
// parsing it appends cl::convAlgorithmOverrides(choice) to CLPS_KERNEL_PARAMS, which every context
// the tool opens afterwards applies.
inline CLI::Option* addConvOption(CLI::App& app) {
  return app
      .add_option_function<std::string>(
          "--conv",
          [](const std::string& choice) {
            const char* now = std::getenv("CLPS_KERNEL_PARAMS");
            const std::string joined = std::string(now ? now : "") + " " + cl::convAlgorithmOverrides(choice);
            setenv("CLPS_KERNEL_PARAMS", joined.c_str(), 1);
          },
          "3x3 convolutions: direct, winograd, or auto (the device table's choice per layer and pass; default)")
      ->check(CLI::IsMember({"direct", "winograd", "auto"}));
}

// Parses argv into `app` and runs `body`, mapping exceptions to the exit statuses above.
// `onUsageError`, when given, is called with the message of a usage error after it is printed
// (clps-train under mpirun: the other ranks must learn that this one will not start).
inline int run(CLI::App& app, int argc, char** argv, const std::function<int()>& body,
               const std::function<void(const std::string&)>& onUsageError = {}) {
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints the message
    std::cerr << "\n" << app.help();
    if (onUsageError) onUsageError(e.what());
    return kExitBadInput;  // CLI11's own codes (105 for a range error) say nothing to a script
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
