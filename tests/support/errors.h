// The one-line teach::Error a call throws (a test failure if it throws none or a multi-line one).
#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "teach/core/error.h"

namespace teach::test {

inline std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    std::string m = e.what();
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    return m;
  }
  ADD_FAILURE() << "no teach::Error";
  return "";
}

// The call throws a one-line teach::Error that contains `needle`.
inline void expect_error_with(const std::function<void()>& f, const std::string& needle) {
  const std::string m = error_of(f);
  EXPECT_NE(m.find(needle), std::string::npos) << m;
}

}  // namespace teach::test
