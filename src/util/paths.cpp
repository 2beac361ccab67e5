#include "clps/util/paths.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>
#include <system_error>

#include "clps/runtime/error.hpp"

namespace clps::paths {
namespace fs = std::filesystem;

namespace {

// The status of `p`, or throws for anything but "no such file" (missing is a status, not an error).
fs::file_status statusOf(const fs::path& p) {
  std::error_code ec;
  const fs::file_status s = fs::status(p, ec);
  if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory)
    throw clps::Error(p.string() + ": cannot access (" + ec.message() + ")");
  return s;
}

}  // namespace

bool exists(const fs::path& p) { return fs::exists(statusOf(p)); }

bool isFolder(const fs::path& p) { return fs::is_directory(statusOf(p)); }

std::string readProblem(const fs::path& p) {
  std::error_code ec;
  const fs::file_status s = fs::status(p, ec);
  if (ec && ec != std::errc::no_such_file_or_directory && ec != std::errc::not_a_directory) return ec.message();
  switch (s.type()) {
    case fs::file_type::regular: return "";
    case fs::file_type::not_found: return "missing";
    case fs::file_type::directory: return "a folder";
    case fs::file_type::fifo: return "a FIFO";
    case fs::file_type::character: return "a character device";
    case fs::file_type::block: return "a block device";
    case fs::file_type::socket: return "a socket";
    default: return "not a regular file";
  }
}

std::string readRegularFile(const fs::path& p, size_t maxBytes) {
  if (const std::string why = readProblem(p); !why.empty()) throw clps::Error(p.string() + ": cannot read (" + why + ")");
  std::ifstream in(p, std::ios::binary);
  if (!in) throw clps::Error(p.string() + ": cannot read (unreadable)");
  std::error_code ec;
  const auto size = fs::file_size(p, ec);
  if (!ec && size > maxBytes)
    throw clps::Error(p.string() + ": cannot read (" + std::to_string(size) + " bytes, more than the " +
                      std::to_string(maxBytes) + " a file of this kind may have)");
  std::ostringstream s;
  s << in.rdbuf();
  if (in.bad()) throw clps::Error(p.string() + ": read error");
  std::string bytes = s.str();
  if (bytes.size() > maxBytes) throw clps::Error(p.string() + ": cannot read (grew past " + std::to_string(maxBytes) + " bytes)");
  return bytes;
}

void createFolders(const fs::path& p) {
  if (p.empty()) throw clps::Error("output folder: an empty path");
  if (paths::isFolder(p)) return;
  if (paths::exists(p)) throw clps::Error(p.string() + ": exists and is not a folder");
  std::error_code ec;
  fs::create_directories(p, ec);
  if (ec) throw clps::Error("cannot create the folder " + p.string() + ": " + ec.message());
}

std::vector<fs::path> listFolder(const fs::path& p) {
  std::error_code ec;
  std::vector<fs::path> out;
  for (fs::directory_iterator it(p, ec), end; !ec && it != end; it.increment(ec)) out.push_back(it->path());
  if (ec) throw clps::Error(p.string() + ": cannot list the folder (" + ec.message() + ")");
  std::sort(out.begin(), out.end());
  return out;
}

}  // namespace clps::paths
