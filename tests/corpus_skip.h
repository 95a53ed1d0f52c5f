// Tests that read the shared corpus (../shared/corpus beside the repository) skip when it is absent, so a checkout
// without it still builds and tests; but CI must not pass silently without it: when the CI environment variable
// is set (to anything but an empty string), a missing corpus file fails the test instead.
#pragma once
#include <gtest/gtest.h>

#include <cstdlib>
#include <sstream>
#include <string>

// In a test body, SetUp() or a void helper, in place of GTEST_SKIP() << message.
#define TDCT_SKIP_WITHOUT_CORPUS(message)                                                        \
  do {                                                                                           \
    std::ostringstream tdct_reason_;                                                             \
    tdct_reason_ << message;                                                                     \
    const char* tdct_ci_ = std::getenv("CI");                                                    \
    if (tdct_ci_ && *tdct_ci_) GTEST_FAIL() << "CI is set, so the shared corpus is required: " << tdct_reason_.str(); \
    GTEST_SKIP() << tdct_reason_.str();                                                          \
  } while (0)
