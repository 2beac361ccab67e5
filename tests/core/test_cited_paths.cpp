// Every repository path that the docs and the code's comments cite exists: a path under one of the
// repository's top-level folders (docs/method.md, src/nn/unet4d.cpp, ...), a public header by its
// include name (clps/nn/unet4d.hpp), or a source or header by its area-relative name
// (nn/ops_common.hpp: under src/ or include/clps/). Templates are not paths: a token followed or
// preceded by '<', '{' or '*' (kernels/<family>.cl, tests/nn/test_{a,b}.cpp, fuzz_*.cpp) and one
// with an upper-case placeholder segment (OBJECT, SUBSET) are skipped. Recorded outputs
// (docs/results-raw, docs/analysis-raw), dated measurement pages and binary fixtures are not scanned. A CMakeLists.txt names
// its sources relative to its own folder, so there a path may also be found beside the file.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;

namespace {

const fs::path kRoot = CLPS_SOURCE_DIR;
const std::vector<std::string> kTopFolders = {"docs",    "src",    "include", "kernels", "tests", "bench",
                                              "tools",   "scripts", "models",  "cmake",   "python"};
const std::vector<std::string> kAreas = {"nn", "ps", "runtime", "render", "train", "infer", "util", "cli"};
// Dated measurement pages are records of their day: what they cite existed then (finished runs'
// folders leave the tree), so they are not scanned either.
const std::vector<std::string> kNotScanned = {"docs/results-raw", "docs/analysis-raw", "tests/fixtures", "docs/measurements"};
const std::vector<std::string> kScannedExtensions = {".md", ".cpp", ".hpp", ".cl",    ".clh",
                                                     ".py", ".sh",  ".txt", ".cmake", ".toml"};
// Cited on purpose though they do not exist in the tree, each for a reason:
const std::set<std::string> kAllowed = {
    "kernels/broken.cl",    // test_runtime writes it into a temporary kernel folder
    "docs/analysis.md.tmp",  // scripts/analyse.sh's temporary before the rename
    "docs/results.md.tmp",   // scripts/results.sh's likewise
};

bool contains(const std::vector<std::string>& v, const std::string& s) {
  for (const auto& x : v)
    if (x == s) return true;
  return false;
}

std::vector<std::string> split(const std::string& s, char sep) {
  std::vector<std::string> parts;
  std::stringstream in(s);
  for (std::string p; std::getline(in, p, sep);) parts.push_back(p);
  return parts;
}

bool isPlaceholder(const std::string& segment) {
  if (segment.empty() || segment[0] < 'A' || segment[0] > 'Z') return false;
  for (char c : segment)
    if (!((c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '-')) return false;
  return true;
}

bool endsWith(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() && s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

// The places a cited token may name, or none when it is no repository path.
std::vector<fs::path> candidates(const std::string& token) {
  const auto parts = split(token, '/');
  if (parts.size() < 2 || parts[1].empty()) return {};
  for (const auto& p : parts)
    if (isPlaceholder(p)) return {};
  if (contains(kTopFolders, parts[0])) return {kRoot / token};
  if (parts[0] == "clps" && parts.size() > 2 && contains(kAreas, parts[1])) return {kRoot / "include" / token};
  if (contains(kAreas, parts[0]) && (endsWith(token, ".hpp") || endsWith(token, ".cpp")))
    return {kRoot / "src" / token, kRoot / "include" / "clps" / token};
  return {};
}

bool isTokenChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' || c == '.' ||
         c == '/' || c == '-';
}
bool isTemplateMark(char c) { return c == '<' || c == '{' || c == '*'; }

// "path (cited in file)" for every cited path of `text` that does not exist (`file` relative to the
// repository's root).
void checkText(const std::string& text, const std::string& file, std::vector<std::string>& missing) {
  const bool relativeToFile = fs::path(file).filename() == "CMakeLists.txt";
  for (size_t i = 0; i < text.size();) {
    if (!isTokenChar(text[i])) {
      ++i;
      continue;
    }
    size_t end = i;
    while (end < text.size() && isTokenChar(text[end])) ++end;
    const bool templated = (i > 0 && isTemplateMark(text[i - 1])) || (end < text.size() && isTemplateMark(text[end]));
    std::string token = text.substr(i, end - i);
    i = end;
    while (!token.empty() && token.back() == '.') token.pop_back();  // end of a sentence
    if (templated || token.empty() || token[0] == '/' || token[0] == '.' || kAllowed.count(token)) continue;
    auto places = candidates(token);
    if (places.empty()) continue;
    if (relativeToFile) places.push_back(kRoot / fs::path(file).parent_path() / token);
    bool found = false;
    for (const auto& p : places) found = found || fs::exists(p);
    if (!found) missing.push_back(token + " (cited in " + file + ")");
  }
}

std::vector<fs::path> scannedFiles() {
  std::vector<fs::path> files = {kRoot / "README.md", kRoot / "CMakeLists.txt"};
  for (const auto& top : kTopFolders) {
    if (!fs::is_directory(kRoot / top)) continue;
    for (auto it = fs::recursive_directory_iterator(kRoot / top); it != fs::recursive_directory_iterator(); ++it) {
      const std::string rel = fs::relative(it->path(), kRoot).generic_string();
      if (it->is_directory() && contains(kNotScanned, rel)) {
        it.disable_recursion_pending();
        continue;
      }
      if (it->is_regular_file() && contains(kScannedExtensions, it->path().extension().string()))
        files.push_back(it->path());
    }
  }
  return files;
}

}  // namespace

TEST(CitedPaths, EveryRepositoryPathCitedInDocsAndCommentsExists) {
  std::vector<std::string> missing;
  const auto files = scannedFiles();
  ASSERT_GT(files.size(), 100u) << "the scan found almost nothing under " << kRoot;
  for (const auto& f : files) {
    std::ifstream in(f, std::ios::binary);
    std::ostringstream text;
    text << in.rdbuf();
    checkText(text.str(), fs::relative(f, kRoot).generic_string(), missing);
  }
  std::string list;
  for (const auto& m : missing) list += "\n  " + m;
  EXPECT_TRUE(missing.empty()) << missing.size() << " cited paths do not exist:" << list;
}

// The scan itself: it finds what it must and skips templates and placeholders.
TEST(CitedPaths, TheScanFlagsMissingPathsAndSkipsTemplates) {
  std::vector<std::string> missing;
  checkText("see docs/method.md, src/nn/unet4d.cpp and clps/nn/unet4d.hpp.", "a", missing);
  EXPECT_TRUE(missing.empty());
  checkText("kernels/<family>.cl tests/nn/test_{a,b}.cpp tests/fuzz/fuzz_*.cpp docs/x/OBJECT/y", "b", missing);
  EXPECT_TRUE(missing.empty());
  checkText("docs/" "no-such-page.md and nn/" "no_such_header.hpp", "c", missing);
  ASSERT_EQ(missing.size(), 2u);
  EXPECT_EQ(missing[0], "docs/" "no-such-page.md (cited in c)");
  // Beside a CMakeLists.txt (python/src/module.cpp), not beside another file.
  checkText("src/" "module.cpp", "python/CMakeLists.txt", missing);
  EXPECT_EQ(missing.size(), 2u);
  checkText("src/" "module.cpp", "python/" "README.md", missing);
  EXPECT_EQ(missing.size(), 3u);
}
