// H5MD crash safety with a real SIGKILL: a forked writer appends frames (and trace
// samples) in a loop and is killed at random moments, then resumed with reopen(); after
// every kill each frame the file reports reads back bit-exact. The writer starts with the
// default room, so kills also land in the rebuilds that grow it.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <random>
#include <thread>

#include <hdf5.h>

#include "formats/error.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/h5md_writer.hpp"
#include "test_h5md_util.hpp"

namespace jamlines {
namespace {

using test::make_frame;
using test::make_run;
using test::TempDir;

constexpr std::size_t kParticles = 200;

double trace_value(std::size_t k) { return 1.0 / (1.0 + static_cast<double>(k)); }

/// The child: creates (or resumes) the file and appends frames until killed. Reports on
/// `fd` an 8-byte count after the constructor (frames kept) and after every append
/// (frames complete). Never returns.
[[noreturn]] void writer_child(const std::string& path, bool create, std::size_t keep, int fd) {
  try {
    std::unique_ptr<H5mdWriter> w;
    if (create) {
      H5mdWriterOptions opt;
      opt.overwrite = true;
      w = std::make_unique<H5mdWriter>(path, make_run(120, 80), opt);
    } else {
      w = H5mdWriter::reopen(path, keep);
    }
    for (std::uint64_t k = w->frames_written();; ++k) {
      if (write(fd, &k, sizeof k) != sizeof k) _exit(4);
      const Frame f = make_frame(k, kParticles);
      w->append_trace(f.step, f.time, {{"x", trace_value(k)}});
      w->append(f);
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "writer: %s\n", e.what());
    _exit(3);  // the parent reports it: an exception is a failure, not a kill
  }
}

/// Reads every count the child sent (after `first`, already read); returns the last (the
/// frames it knew complete), or -1 when the constructor had not returned.
long long last_report(int fd, long long first) {
  long long last = first;
  std::uint64_t v = 0;
  while (read(fd, &v, sizeof v) == sizeof v) last = static_cast<long long>(v);
  return last;
}

/// Runs `cycles` kill-and-resume cycles; returns the number of cycles whose file was bad.
/// Even cycles kill at a random moment after fork (possibly while the file is created or
/// reopened and truncated), odd cycles a random moment after the writer is ready, so
/// that frames are written whatever the machine's load.
int kill_cycles(const std::string& path, int cycles, unsigned seed, bool verbose) {
  std::mt19937 rng(seed);
  std::uniform_int_distribution<int> delay_us(0, 30000);  // after the writer is ready
  std::uniform_int_distribution<int> start_us(0, 120000);  // after fork (opening takes ~10-80 ms)
  bool created = false;
  std::size_t keep = 0, previous = 0;  // frames to keep on resume; frames before the reopen
  int bad = 0;
  for (int cycle = 0; cycle < cycles; ++cycle) {
    int fds[2];
    if (pipe(fds) != 0) return cycles;
    const pid_t pid = fork();
    if (pid == 0) {
      close(fds[0]);
      writer_child(path, !created, keep, fds[1]);
    }
    close(fds[1]);
    long long first = -1;
    if (cycle % 2 == 1) {
      std::uint64_t v = 0;
      if (read(fds[0], &v, sizeof v) == sizeof v) first = static_cast<long long>(v);
    }
    std::this_thread::sleep_for(std::chrono::microseconds(cycle % 2 == 1 ? delay_us(rng) : start_us(rng)));
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    const long long reported = last_report(fds[0], first);
    close(fds[0]);
    EXPECT_TRUE(WIFSIGNALED(status)) << "writer exited by itself with status " << WEXITSTATUS(status);
    if (reported < 0 && !created) {
      // Killed while creating the file: nothing was promised, but reading must not crash.
      try {
        H5mdReader r(path);
      } catch (const FormatError&) {
      }
      continue;
    }
    // A writer that got going promised every frame whose append() returned, and at most
    // one more may be there (completed after its last report). One killed while reopening
    // has kept at least `keep` frames and at most those it had before.
    const std::size_t lo = reported >= 0 ? static_cast<std::size_t>(reported) : keep;
    const std::size_t hi = reported >= 0 ? lo + 1 : previous;
    try {
      H5mdReader r(path);
      const std::size_t t = r.frame_count();
      bool ok = t >= lo && t <= hi;
      EXPECT_GE(t, lo) << "cycle " << cycle;
      EXPECT_LE(t, hi) << "cycle " << cycle;
      for (std::size_t k = 0; k < t; ++k) {
        const Frame got = r.read_frame(k);
        const Frame want = make_frame(k, kParticles);
        if (got.position != want.position || got.velocity != want.velocity || !(got.box == want.box) ||
            got.step != want.step || got.time != want.time || got.observables != want.observables) {
          ADD_FAILURE() << "cycle " << cycle << ": frame " << k << " differs from what was written";
          ok = false;
          break;
        }
      }
      const auto trace = r.read_trace();
      const auto& x = trace.count("x") ? trace.at("x") : std::vector<double>{};
      // Trace samples are published with their frame: one more or less after a kill
      // mid-flush, and a kill mid-reopen may have truncated the trace before the frames.
      EXPECT_LE(x.size(), t + 1) << "cycle " << cycle;
      if (reported >= 0) {
        EXPECT_GE(x.size() + 1, t) << "cycle " << cycle;
      }
      for (std::size_t j = 0; j < x.size(); ++j)
        if (x[j] != trace_value(j)) {
          ADD_FAILURE() << "cycle " << cycle << ": trace sample " << j << " differs";
          ok = false;
          break;
        }
      if (verbose)
        std::printf("cycle %d: reported %lld, file has %zu frames, %zu trace samples\n", cycle, reported, t, x.size());
      created = true;
      previous = t;
      // Resume from a random earlier checkpoint, as --resume would.
      keep = t - std::min<std::size_t>(t, std::uniform_int_distribution<std::size_t>(0, 2)(rng));
      if (!ok) ++bad;
    } catch (const FormatError& e) {
      ADD_FAILURE() << "cycle " << cycle << ": " << e.what();
      if (const char* keep_dir = std::getenv("JAMLINES_KILL_KEEP"))
      {
        std::error_code ec;  // a diagnostic only: never a reason to fail differently
        std::filesystem::copy_file(path, std::string(keep_dir) + "/bad" + std::to_string(cycle) + ".h5",
                                   std::filesystem::copy_options::overwrite_existing, ec);
      }
      ++bad;
      created = false;  // start a new file
      keep = previous = 0;
    }
  }
  return bad;
}

TEST(H5mdKill, CompleteFramesSurviveSigkillAndResume) {
  TempDir tmp;
  // JAMLINES_KILL_CYCLES raises the count for a stress run (the test suite uses 10);
  // JAMLINES_KILL_KEEP=DIR keeps a copy of every file that failed to read, for h5debug.
  const char* env = std::getenv("JAMLINES_KILL_CYCLES");
  const int cycles = env != nullptr ? std::atoi(env) : 10;
  const unsigned seed = std::getenv("JAMLINES_KILL_SEED") != nullptr ? static_cast<unsigned>(std::atoi(std::getenv("JAMLINES_KILL_SEED"))) : 20240501u;
  const int bad = kill_cycles(tmp.file("killed.h5"), cycles, seed, env != nullptr);
  EXPECT_EQ(bad, 0) << bad << " of " << cycles << " killed files had lost or wrong frames";
}

TEST(H5mdKill, ASecondWriterIsRefusedWhileReadersMayRead) {
  // The writer's lock keeps out a second writer (a --resume of a run still going) with a
  // line naming the file; readers (jamlines, h5py) open the file meanwhile.
  TempDir tmp;
  const std::string path = tmp.file("held.h5");
  int ready[2], done[2];
  ASSERT_EQ(::pipe(ready), 0);
  ASSERT_EQ(::pipe(done), 0);
  const pid_t pid = ::fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    char c = 'y';
    try {
      H5mdWriterOptions opt;
      opt.overwrite = true;
      H5mdWriter w(path, make_run(3, 2), opt);
      w.append(make_frame(0, 5));
      (void)!::write(ready[1], &c, 1);
      char x;
      (void)!::read(done[0], &x, 1);  // hold the file until the parent has tried
    } catch (const std::exception&) {
      c = 'n';
      (void)!::write(ready[1], &c, 1);
    }
    ::_exit(0);
  }
  char c = 0;
  ASSERT_EQ(::read(ready[0], &c, 1), 1);
  std::string message;
  std::size_t frames_read = 0;
  if (c == 'y') {
    try {
      frames_read = H5mdReader(path).frame_count();
      H5mdWriter::reopen(path, 1);
    } catch (const FormatError& e) {
      message = e.what();
    }
  }
  (void)!::write(done[1], "x", 1);
  int status = 0;
  ::waitpid(pid, &status, 0);
  ASSERT_EQ(c, 'y') << "the child could not write the file";
  EXPECT_EQ(frames_read, 1u);
  EXPECT_NE(message.find(path), std::string::npos) << message;
  EXPECT_NE(message.find("being written by another process"), std::string::npos) << message;
  EXPECT_EQ(message.find('\n'), std::string::npos) << message;
  H5mdReader r(path);  // the failed attempt changed nothing
  EXPECT_EQ(r.frame_count(), 1u);
}

}  // namespace
}  // namespace jamlines
