// Helpers shared by the test suites.
#pragma once

#include <gtest/gtest.h>

#include <fstream>
#include <string>
#include <vector>

#include "io.h"

namespace aq::test {

/// Path of a real model in ../shared/models, or "" (and the test should skip) when absent.
inline std::string sharedModel(const std::string& file) {
  const std::string path = std::string(AQ_SHARED_MODELS) + "/" + file;
  std::ifstream probe(path);
  return probe ? path : std::string();
}

inline std::vector<uint8_t> bytesOf(const std::string& text) {
  return std::vector<uint8_t>(text.begin(), text.end());
}

}  // namespace aq::test

/// Skips the current test when ../shared/models/FILE is absent; sets `var` to its path.
#define AQ_REQUIRE_SHARED_MODEL(var, file)                                                 \
  const std::string var = ::aq::test::sharedModel(file);                                   \
  if (var.empty()) GTEST_SKIP() << "../shared/models/" << file << " absent: skipping test"
