// The checking macro and error types of the runtime layer.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "clps/runtime/error.hpp"
#include "clps/util/atomic_file.hpp"

using namespace clps;

TEST(Errors, CheckThrowsWithCallTextNameFileAndLine) {
  try {
    CLPS_CHECK(static_cast<cl_int>(CL_OUT_OF_RESOURCES));
    FAIL();
  } catch (const cl::Error& e) {
    EXPECT_EQ(e.code(), CL_OUT_OF_RESOURCES);
    const std::string msg = e.what();
    EXPECT_NE(msg.find("CL_OUT_OF_RESOURCES"), std::string::npos) << msg;
    EXPECT_NE(msg.find("static_cast<cl_int>"), std::string::npos) << msg;  // the call's text
    EXPECT_NE(msg.find("test_errors.cpp"), std::string::npos) << msg;
    EXPECT_GT(e.line(), 0);
  }
  EXPECT_NO_THROW(CLPS_CHECK(CL_SUCCESS));
}

TEST(Errors, EveryStandardCodeHasAName) {
  for (cl_int code = 0; code >= -19; --code) EXPECT_EQ(cl::errorName(code).rfind("CL_", 0), 0u) << code;
  for (cl_int code = -30; code >= -68; --code) EXPECT_EQ(cl::errorName(code).find("UNKNOWN"), std::string::npos) << code;
  EXPECT_EQ(cl::errorName(-12345), "CL_UNKNOWN_ERROR(-12345)");
}

TEST(AtomicFile, WriterFailureLeavesNothingBehind) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("clps-atomic-" + std::to_string(getpid()));
  fs::create_directories(dir);
  const fs::path target = dir / "out.txt";
  writeFileAtomically(target, std::string("old"));
  EXPECT_THROW(writeFileAtomically(target,
                                   [](const fs::path& tmp) {
                                     std::ofstream(tmp) << "half";
                                     throw clps::Error("disk full");
                                   }),
               clps::Error);
  std::ifstream in(target);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "old");
  EXPECT_EQ(std::distance(fs::directory_iterator(dir), fs::directory_iterator{}), 1);  // no temporary left
  fs::remove_all(dir);
}
