// Output files are written to a temporary name in the same folder and renamed into place, so a
// failed or interrupted run never leaves a half-written file under the final name.
#pragma once

#include <filesystem>
#include <functional>
#include <string>
#include <vector>

namespace clps {

// Calls writer(tmpPath), then renames tmpPath to `path`. If writer throws, the temporary file is
// removed and the exception propagates; `path` is untouched.
void writeFileAtomically(const std::filesystem::path& path, const std::function<void(const std::filesystem::path&)>& writer);

// Convenience: the whole content at once.
void writeFileAtomically(const std::filesystem::path& path, const std::string& content);

// One output of a tool, built in memory before anything is written.
struct OutputFile {
  std::string name;   // file name inside the output folder
  std::string bytes;  // the whole content
};

// A tool's outputs as one step: creates `folder` (clps::paths::createFolders), writes every file
// to its temporary name, and only when all of them are written renames them into place; then
// removes each of `stale` (names of outputs a previous run may have left that this run does not
// produce). A failure before the renames leaves the folder as it was (temporaries removed); an
// output or stale name that is a folder is such a failure, found before anything is written.
void writeOutputFiles(const std::filesystem::path& folder, const std::vector<OutputFile>& files,
                      const std::vector<std::string>& stale = {});

// Installs SIGINT and SIGTERM handlers that remove the temporary files being written at that
// moment (by the functions above), then end the process by the same signal. For tools whose
// signals otherwise end them (clps-infer, clps-eval, clps-render).
void removeTemporariesOnSignal();

// A whole folder: writer(tmpFolder) fills a temporary sibling folder, which is then renamed to
// `folder`. `folder` must not exist (clps::Error); if writer throws, the temporary folder is removed.
void writeFolderAtomically(const std::filesystem::path& folder, const std::function<void(const std::filesystem::path&)>& writer);

}  // namespace clps
