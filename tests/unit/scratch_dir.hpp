#pragma once
// A GoogleTest fixture with a scratch folder of its own per test (removed
// afterwards), for tests that write and read real files.
#include <gtest/gtest.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <system_error>

namespace auvsurvey::test_support {

class ScratchDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("auvsurvey-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->test_suite_name() + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  // Writes `bytes` to a file in the scratch folder and returns its path.
  std::string file(const std::string& name, const std::string& bytes) {
    std::string p = (dir_ / name).string();
    std::ofstream(p, std::ios::binary) << bytes;
    return p;
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::filesystem::path dir_;
};

// A folder shared by one test program's cases, named `prefix` and the pid,
// removed when the program exits: the cases that share files between them
// leave nothing behind in the temporary folder.
inline std::filesystem::path process_scratch_dir(const std::string& prefix) {
  struct Folder {
    std::filesystem::path path;
    pid_t owner = ::getpid();
    // A forked child that exits normally must not remove its parent's files.
    ~Folder() {
      std::error_code ignored;
      if (::getpid() == owner) std::filesystem::remove_all(path, ignored);
    }
  };
  static std::map<std::string, Folder> folders;
  auto [it, made] = folders.try_emplace(prefix);
  if (made) it->second.path = std::filesystem::temp_directory_path() / (prefix + std::to_string(::getpid()));
  std::filesystem::create_directories(it->second.path);
  return it->second.path;
}

}  // namespace auvsurvey::test_support
