// What a test expects of a refusal: f() throws clps::Error (or an error type derived from it)
// whose message contains every fragment. No error fails the test; so does each missing fragment,
// with the message it is missing from.
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>
#include <vector>

#include "clps/runtime/error.hpp"

namespace clps::testing {

inline void expectErrorContaining(const std::function<void()>& f, const std::vector<std::string>& fragments) {
  try {
    f();
    ADD_FAILURE() << "no error; expected one mentioning \"" << (fragments.empty() ? "" : fragments.front()) << "\"";
  } catch (const clps::Error& e) {
    const std::string what = e.what();
    for (const auto& p : fragments)
      EXPECT_NE(what.find(p), std::string::npos) << "missing \"" << p << "\" in: " << what;
  }
}

}  // namespace clps::testing
