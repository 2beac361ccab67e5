// The tools' filesystem work without std::filesystem's throwing overloads: every error (a symlink
// loop, a parent that is a file, a read-only file system, /proc) becomes a clps::Error naming the
// path and the reason, which the tools report with exit 2 (clps/cli/app.hpp).
#pragma once

#include <filesystem>
#include <string>
#include <vector>

namespace clps::paths {

// Whether `p` exists (following symlinks). A missing path or a missing parent is `false`; any
// other failure to look (a symlink loop, permission denied) throws clps::Error naming `p`.
bool exists(const std::filesystem::path& p);
// Whether `p` is a folder (following symlinks); failures as for exists().
bool isFolder(const std::filesystem::path& p);

// Why `p` cannot be read as a file: "" when it is a regular file, else "missing", "a folder",
// "a FIFO", "a character device", "a block device", "a socket", "not a regular file" or the
// system's reason (e.g. "Too many levels of symbolic links"). Symlinks are followed, so a link to
// /dev/zero is "a character device". Never blocks (a FIFO is not opened).
std::string readProblem(const std::filesystem::path& p);

// The whole of a regular file; throws clps::Error "<p>: cannot read (<reason>)" for anything
// readProblem() objects to, a read error, or more than `maxBytes` bytes.
std::string readRegularFile(const std::filesystem::path& p, size_t maxBytes);

// Creates `p` and its parents when missing. Throws clps::Error naming `p` when it is empty, exists
// as something other than a folder, or cannot be created (and why).
void createFolders(const std::filesystem::path& p);

// The entries of folder `p`, sorted; throws clps::Error naming `p` when it cannot be listed.
std::vector<std::filesystem::path> listFolder(const std::filesystem::path& p);

}  // namespace clps::paths
