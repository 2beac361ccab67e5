// Bad input, bad output paths and bad options against clps-infer, clps-eval and
// clps-render, each a clear error with exit 2 (or a correct result), nothing half-written or
// stale. The objects are real files: a rendered DiLiGenT-layout sphere (clps-render scene) and the
// generic-layout Lambertian sphere of tests/support. Every case would have failed before the fix.
#include <gtest/gtest.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>

#include "support/files.hpp"
#include "support/run_tool.hpp"

using clps::testing::readFile;
using clps::testing::runTool;
namespace fs = std::filesystem;

namespace {

fs::path tempDir(const std::string& tag) { return clps::testing::freshTempDir("bad17-" + tag); }

// A 32 x 32 sphere in the DiLiGenT layout with an uncompressed Normal_gt.mat, rendered once and
// copied for each case.
fs::path renderedSphere(const fs::path& dir) {
  static const fs::path master = [] {
    const fs::path d = clps::testing::freshTempDir("bad17-master", false);
    const auto r = runTool("clps-render", "scene " + d.string() + " --size 32 --lights 12 --shape sphere --seed 2");
    EXPECT_EQ(r.exitCode, 0) << r.output;
    return d;
  }();
  fs::create_directories(dir.parent_path());
  fs::copy(master, dir, fs::copy_options::recursive);
  return dir;
}

std::string quoted(const fs::path& p) { return "'" + p.string() + "'"; }

void expectBadInput(const clps::testing::ToolResult& r, const std::string& expect) {
  EXPECT_EQ(r.exitCode, 2) << r.output;
  EXPECT_NE(r.err.find(expect), std::string::npos) << "expected \"" << expect << "\" in:\n" << r.output;
  EXPECT_EQ(r.err.find("internal error"), std::string::npos) << r.output;
}

size_t filesIn(const fs::path& d) {
  size_t n = 0;
  std::error_code ec;
  for (fs::directory_iterator it(d, ec), end; !ec && it != end; it.increment(ec)) ++n;
  return n;
}

}  // namespace

// A truncated Normal_gt.mat (half of an uncompressed one) and a valid one that is
// zero everywhere were scored (39.58 deg from uninitialised memory; "0.00 deg (0 pixels)").
TEST(BadInputs, TruncatedOrAllZeroGroundTruthIsRefused) {
  const fs::path tmp = tempDir("mat");
  const fs::path cut = renderedSphere(tmp / "cut");
  fs::resize_file(cut / "Normal_gt.mat", fs::file_size(cut / "Normal_gt.mat") / 2);
  expectBadInput(runTool("clps-infer", cut.string() + " -o " + (tmp / "o1").string()), "truncated MAT file");
  EXPECT_FALSE(fs::exists(tmp / "o1"));

  // The uncompressed double data ends the file: zeroing its last H*W*3*8 bytes keeps a valid file.
  const fs::path zero = renderedSphere(tmp / "zero");
  {
    std::fstream f(zero / "Normal_gt.mat", std::ios::in | std::ios::out | std::ios::binary);
    const size_t bytes = 32 * 32 * 3 * 8, size = fs::file_size(zero / "Normal_gt.mat");
    f.seekp(static_cast<std::streamoff>(size - bytes));
    const std::string zeros(bytes, '\0');
    f.write(zeros.data(), static_cast<std::streamsize>(bytes));
  }
  expectBadInput(runTool("clps-infer", zero.string() + " -o " + (tmp / "o2").string()), "zero at every pixel of the mask");
  fs::create_directories(tmp / "root");
  fs::rename(zero, tmp / "root" / "zero");
  expectBadInput(runTool("clps-eval", (tmp / "root").string()), "zero at every pixel of the mask");

  // The ball's compressed file cut at 116,000 bytes gave "mean 0.00 deg (0 pixels)".
  const char* env = std::getenv("CLPS_DILIGENT_DIR");
  const fs::path ball = (env && *env ? fs::path(env) : fs::path(CLPS_SOURCE_DIR) / ".." / "shared" / "data" / "diligent") / "ballPNG";
  if (fs::exists(ball / "Normal_gt.mat")) {
    fs::create_directories(tmp / "ball");
    for (const auto& e : fs::directory_iterator(ball)) fs::create_symlink(fs::absolute(e.path()), tmp / "ball" / e.path().filename());
    fs::remove(tmp / "ball" / "Normal_gt.mat");
    fs::copy_file(ball / "Normal_gt.mat", tmp / "ball" / "Normal_gt.mat");
    fs::resize_file(tmp / "ball" / "Normal_gt.mat", 116000);
    expectBadInput(runTool("clps-infer", (tmp / "ball").string() + " -o " + (tmp / "o3").string()), "truncated MAT file");
  }
  fs::remove_all(tmp);
}

// -m robust with coplanar lights gave every normal zero, exit 0 (lstsq refused).
// A denormal intensity (1e-40) made 1/L overflow: every normal zero, exit 0.
TEST(BadInputs, CoplanarLightsAndDenormalIntensitiesAreRefused) {
  const fs::path tmp = tempDir("lights");
  const fs::path flat = clps::testing::writeLambertianSphere(tmp / "flat");
  {
    std::istringstream in(readFile(flat / "lights.txt"));
    std::string line, out;
    while (std::getline(in, line)) out += line.substr(0, line.find(' ')) + " 0.3 0.2 0.9\n";  // one direction
    std::ofstream(flat / "lights.txt") << out;
  }
  for (const char* m : {"lstsq", "robust"})
    expectBadInput(runTool("clps-infer", flat.string() + " -o " + (tmp / "o").string() + " -m " + m), "coplanar");
  EXPECT_FALSE(fs::exists(tmp / "o"));

  const fs::path dim = clps::testing::writeLambertianSphere(tmp / "dim");
  std::string s = readFile(dim / "lights.txt");
  s.insert(s.find('\n'), " 1e-40 1e-40 1e-40");
  std::ofstream(dim / "lights.txt") << s;
  expectBadInput(runTool("clps-infer", dim.string() + " -o " + (tmp / "o").string()), "lights.txt:1: light intensity 9.99995e-41 is below 1e-30");
  fs::remove_all(tmp);
}

// A FIFO as light_directions.txt or Normal_gt.mat hung forever; filenames.txt linked to
// /dev/zero read until memory ran out. A folder as light_directions.txt said "no
// entries", a folder or zero-byte Normal_gt.mat "no variable Normal_gt".
TEST(BadInputs, NonRegularFilesAreNamedForWhatTheyAre) {
  const fs::path tmp = tempDir("fifo");
  struct Case {
    std::string name, file, expect;
    std::function<void(const fs::path&)> make;
  };
  const std::vector<Case> cases = {
      {"fifo-lights", "light_directions.txt", "light_directions.txt: cannot read (a FIFO)",
       [](const fs::path& f) { ASSERT_EQ(mkfifo(f.c_str(), 0600), 0); }},
      {"fifo-gt", "Normal_gt.mat", "Normal_gt.mat: cannot read (a FIFO)", [](const fs::path& f) { ASSERT_EQ(mkfifo(f.c_str(), 0600), 0); }},
      {"zero-names", "filenames.txt", "filenames.txt: cannot read (a character device)",
       [](const fs::path& f) { fs::create_symlink("/dev/zero", f); }},
      {"folder-lights", "light_directions.txt", "light_directions.txt: cannot read (a folder)",
       [](const fs::path& f) { fs::create_directory(f); }},
      {"folder-gt", "Normal_gt.mat", "Normal_gt.mat: cannot read (a folder)", [](const fs::path& f) { fs::create_directory(f); }},
      {"empty-gt", "Normal_gt.mat", "Normal_gt.mat: not a MAT file (0 bytes", [](const fs::path& f) { std::ofstream{f}; }},
  };
  for (const auto& c : cases) {
    SCOPED_TRACE(c.name);
    const fs::path in = renderedSphere(tmp / c.name);
    fs::remove(in / c.file);
    c.make(in / c.file);
    // `timeout`: before the fix a FIFO blocked the tool for good.
    expectBadInput(runTool("clps-infer", in.string() + " -o " + (tmp / "out").string(), "timeout 60 "), c.expect);
    EXPECT_FALSE(fs::exists(tmp / "out"));
  }
  fs::remove_all(tmp);
}

// Output and path problems ended as "internal error: filesystem error", exit 1.
TEST(BadInputs, PathProblemsAreBadInputNamingThePath) {
  const fs::path tmp = tempDir("paths");
  const fs::path in = renderedSphere(tmp / "in");
  std::ofstream(tmp / "file") << "x";
  fs::create_symlink(tmp / "loop", tmp / "loop");  // a symlink loop
  const std::string inArg = in.string() + " -o ";
  expectBadInput(runTool("clps-infer", inArg + "/proc/clps-out"), "/proc/clps-out");
  expectBadInput(runTool("clps-infer", inArg + "/sys/clps-out"), "/sys/clps-out");
  expectBadInput(runTool("clps-infer", inArg + (tmp / "file" / "sub").string()), "file/sub");
  expectBadInput(runTool("clps-infer", inArg + "''"), "empty path");
  expectBadInput(runTool("clps-infer", inArg + (tmp / "loop").string()), "loop");
  expectBadInput(runTool("clps-infer", (tmp / "loop").string() + " -o " + (tmp / "o").string()), "loop");
  const fs::path maskLoop = renderedSphere(tmp / "mask-loop");
  fs::remove(maskLoop / "mask.png");
  fs::create_symlink(maskLoop / "mask.png", maskLoop / "mask.png");
  expectBadInput(runTool("clps-infer", maskLoop.string() + " -o " + (tmp / "o").string()), "mask.png");
  const fs::path gtLoop = renderedSphere(tmp / "gt-loop");
  fs::remove(gtLoop / "Normal_gt.mat");
  fs::create_symlink(gtLoop / "Normal_gt.mat", gtLoop / "Normal_gt.mat");
  expectBadInput(runTool("clps-infer", gtLoop.string() + " -o " + (tmp / "o").string()), "Normal_gt.mat");
  fs::create_directories(tmp / "root");
  fs::rename(renderedSphere(tmp / "obj"), tmp / "root" / "obj");
  expectBadInput(runTool("clps-eval", (tmp / "root").string() + " -o /proc/clps-eval-out"), "/proc/clps-eval-out");
  expectBadInput(runTool("clps-eval", (tmp / "root").string() + " -o " + (tmp / "file" / "sub").string()), "file/sub");
  expectBadInput(runTool("clps-render", "scene /proc/clps-scene --size 16 --lights 3"), "/proc/clps-scene");
  expectBadInput(runTool("clps-render", "scene " + (tmp / "file" / "scene").string() + " --size 16 --lights 3"), "file");
  EXPECT_FALSE(fs::exists(tmp / "o"));
  fs::remove_all(tmp);
}

// A folder name that is not UTF-8 made the JSON dump throw after four outputs were
// written (no stats.json, exit 1); clps-eval wrote eval.csv and died before eval.json.
TEST(BadInputs, NamesThatAreNotUtf8AreWrittenSafely) {
  const fs::path tmp = tempDir("utf8");
  const std::string name = "obj\xff\xfe";
  const fs::path in = renderedSphere(tmp / "root" / name);
  const auto r = runTool("clps-infer", quoted(in) + " -o " + (tmp / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const auto j = nlohmann::json::parse(readFile(tmp / "out" / "stats.json"));
  EXPECT_EQ(j["object"].get<std::string>(), "obj\xEF\xBF\xBD\xEF\xBF\xBD");  // U+FFFD twice
  EXPECT_EQ(filesIn(tmp / "out"), 5u);
  const auto e = runTool("clps-eval", (tmp / "root").string() + " -o " + (tmp / "eval").string());
  ASSERT_EQ(e.exitCode, 0) << e.output;
  EXPECT_NO_THROW(nlohmann::json::parse(readFile(tmp / "eval" / "eval.json")));
  EXPECT_NE(readFile(tmp / "eval" / "eval.csv").find(name), std::string::npos);
  fs::remove_all(tmp);
}

// clps-render: --size 200000 ended in std::bad_alloc.
// --min-intensity above --max-intensity and --cap -10 were accepted.
// Range errors exited 105 with "Value 0 not in range 0.000000 to 1797693..."; "eight"
// was "not in range". --error-max nan passed and failed after three outputs.
TEST(BadInputs, OptionValuesOutOfRangeExitTwoNamingTheOption) {
  const fs::path tmp = tempDir("options");
  const fs::path in = renderedSphere(tmp / "in");
  const std::string o = " -o " + (tmp / "out").string();
  expectBadInput(runTool("clps-render", "scene " + (tmp / "s").string() + " --size 200000"), "--size: must be an integer from 8 to 4096, got 200000");
  expectBadInput(runTool("clps-render", "scene " + (tmp / "s").string() + " --min-intensity 2 --max-intensity 1"),
                 "--min-intensity 2.000000 is above --max-intensity 1.000000");
  expectBadInput(runTool("clps-render", "scene " + (tmp / "s").string() + " --cap -10"), "--cap: must be a number in (0, 90], got -10");
  expectBadInput(runTool("clps-infer", in.string() + o + " --error-max nan"), "--error-max: must be a positive number, got nan");
  expectBadInput(runTool("clps-infer", in.string() + o + " --drop-first -1"), "--drop-first: must be an integer >= 0, got -1");
  expectBadInput(runTool("clps-infer", in.string() + o + " --tile 0"), "--tile: must be an integer from 1 to 4096, got 0");
  expectBadInput(runTool("clps-infer", in.string() + o + " --k-test eight"), "--k-test: not a number: 'eight'");
  expectBadInput(runTool("clps-eval", (tmp / "root").string() + " --eval-stride 0"), "--eval-stride: must be a positive integer, got 0");
  const auto unknown = runTool("clps-infer", in.string() + o + " --no-such-option");
  EXPECT_EQ(unknown.exitCode, 2) << unknown.output;  // a usage error, as app.hpp says
  EXPECT_EQ(runTool("clps-infer", "--help").exitCode, 0);
  EXPECT_FALSE(fs::exists(tmp / "out"));
  EXPECT_FALSE(fs::exists(tmp / "s"));
  fs::remove_all(tmp);
}

// A rerun into the same folder left the earlier run's error.png and stats.json beside
// the new normals (after --no-gt).
TEST(BadInputs, ARerunLeavesNoStaleOutputs) {
  const fs::path tmp = tempDir("stale");
  const fs::path in = renderedSphere(tmp / "in"), out = tmp / "out";
  ASSERT_EQ(runTool("clps-infer", in.string() + " -o " + out.string()).exitCode, 0);
  ASSERT_TRUE(fs::exists(out / "stats.json") && fs::exists(out / "error.png"));
  std::ofstream(out / "notes.txt") << "the user's";
  const auto r = runTool("clps-infer", in.string() + " -o " + out.string() + " -m robust --no-gt");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_FALSE(fs::exists(out / "stats.json"));
  EXPECT_FALSE(fs::exists(out / "error.png"));
  EXPECT_TRUE(fs::exists(out / "normal.npy"));
  EXPECT_EQ(readFile(out / "notes.txt"), "the user's");  // only the tool's own names are removed
  fs::remove_all(tmp);
}

// eval.csv did not quote object names: a folder named `ob,j "quoted"` shifted the columns.
TEST(BadInputs, EvalCsvQuotesObjectNames) {
  const fs::path tmp = tempDir("csv");
  renderedSphere(tmp / "root" / "ob,j \"quoted\"");
  const auto r = runTool("clps-eval", (tmp / "root").string() + " -o " + (tmp / "out").string());
  ASSERT_EQ(r.exitCode, 0) << r.output;
  const std::string csv = readFile(tmp / "out" / "eval.csv");
  EXPECT_NE(csv.find("\n\"ob,j \"\"quoted\"\"\",12,"), std::string::npos) << csv;
  fs::remove_all(tmp);
}

// SIGTERM during a write left a hidden .tmp-<pid>-...-normal.npy. The temporary is
// removed on SIGINT and SIGTERM: a tool writing a large output is stopped while it writes.
TEST(BadInputs, SigtermDuringAWriteLeavesNoTemporaryFile) {
  const fs::path tmp = tempDir("signal");
  // 1000 x 1000 generic-layout object, 3 lights: the outputs take a while to write.
  fs::create_directories(tmp / "big");
  std::string lights;
  const char* dirs[3] = {"0.3 0 0.954", "0 0.3 0.954", "-0.3 -0.3 0.906"};
  for (int j = 0; j < 3; ++j) {
    const std::string f = "i" + std::to_string(j) + ".pgm";
    clps::testing::writePgm16(tmp / "big" / f, 1000, 1000, std::vector<double>(1000 * 1000, 0.2 + 0.1 * j));
    lights += f + " " + dirs[j] + "\n";
  }
  std::ofstream(tmp / "big" / "lights.txt") << lights;
  bool sawTemporary = false;
  for (int attempt = 0; attempt < 20 && !sawTemporary; ++attempt) {
    fs::remove_all(tmp / "out");
    const pid_t pid = fork();
    ASSERT_GE(pid, 0);
    if (pid == 0) {
      const std::string tool = clps::testing::toolPath("clps-infer");
      execl(tool.c_str(), tool.c_str(), (tmp / "big").c_str(), "-o", (tmp / "out").c_str(), static_cast<char*>(nullptr));
      _exit(127);
    }
    // Wait until a temporary file appears, then stop the tool.
    for (int i = 0; i < 20000 && !sawTemporary; ++i) {
      std::error_code ec;
      for (fs::directory_iterator it(tmp / "out", ec), end; !ec && it != end; it.increment(ec))
        sawTemporary |= it->path().filename().string().rfind(".tmp-", 0) == 0;
      if (!sawTemporary) usleep(500);
    }
    kill(pid, SIGTERM);
    int status = 0;
    waitpid(pid, &status, 0);
    if (sawTemporary) {
      EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGTERM) << "status " << status;
    }
  }
  ASSERT_TRUE(sawTemporary) << "never caught the tool writing";
  std::error_code ec;
  for (fs::directory_iterator it(tmp / "out", ec), end; !ec && it != end; it.increment(ec))
    EXPECT_NE(it->path().filename().string().rfind(".tmp-", 0), 0u) << "left behind: " << it->path();
  fs::remove_all(tmp);
}
