#include "clps/util/atomic_file.hpp"

#include <unistd.h>

#include <atomic>
#include <csignal>
#include <cstring>
#include <fstream>
#include <memory>
#include <random>

#include "clps/runtime/error.hpp"
#include "clps/util/paths.hpp"

namespace clps {
namespace fs = std::filesystem;

namespace {

// The temporary files being written, for the signal handler: fixed slots (no allocation in the
// handler), each claimed with an atomic flag. A slot's name is complete before its flag is set.
constexpr int kSlots = 64;
constexpr size_t kNameBytes = 4096;
struct Slot {
  std::atomic<bool> used{false};
  std::atomic<bool> live{false};
  char name[kNameBytes];
};
Slot gSlots[kSlots];

// Registers `tmp` for removal on a signal while it exists; unregisters on destruction.
class LiveTemporary {
 public:
  explicit LiveTemporary(const fs::path& tmp) {
    const std::string s = tmp.string();
    if (s.size() >= kNameBytes) return;  // not tracked (the name is too long for a slot)
    for (int i = 0; i < kSlots; ++i) {
      bool expected = false;
      if (gSlots[i].used.compare_exchange_strong(expected, true)) {
        std::memcpy(gSlots[i].name, s.c_str(), s.size() + 1);
        gSlots[i].live.store(true);
        slot_ = i;
        return;
      }
    }
  }
  ~LiveTemporary() {
    if (slot_ < 0) return;
    gSlots[slot_].live.store(false);
    gSlots[slot_].used.store(false);
  }
  LiveTemporary(const LiveTemporary&) = delete;
  LiveTemporary& operator=(const LiveTemporary&) = delete;

 private:
  int slot_ = -1;
};

extern "C" void removeTemporariesAndExit(int sig) {
  for (auto& s : gSlots)
    if (s.live.load()) unlink(s.name);  // async-signal-safe
  std::signal(sig, SIG_DFL);
  raise(sig);
}

fs::path temporaryName(const fs::path& path) {
  // Keep the extension: writers such as cv::imwrite choose the format from it.
  return path.parent_path() / (".tmp-" + std::to_string(getpid()) + "-" + std::to_string(std::random_device{}()) + "-" +
                               path.filename().string());
}

void writeBytes(const fs::path& tmp, const std::string& content, const fs::path& path) {
  std::ofstream out(tmp, std::ios::binary);
  out.write(content.data(), static_cast<std::streamsize>(content.size()));
  out.close();
  if (!out) throw clps::Error("cannot write " + path.string());
}

void moveIntoPlace(const fs::path& tmp, const fs::path& path) {
  std::error_code ec;
  fs::rename(tmp, path, ec);
  if (ec) throw clps::Error("cannot move " + tmp.string() + " to " + path.string() + ": " + ec.message());
}

}  // namespace

void writeFileAtomically(const fs::path& path, const std::function<void(const fs::path&)>& writer) {
  const fs::path tmp = temporaryName(path);
  LiveTemporary live(tmp);
  try {
    writer(tmp);
    moveIntoPlace(tmp, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove_all(tmp, ignored);  // a file, or the temporary folder of writeFolderAtomically
    throw;
  }
}

void writeFileAtomically(const fs::path& path, const std::string& content) {
  writeFileAtomically(path, [&](const fs::path& tmp) { writeBytes(tmp, content, path); });
}

void writeOutputFiles(const fs::path& folder, const std::vector<OutputFile>& files, const std::vector<std::string>& stale) {
  paths::createFolders(folder);
  // A rename cannot replace a folder and a stale folder is not removed: checked before anything
  // is written, so that no output is replaced while another one then fails.
  for (const auto& f : files)
    if (paths::isFolder(folder / f.name)) throw clps::Error((folder / f.name).string() + ": is a folder (not replaced by a file)");
  for (const auto& name : stale)
    if (paths::isFolder(folder / name)) throw clps::Error((folder / name).string() + ": is a folder (not removed)");
  std::vector<fs::path> temporaries;
  std::vector<std::unique_ptr<LiveTemporary>> live;
  try {
    for (const auto& f : files) {
      temporaries.push_back(temporaryName(folder / f.name));
      live.push_back(std::make_unique<LiveTemporary>(temporaries.back()));
      writeBytes(temporaries.back(), f.bytes, folder / f.name);
    }
    for (size_t i = 0; i < files.size(); ++i) moveIntoPlace(temporaries[i], folder / files[i].name);
  } catch (...) {
    std::error_code ignored;
    for (const auto& t : temporaries) fs::remove(t, ignored);
    throw;
  }
  for (const auto& name : stale) {
    std::error_code ec;
    fs::remove(folder / name, ec);
    if (ec) throw clps::Error("cannot remove the stale " + (folder / name).string() + ": " + ec.message());
  }
}

void writeFolderAtomically(const fs::path& folder, const std::function<void(const fs::path&)>& writer) {
  if (paths::exists(folder)) throw clps::Error(folder.string() + ": already exists (not overwritten)");
  if (!folder.parent_path().empty()) paths::createFolders(folder.parent_path());
  writeFileAtomically(folder, [&](const fs::path& tmp) {
    std::error_code ec;
    fs::create_directory(tmp, ec);
    if (ec) throw clps::Error("cannot create " + folder.string() + " (its temporary " + tmp.string() + "): " + ec.message());
    writer(tmp);
  });
}

void removeTemporariesOnSignal() {
  std::signal(SIGINT, removeTemporariesAndExit);
  std::signal(SIGTERM, removeTemporariesAndExit);
}

}  // namespace clps
