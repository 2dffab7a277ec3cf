// fuzz_input: what the fuzz targets share: the input as a file (the readers open paths), and
// a trajectory read through (RunInfo, every frame up to a bound). A FormatError is the
// readers' answer to bad input; any other exception escaping is a bug and aborts, as a
// crash would.
#pragma once

#include <unistd.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <exception>
#include <filesystem>
#include <string>

#include "formats/error.hpp"
#include "formats/trajectory_reader.hpp"

namespace jamlines::fuzz {

/// The bytes written to one scratch file per process (in /dev/shm when it exists: memory).
inline const std::string& input_file(const std::uint8_t* data, std::size_t size) {
  static const std::string path = [] {
    const std::filesystem::path dir = std::filesystem::exists("/dev/shm") ? "/dev/shm" : std::filesystem::temp_directory_path();
    return (dir / ("jamlines-fuzz-" + std::to_string(::getpid()))).string();
  }();
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr || (size > 0 && std::fwrite(data, 1, size, f) != size) || std::fclose(f) != 0) std::abort();
  return path;
}

/// RunInfo and the first `max_frames` frames; what the analysis would touch.
inline void read_through(TrajectoryReader& r, std::size_t max_frames = 16) {
  volatile double sink = static_cast<double>(r.info().size()) + r.info().size_ratio();
  for (std::size_t k = 0; k < r.frame_count() && k < max_frames; ++k) {
    const Frame f = r.read_frame(k);
    for (const auto& x : f.position) sink = sink + x[0] + x[1] + x[2];
  }
  (void)sink;
}

/// Runs `body`; a FormatError is fine, anything else aborts with its message.
template <class F>
int guarded(F&& body) {
  try {
    body();
  } catch (const FormatError&) {
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: an exception other than FormatError escaped: %s\n", e.what());
    std::abort();
  }
  return 0;
}

}  // namespace jamlines::fuzz
