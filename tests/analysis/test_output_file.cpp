// test_output_file: the subcommands' one way to write a file (analysis/cli/output_file.hpp):
// never onto an input, whatever name reaches it (a symbolic or a hard link), and atomically
// (an old file survives a failed write untouched, no temporary file is left behind).
#include <gtest/gtest.h>
#include <stdlib.h>
#include <sys/resource.h>

#include <csignal>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>
#include <string>

#include "analysis/cli/output_file.hpp"
#include "formats/error.hpp"

namespace {

namespace fs = std::filesystem;
using jamlines::FormatError;
using jamlines::cli::refuse_overwriting_input;
using jamlines::cli::write_file_atomically;
using jamlines::cli::write_output;

class OutputFile : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string tmpl = (fs::temp_directory_path() / "jamlines-output-file-XXXXXX").string();
    ASSERT_NE(mkdtemp(tmpl.data()), nullptr);
    dir_ = tmpl;
  }
  void TearDown() override {
    std::error_code ec;
    fs::remove_all(dir_, ec);
  }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
    return path(name);
  }
  static std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }
  std::size_t files() const {
    std::size_t n = 0;
    for (const auto& e : fs::directory_iterator(dir_)) n += e.is_regular_file() || e.is_symlink();
    return n;
  }
  fs::path dir_;
};

TEST_F(OutputFile, RefusesEveryNameOfAnInput) {
  const std::string in = write("run.h5", "trajectory");
  fs::create_symlink(in, path("alias.h5"));
  fs::create_hard_link(in, path("hard.h5"));
  for (const std::string& out : {in, path("alias.h5"), path("hard.h5"), dir_.string() + "/./run.h5"}) {
    try {
      write_output("-o", out, {path("other.h5"), in}, [](std::ostream& o) { o << "series"; });
      ADD_FAILURE() << "no error for " << out;
    } catch (const std::invalid_argument& e) {
      const std::string m = e.what();
      EXPECT_NE(m.find("-o: '" + out + "' is the input file '" + in + "'"), std::string::npos) << m;
      EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    }
  }
  EXPECT_EQ(slurp(in), "trajectory");
  // A new file, or an existing one that is not an input, is fine.
  EXPECT_NO_THROW(refuse_overwriting_input("-o", path("new.tsv"), {in}));
  EXPECT_NO_THROW(refuse_overwriting_input("-o", write("old.tsv", "x"), {in}));
}

TEST_F(OutputFile, ReplacesAnOldFileAndLeavesNoTemporary) {
  const std::string out = write("series.tsv", "old content\n");
  write_file_atomically(out, [](std::ostream& o) { o << "new content\n"; });
  EXPECT_EQ(slurp(out), "new content\n");
  EXPECT_EQ(files(), 1u);
}

TEST_F(OutputFile, AFailedWriteKeepsTheOldFileAndLeavesNoTemporary) {
  const std::string out = write("series.tsv", "old content\n");
  EXPECT_THROW(write_file_atomically(out,
                                     [](std::ostream& o) {
                                       o << "half a file";
                                       throw std::runtime_error("frame 7 is broken");
                                     }),
               std::runtime_error);
  EXPECT_EQ(slurp(out), "old content\n");
  EXPECT_EQ(files(), 1u);
}

TEST_F(OutputFile, AMissingDirectoryNamesTheOutput) {
  const std::string out = path("missing/dir/series.tsv");
  try {
    write_file_atomically(out, [](std::ostream& o) { o << "x"; });
    FAIL() << "no error";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(out), std::string::npos) << e.what();
  }
  EXPECT_EQ(files(), 0u);
}

TEST_F(OutputFile, AFullDiskIsAnErrorAndKeepsTheOldFile) {
  // A file size limit stands for a full disk: writes past it fail with EFBIG.
  const std::string out = write("series.tsv", "old content\n");
  rlimit old{};
  ASSERT_EQ(getrlimit(RLIMIT_FSIZE, &old), 0);
  const auto handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old;
  small.rlim_cur = 4096;
  ASSERT_EQ(setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  try {
    write_file_atomically(out, [](std::ostream& o) { o << std::string(1 << 20, 'x'); });
  } catch (const FormatError& e) {
    message = e.what();
  }
  setrlimit(RLIMIT_FSIZE, &old);
  std::signal(SIGXFSZ, handler);
  EXPECT_NE(message.find(out), std::string::npos) << message;
  EXPECT_NE(message.find("write failed"), std::string::npos) << message;
  EXPECT_EQ(slurp(out), "old content\n");
  EXPECT_EQ(files(), 1u);
}

}  // namespace
