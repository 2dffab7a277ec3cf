// open_any: picks the reader of a trajectory file by its content, never by its name.
#include <fmt/core.h>

#include <array>
#include <cstdio>
#include <cstring>
#include <memory>
#include <string>

#include "formats/error.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/lammps_dump.hpp"
#include "formats/mercury_data.hpp"
#include "formats/read_options.hpp"
#include "formats/text_scan.hpp"
#include "formats/trajectory_reader.hpp"

namespace jamlines {
namespace {

constexpr std::array<unsigned char, 8> kHdf5Signature{0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
constexpr std::size_t kHeadBytes = 64 * 1024;  // enough for the first line of any text dump

struct File {
  std::FILE* f;
  ~File() { std::fclose(f); }
};

/// HDF5 puts its superblock at 0 or, after a user block, at 512, 1024, 2048, ... bytes.
bool has_hdf5_signature(std::FILE* f, std::uint64_t size) {
  std::array<unsigned char, 8> buf{};
  for (std::uint64_t off = 0; off + buf.size() <= size; off = off == 0 ? 512 : off * 2) {
    if (fseeko(f, static_cast<off_t>(off), SEEK_SET) != 0) return false;
    if (std::fread(buf.data(), 1, buf.size(), f) != buf.size()) return false;
    if (buf == kHdf5Signature) return true;
  }
  return false;
}

std::string first_line(std::string_view head) {
  text::LineCursor cur(head);
  for (auto l = cur.next(); l; l = cur.next())
    if (!text::is_blank(*l)) return text::quoted(text::trim(*l));
  return "''";
}

}  // namespace

std::unique_ptr<TrajectoryReader> open_any(const std::string& path, const ReadOptions& options) {
  validate(options);
  const std::uint64_t size = text::check_regular_file(path);
  if (size == 0) throw FormatError(path, "empty file");
  std::FILE* raw = std::fopen(path.c_str(), "rb");
  if (raw == nullptr) throw FormatError(path, std::string("cannot open: ") + std::strerror(errno));
  const File file{raw};
  if (has_hdf5_signature(file.f, size)) return std::make_unique<H5mdReader>(path);
  std::string head(static_cast<std::size_t>(std::min<std::uint64_t>(size, kHeadBytes)), '\0');
  if (fseeko(file.f, 0, SEEK_SET) != 0 || std::fread(head.data(), 1, head.size(), file.f) != head.size())
    throw FormatError(path, std::string("cannot read: ") + std::strerror(errno));
  if (text::is_blank(head) && size <= kHeadBytes) throw FormatError(path, "empty file (only white space)");
  if (LammpsDumpReader::looks_like(head)) return std::make_unique<LammpsDumpReader>(path, options);
  if (MercuryDataReader::looks_like(head)) return std::make_unique<MercuryDataReader>(path, options);
  if (MercuryDataReader::looks_like_2d(head))
    throw FormatError(path, "a 2D MercuryDPM .data file (header N t xmin ymin xmax ymax): only the 3D format is read");
  throw FormatError(path,
                    fmt::format("unrecognised content (not H5MD/HDF5, not a LAMMPS text dump starting with 'ITEM: "
                                "TIMESTEP', not a MercuryDPM .data file starting with 'N t xmin ymin zmin xmax ymax "
                                "zmax'); first line: {}",
                                first_line(head)));
}

}  // namespace jamlines
