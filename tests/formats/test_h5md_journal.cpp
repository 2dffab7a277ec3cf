// The journaling file driver (formats/journal_driver.hpp): a metadata write torn by a
// kill is repaired from the journal, for readers (in memory) and for a resuming writer
// (in the file). The tear is made deterministic: a forked child journals and writes a
// chunk-index block through the driver, damages the block in place as a SIGKILL mid-write
// would, and dies without closing.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <limits>
#include <string>
#include <vector>

#include <hdf5.h>

#include "formats/error.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/h5md_writer.hpp"
#include "formats/journal_driver.hpp"
#include "test_h5md_util.hpp"

namespace jamlines {
namespace {

using test::make_frame;
using test::make_run;
using test::TempDir;

constexpr std::size_t kParticles = 40;
constexpr std::size_t kFrames = 300;  // enough for the chunk index to have data blocks

std::vector<char> bytes_of(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

void write_file(const std::string& path) {
  H5mdWriterOptions opt;
  opt.overwrite = true;
  H5mdWriter w(path, make_run(25, 15), opt);
  for (std::size_t k = 0; k < kFrames; ++k) w.append(make_frame(k, kParticles));
}

/// Offset of the last extensible-array data block ("EADB", a chunk index's block).
std::size_t last_index_block(const std::vector<char>& file) {
  const std::string sig = "EADB";
  const auto it = std::find_end(file.begin(), file.end(), sig.begin(), sig.end());
  return it == file.end() ? 0 : static_cast<std::size_t>(it - file.begin());
}

/// Reads every frame; the first failure's message, "" when all read back bit-exact.
std::string read_all(const std::string& path) {
  try {
    H5mdReader r(path);
    if (r.frame_count() != kFrames) return "frame count " + std::to_string(r.frame_count());
    for (std::size_t k = 0; k < kFrames; ++k) {
      const Frame got = r.read_frame(k);
      const Frame want = make_frame(k, kParticles);
      if (got.position != want.position || got.velocity != want.velocity || got.step != want.step)
        return "frame " + std::to_string(k) + " differs";
    }
    return "";
  } catch (const FormatError& e) {
    return e.what();
  }
}

enum class Journal { Intact, TornRecord };

/// In a child: rewrites `size` bytes at `addr` (the same bytes) through the journaling
/// driver, so that the journal holds them; then zeroes part of them in the file and dies
/// without closing, as a writer killed during that write would leave it.
void journaled_torn_write(const std::string& path, std::size_t addr, std::size_t size, Journal journal) {
  const std::vector<char> file = bytes_of(path);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);
    const hid_t fapl = H5Pcreate(H5P_FILE_ACCESS);
    if (!hdf5::use_journal_driver(fapl)) _exit(2);
    H5FD_t* f = H5FDopen(path.c_str(), H5F_ACC_RDWR, fapl, static_cast<haddr_t>(std::numeric_limits<off_t>::max()));
    if (f == nullptr || H5FDset_eoa(f, H5FD_MEM_OHDR, file.size()) < 0 ||
        H5FDwrite(f, H5FD_MEM_OHDR, H5P_DEFAULT, addr, size, file.data() + addr) < 0)
      _exit(3);
    const int fd = open(path.c_str(), O_WRONLY);
    const std::vector<char> zeros(32, 0);  // inside the block's header and first entries
    if (fd < 0 || pwrite(fd, zeros.data(), zeros.size(), static_cast<off_t>(addr + 12)) != static_cast<ssize_t>(zeros.size()))
      _exit(4);
    if (journal == Journal::TornRecord) {
      // The record's last byte flipped: as if the kill had come during the journal write.
      const int jfd = open(hdf5::journal_path(path).c_str(), O_RDWR);
      const off_t end = lseek(jfd, 0, SEEK_END);
      char c = 0;
      if (jfd < 0 || pread(jfd, &c, 1, end - 1) != 1) _exit(5);
      c = static_cast<char>(c ^ 0x5a);
      if (pwrite(jfd, &c, 1, end - 1) != 1) _exit(5);
    }
    _exit(0);  // no close: the journal stays, as after a kill
  }
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "child failed with status " << WEXITSTATUS(status);
}

struct TornIndex : ::testing::Test {
  TempDir tmp;
  std::string path = tmp.file("torn.h5");
  std::vector<char> intact;
  std::size_t addr = 0;
  std::size_t size = 0;

  void SetUp() override {
    write_file(path);
    ASSERT_EQ(read_all(path), "");
    ASSERT_FALSE(std::filesystem::exists(hdf5::journal_path(path))) << "a clean close removes the journal";
    intact = bytes_of(path);
    addr = last_index_block(intact);
    ASSERT_GT(addr, 0u) << "no chunk-index data block in the file";
    size = 64;  // a data block has at least 16 entries of 8 bytes
  }
  /// The damage is real: without its journal the file does not read back.
  void expect_damaged() {
    const std::string j = hdf5::journal_path(path);
    std::filesystem::rename(j, j + ".aside");
    EXPECT_NE(read_all(path), "") << "the zeroed block did not damage the file";
    std::filesystem::rename(j + ".aside", j);
  }
};

TEST_F(TornIndex, ReaderOverlaysTheJournalWithoutChangingTheFile) {
  journaled_torn_write(path, addr, size, Journal::Intact);
  expect_damaged();
  EXPECT_EQ(read_all(path), "");
  EXPECT_NE(bytes_of(path), intact) << "a reader must not write the file";
  // The reader says that it applied a journal (other tools would see the damage).
  const H5mdReader r(path);
  const auto& w = r.warnings();
  EXPECT_TRUE(std::any_of(w.begin(), w.end(), [&](const std::string& m) {
    return m.find("1 metadata writes in " + hdf5::journal_path(path)) != std::string::npos;
  })) << (w.empty() ? "no warning" : w.back());
}

TEST_F(TornIndex, ReopenReplaysTheJournalIntoTheFile) {
  journaled_torn_write(path, addr, size, Journal::Intact);
  expect_damaged();
  {
    auto w = H5mdWriter::reopen(path, kFrames);
    w->append(make_frame(kFrames, kParticles));
  }
  EXPECT_FALSE(std::filesystem::exists(hdf5::journal_path(path)));
  H5mdReader r(path);
  EXPECT_TRUE(r.warnings().empty()) << r.warnings().front();
  ASSERT_EQ(r.frame_count(), kFrames + 1);
  for (std::size_t k = 0; k <= kFrames; ++k)
    ASSERT_EQ(r.read_frame(k).position, make_frame(k, kParticles).position) << "frame " << k;
}

TEST_F(TornIndex, TornRecordIsIgnored) {
  // A record that fails its CRC was being written when the writer died, so its in-place
  // write had not begun; here the file was damaged anyway, so the damage must show.
  journaled_torn_write(path, addr, size, Journal::TornRecord);
  const std::string err = read_all(path);
  EXPECT_NE(err, "");
  EXPECT_NE(err.find(path), std::string::npos) << err;
}

TEST_F(TornIndex, JournalOfAnotherFileIsIgnored) {
  journaled_torn_write(path, addr, size, Journal::Intact);
  // The same bytes under a new inode (as reopen's truncated copy renamed over the file).
  const std::string copy = tmp.file("copy.h5");
  std::filesystem::copy_file(path, copy);
  std::filesystem::rename(copy, path);
  EXPECT_NE(read_all(path), "") << "a foreign journal was applied";
}

TEST(Journal, LiveWriterHoldsTheJournal) {
  TempDir tmp;
  const std::string path = tmp.file("live.h5");
  H5mdWriterOptions opt;
  opt.overwrite = true;
  H5mdWriter w(path, make_run(3, 2), opt);
  w.append(make_frame(0, 5));
  EXPECT_TRUE(std::filesystem::exists(hdf5::journal_path(path)));
  try {
    H5mdWriter::reopen(path, 1);
    ADD_FAILURE() << "a second writer opened a file that is being written";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  try {
    H5mdWriter other(path, make_run(3, 2), opt);  // overwrite = true
    ADD_FAILURE() << "a new file was created over a file that is being written";
  } catch (const FormatError& e) {
    EXPECT_NE(std::string(e.what()).find("another process is writing or reading"), std::string::npos) << e.what();
  }
  w.append(make_frame(1, 5));
  w.flush();
  H5mdReader r(path);  // untouched, and SWMR reading alongside the writer still works
  EXPECT_EQ(r.frame_count(), 2u);
}

TEST(Journal, FullDiskKeepsTheCompleteFramesAndResumes) {
  // A writer whose file cannot grow (RLIMIT_FSIZE, as a full disk) fails with an error;
  // the frames it completed before stay readable, and a resume appends after them.
  TempDir tmp;
  const std::string path = tmp.file("full.h5");
  int fds[2];
  ASSERT_EQ(pipe(fds), 0);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    close(fds[0]);
    signal(SIGXFSZ, SIG_IGN);  // a write beyond the limit then fails with EFBIG
    std::uint64_t done = 0;
    try {
      H5mdWriterOptions opt;
      opt.overwrite = true;
      H5mdWriter w(path, make_run(25, 15), opt);
      const rlimit lim{512 * 1024, 512 * 1024};
      if (setrlimit(RLIMIT_FSIZE, &lim) != 0) _exit(2);
      for (;; ++done) {
        if (write(fds[1], &done, sizeof done) != sizeof done) _exit(2);
        w.append(make_frame(done, kParticles));
      }
    } catch (const FormatError& e) {
      _exit(std::string(e.what()).find(path) != std::string::npos ? 0 : 3);
    }
    _exit(4);
  }
  close(fds[1]);
  std::uint64_t v = 0, reported = 0;
  while (read(fds[0], &v, sizeof v) == sizeof v) reported = v;
  close(fds[0]);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the writer did not fail cleanly: " << status;
  ASSERT_GT(reported, 10u);
  std::size_t t = 0;
  {
    H5mdReader r(path);
    t = r.frame_count();
    ASSERT_GE(t, reported);  // every append that returned
    ASSERT_LE(t, reported + 1);
    for (std::size_t k = 0; k < t; ++k) ASSERT_EQ(r.read_frame(k).position, make_frame(k, kParticles).position) << "frame " << k;
  }
  {
    auto w = H5mdWriter::reopen(path, t);
    w->append(make_frame(t, kParticles));
  }
  H5mdReader r(path);
  ASSERT_EQ(r.frame_count(), t + 1);
  EXPECT_EQ(r.read_frame(t).position, make_frame(t, kParticles).position);
  EXPECT_FALSE(std::filesystem::exists(hdf5::journal_path(path)));
}

}  // namespace
}  // namespace jamlines
