#pragma once
// Shared by the hardening tests: EXPECT_REFUSED(stmt, needle) expects `stmt` to throw
// std::invalid_argument with a one-line message containing `needle`.
#include <gtest/gtest.h>

#include <stdexcept>
#include <string>

#define EXPECT_REFUSED(stmt, needle)                                                   \
  do {                                                                                 \
    try {                                                                              \
      stmt;                                                                            \
      ADD_FAILURE() << "no exception from: " #stmt;                                    \
    } catch (const std::invalid_argument& e) {                                         \
      const std::string what = e.what();                                               \
      EXPECT_NE(what.find(needle), std::string::npos) << what;                         \
      EXPECT_EQ(what.find('\n'), std::string::npos) << what;                           \
    }                                                                                  \
  } while (false)
