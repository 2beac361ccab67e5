#include "clps/util/atomic_file.hpp"

#include <unistd.h>

#include <fstream>
#include <random>

#include "clps/runtime/error.hpp"

namespace clps {
namespace {

namespace fs = std::filesystem;

// writer(tmp) on a unique temporary sibling of `path` (same extension: writers such as
// cv::imwrite choose the format from it), then the rename; the temporary is removed on failure.
void viaTemporarySibling(const fs::path& path, const std::function<void(const fs::path&)>& writer) {
  const fs::path parent = path.parent_path().empty() ? fs::path(".") : path.parent_path();
  const fs::path tmp = parent / (".tmp-" + std::to_string(getpid()) + "-" + std::to_string(std::random_device{}()) + "-" +
                                 path.filename().string());
  try {
    writer(tmp);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw clps::Error("cannot move " + tmp.string() + " to " + path.string() + ": " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
}

}  // namespace

void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path&)>& writer) {
  viaTemporarySibling(path, writer);
}

void writeFileAtomically(const std::filesystem::path& path, const std::string& content) {
  writeFileAtomically(path, [&](const std::filesystem::path& tmp) {
    std::ofstream out(tmp, std::ios::binary);
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.close();
    if (!out) throw clps::Error("cannot write " + path.string());
  });
}

void writeFolderAtomically(const std::filesystem::path& folder, const std::function<void(const std::filesystem::path&)>& writer) {
  if (fs::exists(folder)) throw clps::Error(folder.string() + ": already exists (not overwritten)");
  if (!folder.parent_path().empty()) fs::create_directories(folder.parent_path());
  viaTemporarySibling(folder, [&](const fs::path& tmp) {
    fs::create_directory(tmp);
    writer(tmp);
  });
}

}  // namespace clps
