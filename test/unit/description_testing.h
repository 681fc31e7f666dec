// Test helpers shared by the model description and network tests: the
// fixtures' folder, and descriptions written to the test temp dir with one
// line of a fixture changed.
#pragma once

#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>

namespace centerpose_track {

inline const std::string kData = std::string(CPT_SOURCE_DIR) + "/test/data/";

inline std::string readText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// Writes `text` to a fresh file in the test temp dir and returns its path.
inline std::string writeTemp(const std::string& name, const std::string& text) {
  const std::string path = ::testing::TempDir() + "cpt_onnx_test_" + name;
  std::ofstream(path) << text;
  return path;
}

// The fixture description with one line replaced (or removed when `replacement` is empty).
inline std::string mutated(const std::string& fixture, const std::string& key, const std::string& replacement) {
  std::istringstream in(readText(kData + fixture + ".yaml"));
  std::string out, line;
  bool found = false;
  while (std::getline(in, line)) {
    if (line.rfind(key + ":", 0) == 0) {
      found = true;
      if (!replacement.empty()) out += replacement + "\n";
    } else {
      out += line + "\n";
    }
  }
  EXPECT_TRUE(found) << key;
  return out;
}

inline void expectContains(const std::string& text, const std::string& part) {
  EXPECT_NE(text.find(part), std::string::npos) << "'" << part << "' not in: " << text;
}

}  // namespace centerpose_track
