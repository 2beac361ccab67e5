// Output files are written to a temporary name in the same folder and renamed into place, so a
// failed or interrupted run never leaves a half-written file under the final name.
#pragma once

#include <filesystem>
#include <functional>
#include <string>

namespace clps {

// Calls writer(tmpPath), then renames tmpPath to `path`. If writer throws, the temporary file is
// removed and the exception propagates; `path` is untouched.
void writeFileAtomically(const std::filesystem::path& path, const std::function<void(const std::filesystem::path&)>& writer);

// Convenience: the whole content at once.
void writeFileAtomically(const std::filesystem::path& path, const std::string& content);

// A whole folder: writer(tmpFolder) fills a temporary sibling folder, which is then renamed to
// `folder`. `folder` must not exist (clps::Error); if writer throws, the temporary folder is removed.
void writeFolderAtomically(const std::filesystem::path& folder, const std::function<void(const std::filesystem::path&)>& writer);

}  // namespace clps
