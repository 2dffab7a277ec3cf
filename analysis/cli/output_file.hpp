// output_file: how every subcommand writes a file (glue only): never onto one of its inputs,
// and atomically, through a temporary file in the output's directory renamed into place
// once complete, so that a failed or interrupted run leaves no half-written output.
#pragma once

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <stdexcept>
#include <string>
#include <system_error>
#include <vector>

#include "formats/error.hpp"

namespace jamlines::cli {

/// Throws std::invalid_argument naming `flag` when `output` is the same file as one of
/// `inputs`. Files are compared by device and inode (std::filesystem::equivalent), so a
/// second name, a symbolic or a hard link of an input is caught too; an output that does
/// not exist yet is never an input.
inline void refuse_overwriting_input(const std::string& flag, const std::string& output,
                                     const std::vector<std::string>& inputs) {
  for (const auto& in : inputs) {
    std::error_code ec;
    if (std::filesystem::equivalent(output, in, ec) && !ec)
      throw std::invalid_argument(flag + ": '" + output + "' is the input file '" + in +
                                  "': writing it would destroy the input; choose another output name");
  }
}

namespace detail {

/// Creates "<path>.tmp.<pid>[.<n>]" exclusively (never an existing file), mode 0666 less the umask.
inline std::string create_temporary(const std::string& path) {
  for (int n = 0; n < 100; ++n) {
    std::string tmp = path + ".tmp." + std::to_string(::getpid());
    if (n > 0) {
      tmp += '.';  // appended piecewise: GCC 12 warns (falsely, -Wrestrict) on "." + str
      tmp += std::to_string(n);
    }
    const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0666);
    if (fd >= 0) {
      ::close(fd);
      return tmp;
    }
    if (errno != EEXIST)
      throw FormatError(path, "cannot create the temporary file '" + tmp + "': " + std::strerror(errno));
  }
  throw FormatError(path, "cannot create a temporary file beside it (100 names taken)");
}

/// Forces the written bytes to the disk, so that the rename never publishes an empty file
/// after a power cut.
inline bool sync_file(const std::string& path) {
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool ok = ::fsync(fd) == 0;
  ::close(fd);
  return ok;
}

}  // namespace detail

/// Writes `path` through `write`, which fills the stream: first into a temporary file beside
/// `path`, renamed over it only once everything is written and synced. On any failure (an
/// exception from `write`, a full disk, a missing directory) the temporary file is removed,
/// an existing `path` is left as it was, and FormatError names `path` (exceptions of `write`
/// pass through unchanged).
inline void write_file_atomically(const std::string& path, const std::function<void(std::ostream&)>& write) {
  const std::string tmp = detail::create_temporary(path);
  const auto discard = [&] { std::remove(tmp.c_str()); };
  try {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw FormatError(path, "cannot open the temporary file '" + tmp + "' for writing");
    write(out);
    out.close();
    if (!out) throw FormatError(path, "write failed (disk full?)");
    if (!detail::sync_file(tmp)) throw FormatError(path, std::string("cannot sync the written file: ") + std::strerror(errno));
    std::error_code ec;
    std::filesystem::rename(tmp, path, ec);
    if (ec) throw FormatError(path, "cannot rename the temporary file into place: " + ec.message());
  } catch (...) {
    discard();
    throw;
  }
}

/// Both rules at once: the output of `flag` is none of `inputs`, and it is written atomically.
inline void write_output(const std::string& flag, const std::string& path, const std::vector<std::string>& inputs,
                         const std::function<void(std::ostream&)>& write) {
  refuse_overwriting_input(flag, path, inputs);
  write_file_atomically(path, write);
}

}  // namespace jamlines::cli
