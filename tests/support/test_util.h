// Helpers shared by the tests: where the shared corpus and the system python live, temp dirs,
// and running an independent Python reference script.
#pragma once

#include <filesystem>
#include <string>

namespace teach::test {

// Absolute path of a file under ../shared (the corpus is read in place, never copied).
std::filesystem::path shared_path(const std::string& rel);

// Absolute path of a file under the source tree.
std::filesystem::path source_path(const std::string& rel);

// A fresh empty directory, removed when the object dies.
class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::filesystem::path& path() const { return path_; }
  std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

 private:
  std::filesystem::path path_;
};

// Runs `TEACH_SYSTEM_PYTHON script args...` and returns its stdout; throws if it exits non-zero.
std::string run_python(const std::string& script_rel, const std::string& args = "");

// Runs a shell command, returns stdout; `status` receives the exit code.
std::string run_command(const std::string& cmd, int* status);

std::string read_text(const std::filesystem::path& p);
void write_text(const std::filesystem::path& p, const std::string& text);

}  // namespace teach::test
