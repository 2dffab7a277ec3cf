// Helpers of the jamlines-produce end-to-end tests: a temporary directory, running the
// built executable (waiting, or in the background for signals).
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

extern char** environ;

namespace jamlines::producer::testing {

namespace fs = std::filesystem;



inline const std::string kProduce = std::string(JAMLINES_BIN_DIR) + "/jamlines-produce";

/// A fresh directory per test, removed at the end.
class TempDir {
 public:
  TempDir() {
    path_ = fs::temp_directory_path() / ("jamlines_cli_" + std::to_string(::getpid()) + "_" + std::to_string(counter_++));
    fs::remove_all(path_);
    fs::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
  }
  std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  fs::path path_;
  static inline int counter_ = 0;
};

struct Result {
  int status = -1;
  std::string err;
};

/// Runs jamlines-produce with `args`, stdout discarded, stderr captured.
inline Result produce(const std::vector<std::string>& args, const std::string& err_file) {
  std::string cmd = kProduce;
  for (const auto& a : args) cmd += " '" + a + "'";
  cmd += " > /dev/null 2> '" + err_file + "'";
  Result r;
  const int rc = std::system(cmd.c_str());
  r.status = WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
  std::ifstream f(err_file);
  std::stringstream ss;
  ss << f.rdbuf();
  r.err = ss.str();
  return r;
}

inline pid_t spawn(const std::vector<std::string>& args, const std::string& err_file) {
  std::vector<std::string> all = {kProduce};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  const int rc = posix_spawn(&pid, kProduce.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  return rc == 0 ? pid : -1;
}

inline bool produce_available() { return fs::exists(kProduce); }


}  // namespace jamlines::producer::testing
