#include "clps/util/atomic_file.hpp"

#include <unistd.h>

#include <fstream>
#include <random>

#include "clps/runtime/error.hpp"

namespace clps {

void writeFileAtomically(const std::filesystem::path& path,
                         const std::function<void(const std::filesystem::path&)>& writer) {
  namespace fs = std::filesystem;
  // Keep the extension: writers such as cv::imwrite choose the format from it.
  const fs::path tmp = path.parent_path() /
                       (".tmp-" + std::to_string(getpid()) + "-" + std::to_string(std::random_device{}()) + "-" +
                        path.filename().string());
  try {
    writer(tmp);
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) throw clps::Error("cannot move " + tmp.string() + " to " + path.string() + ": " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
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
  namespace fs = std::filesystem;
  if (fs::exists(folder)) throw clps::Error(folder.string() + ": already exists (not overwritten)");
  const fs::path parent = folder.parent_path().empty() ? fs::path(".") : folder.parent_path();
  fs::create_directories(parent);
  const fs::path tmp = parent / (".tmp-" + std::to_string(getpid()) + "-" + std::to_string(std::random_device{}()) + "-" +
                                 folder.filename().string());
  try {
    fs::create_directory(tmp);
    writer(tmp);
    std::error_code ec;
    fs::rename(tmp, folder, ec);
    if (ec) throw clps::Error("cannot move " + tmp.string() + " to " + folder.string() + ": " + ec.message());
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);
    throw;
  }
}

}  // namespace clps
