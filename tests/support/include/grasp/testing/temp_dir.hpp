#pragma once
// A per-test temporary directory and two one-line file helpers.
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace grasp::testing {

// A fresh directory under the system temp dir, removed at the end of the test.
class TempDir {
 public:
  TempDir() {
    std::string tmpl = (std::filesystem::temp_directory_path() / "grasp-test-XXXXXX").string();
    path_ = ::mkdtemp(tmpl.data());
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }

 private:
  std::filesystem::path path_;
};

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream in(p);
  std::string s;
  std::getline(in, s);
  return s;
}
inline void touch(const std::filesystem::path& p, const std::string& content = "") { std::ofstream(p) << content; }

}  // namespace grasp::testing
