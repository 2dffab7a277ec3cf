// h5md_writer: writes the H5MD 1.1 layout of formats/SCHEMA.md frame by frame, crash-consistently.
//
// Crash consistency (SCHEMA.md, "Crash consistency") rests on these choices:
//  1. SWMR write mode (HDF5 >= 1.10 file format): the library orders its metadata writes
//     so that the file on disk is consistent after every completed write call, which is
//     what a reader sees after a SIGKILL of the writer between two write calls (point 5
//     covers a kill inside one).
//  2. Every append() publishes the frame count last: first all per-frame values
//     (positions, velocities, box, phase, observables, trace values) are written and
//     flushed, then the trace's step and time (flushed), then the frame's step and time
//     datasets are extended and flushed. A reader takes
//     the number of frames as the shortest of position/value, step and time, so a
//     frame whose data did not all reach the file is never reported.
//  3. Only the large per-frame datasets (one chunk per frame, written once) are
//     compressed. The small 1-D series are stored uncompressed, so that appending to a
//     partly filled chunk rewrites it in place with the same old bytes, instead of
//     moving a compressed chunk and freeing file space that a later write could reuse
//     while the on-disk index still points to it.
//  4. reopen() after a kill moves the stored end of allocated space to the end of the
//     file, and drops frames by writing a truncated copy and renaming it (never by
//     shrinking datasets in place).
//  5. Files are written and read through journal_driver: a metadata block whose write a
//     kill tore (a write() of more than one page can stop between pages) is repaired
//     from the journal, by reopen() in the file and by the reader in memory.
//
// Speed: the [1][N][3] chunks of position and velocity are shuffled and deflated here and
// stored with H5Dwrite_chunk, under the same shuffle+deflate filter declaration that any
// HDF5 reader decodes. HDF5's own deflate filter takes ~6 ms for a 6000-particle frame
// (a fresh zlib state per chunk, and LZ77 match search over mantissa bytes that never
// match). Here one zlib state serves every chunk, and only the byte planes that compress
// (exponent and leading mantissa bytes) are entropy-coded (ChunkDeflater), for the same
// ratio (~0.88 for positions, whose low mantissa bytes are random) at a fraction of the cost.
#include "formats/h5md_writer.hpp"

#include <zlib.h>

#include <algorithm>
#include <array>
#include <cstring>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <vector>

#include "formats/error.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/hdf5_handle.hpp"
#include "formats/journal_driver.hpp"

namespace jamlines {
namespace {

using hdf5::Dataset;
using hdf5::Dataspace;
using hdf5::File;
using hdf5::Group;
using hdf5::PropList;

constexpr hsize_t kSeriesChunk = 256;   ///< rows per chunk of per-frame 1-D series (stored uncompressed)
constexpr hsize_t kTraceChunk = 1024;  ///< rows per chunk of the fine time series (stored uncompressed)
constexpr hsize_t kBoxChunk = 64;       ///< frames per chunk of box/edges/value
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

const char* const kPosition = "/particles/all/position";
const char* const kTrace = "/jamlines/trace";

/// Compresses chunks as HDF5's shuffle filter (byte planes of 8-byte elements) followed
/// by its deflate filter (one zlib stream) would, keeping one zlib state for all chunks.
/// Each byte plane is entropy-coded (Z_RLE) only when its byte histogram says it pays:
/// the planes of the low mantissa bytes of positions are noise and go into stored
/// blocks, which costs a copy instead of ~10 ns per byte of Huffman coding.
class ChunkDeflater {
 public:
  explicit ChunkDeflater(int level) : level_(level) {
    ok_ = deflateInit2(&z_, level, Z_DEFLATED, 15, 8, Z_RLE) == Z_OK;
    current_ = level;
  }
  ~ChunkDeflater() {
    if (ok_) deflateEnd(&z_);
  }
  ChunkDeflater(const ChunkDeflater&) = delete;
  ChunkDeflater& operator=(const ChunkDeflater&) = delete;

  /// The stored bytes of a chunk of `count` doubles; empty when compression failed or did
  /// not pay (the caller then stores the chunk unfiltered).
  const std::vector<unsigned char>& compress(const double* data, std::size_t count) {
    out_.clear();
    if (!ok_) return out_;
    const std::size_t bytes = count * sizeof(double);
    shuffled_.resize(bytes);
    const auto* in = reinterpret_cast<const unsigned char*>(data);
    for (std::size_t b = 0; b < sizeof(double); ++b) {
      unsigned char* plane = shuffled_.data() + b * count;
      for (std::size_t i = 0; i < count; ++i) plane[i] = in[i * sizeof(double) + b];
    }
    // Room for the worst case: stored blocks (5 bytes per 16 KiB) plus block switches.
    out_.resize(compressBound(static_cast<uLong>(bytes)) + 64 * sizeof(double) + bytes / 1024 + 64);
    if (deflateReset(&z_) != Z_OK) return clear();
    z_.next_out = out_.data();
    z_.avail_out = static_cast<uInt>(out_.size());
    for (std::size_t b = 0; b < sizeof(double); ++b) {
      unsigned char* plane = shuffled_.data() + b * count;
      const int level = worth_coding(plane, count) ? level_ : 0;
      if (level != current_) {
        if (deflateParams(&z_, level, Z_RLE) != Z_OK) return clear();
        current_ = level;
      }
      z_.next_in = plane;
      z_.avail_in = static_cast<uInt>(count);
      if (deflate(&z_, Z_NO_FLUSH) != Z_OK || z_.avail_in != 0) return clear();
    }
    if (deflate(&z_, Z_FINISH) != Z_STREAM_END || z_.total_out >= bytes) return clear();
    out_.resize(z_.total_out);
    return out_;
  }

 private:
  /// Shannon entropy of the plane's bytes below 7.2 bits: coding saves >= ~10 %.
  static bool worth_coding(const unsigned char* p, std::size_t n) {
    std::array<std::uint32_t, 256> hist{};
    for (std::size_t i = 0; i < n; ++i) ++hist[p[i]];
    double h = 0.0;
    for (const std::uint32_t c : hist)
      if (c > 0) {
        const double q = static_cast<double>(c) / static_cast<double>(n);
        h -= q * std::log2(q);
      }
    return h < 7.2;
  }
  const std::vector<unsigned char>& clear() {
    out_.clear();
    return out_;
  }
  z_stream z_{};
  bool ok_ = false;
  int level_ = 0, current_ = 0;
  std::vector<unsigned char> shuffled_, out_;
};

/// One appendable dataset whose first dimension counts rows (frames or trace samples).
struct Column {
  Dataset ds;
  hsize_t rows = 0;           ///< current extent of the first dimension
  std::vector<hsize_t> tail;  ///< the other dimensions ([N][3], [3][3] or none)

  hsize_t row_size() const {
    hsize_t s = 1;
    for (const hsize_t d : tail) s *= d;
    return s;
  }
};

/// Fails with the file name, the frame (when given) and HDF5's innermost message.
[[noreturn]] void fail(const std::string& path, const std::string& what, std::optional<std::int64_t> frame = {}) {
  const std::string h5 = hdf5::last_error();
  throw FormatError(path, h5.empty() ? what : what + " (HDF5: " + h5 + ")", frame);
}

/// Creation properties without object timestamps (HDF5 stores them by default), so that
/// writing the same run twice gives the same bytes.
PropList untimed(hid_t cls) {
  PropList p(H5Pcreate(cls));
  H5Pset_obj_track_times(p.get(), 0);
  return p;
}

Group create_group(hid_t loc, const std::string& name, const std::string& path) {
  const PropList gcpl = untimed(H5P_GROUP_CREATE);  // named: see the file's creation
  Group g(H5Gcreate2(loc, name.c_str(), H5P_DEFAULT, gcpl.get(), H5P_DEFAULT));
  if (!g) fail(path, "cannot create group " + name);
  return g;
}

Group open_group(hid_t loc, const std::string& name, const std::string& path) {
  Group g(H5Gopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!g) fail(path, "cannot open group " + name);
  return g;
}

/// Creates an empty appendable dataset [0][tail...], chunked by `chunk_rows` rows,
/// deflated when `deflate` > 0 (with the byte shuffle, which groups the exponent bytes of
/// neighbouring doubles and roughly halves the compressed size), with `fill` for rows
/// that were never written.
Column create_column(hid_t loc, const std::string& name, hid_t file_type, std::vector<hsize_t> tail,
                     hsize_t chunk_rows, int deflate, const std::string& path, const double* fill = nullptr) {
  std::vector<hsize_t> dims{0}, maxdims{H5S_UNLIMITED}, chunk{chunk_rows};
  for (const hsize_t d : tail) {
    dims.push_back(d);
    maxdims.push_back(d);
    chunk.push_back(d);
  }
  const Dataspace space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()));
  const PropList dcpl = untimed(H5P_DATASET_CREATE);
  if (!space || !dcpl || H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) < 0)
    fail(path, "cannot prepare dataset " + name);
  if (deflate > 0 && (H5Pset_shuffle(dcpl.get()) < 0 || H5Pset_deflate(dcpl.get(), static_cast<unsigned>(deflate)) < 0))
    fail(path, "cannot set compression of " + name);
  if (fill != nullptr && H5Pset_fill_value(dcpl.get(), H5T_NATIVE_DOUBLE, fill) < 0)
    fail(path, "cannot set fill value of " + name);
  Column c;
  c.ds = Dataset(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
  if (!c.ds) fail(path, "cannot create dataset " + name);
  c.tail = std::move(tail);
  return c;
}

Column open_column(hid_t loc, const std::string& name, const std::string& path) {
  Column c;
  c.ds = Dataset(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!c.ds) fail(path, "cannot open dataset " + name);
  const auto dims = hdf5::dims_of(c.ds.get());
  if (!dims || dims->empty()) fail(path, "dataset " + name + " is not appendable");
  c.rows = (*dims)[0];
  c.tail.assign(dims->begin() + 1, dims->end());
  return c;
}

/// True when `name` (relative to `loc`) exists and opens as a dataset: false too for a link
/// to a header that was never written (see open_or_create_value).
bool dataset_opens(hid_t loc, const std::string& name) {
  if (!hdf5::exists(loc, name)) return false;
  const Dataset probe(H5Dopen2(loc, name.c_str(), H5P_DEFAULT));
  if (!probe) hdf5::last_error();
  return probe.valid();
}

/// The "value" of the column `name` of `parent` (an observable or a trace column) on
/// reopen: opened, or created when it is missing or when its link points at an object that
/// was never written. HDF5's SWMR ordering covers appends, not object creation: a writer
/// killed while it created a column (in the first append that had it, before that frame
/// was published) can leave the link on disk without the dataset's header ("bad object
/// header version number"). Such a column holds no published value, so it starts afresh
/// (NaN rows). HDF5 cannot delete or move a link without reading its target's header, so
/// the column's whole group is moved aside to /jamlines/unwritten, where no reader looks,
/// and `g` becomes a new group.
Column open_or_create_value(hid_t file, hid_t parent, const std::string& name, Group& g, hsize_t chunk,
                            const std::string& path, std::string* moved_to = nullptr) {
  if (dataset_opens(g.get(), "value")) return open_column(g.get(), "value", path);
  if (hdf5::exists(g.get(), "value")) {
    g.reset();
    if (!hdf5::exists(file, "/jamlines/unwritten")) create_group(file, "/jamlines/unwritten", path);
    std::string aside = "/jamlines/unwritten/" + name;
    for (int k = 1; hdf5::exists(file, aside); ++k) aside = "/jamlines/unwritten/" + name + "_" + std::to_string(k);
    if (H5Lmove(parent, name.c_str(), file, aside.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
      fail(path, "cannot set aside the half-created column " + name);
    if (moved_to != nullptr) *moved_to = aside;
    g = create_group(parent, name, path);
  }
  return create_column(g.get(), "value", H5T_IEEE_F64LE, {}, chunk, 0, path, &kNaN);
}

/// Writes `count` rows at row `at` (extending the dataset to at + count rows).
void write_rows(Column& c, hsize_t at, hsize_t count, hid_t mem_type, const void* data, const std::string& path,
                const std::string& what) {
  if (count == 0) return;
  std::vector<hsize_t> dims{at + count}, start{at}, extent{count};
  for (const hsize_t d : c.tail) {
    dims.push_back(d);
    start.push_back(0);
    extent.push_back(d);
  }
  if (H5Dset_extent(c.ds.get(), dims.data()) < 0) fail(path, "cannot extend " + what);
  c.rows = at + count;
  const Dataspace fspace(H5Dget_space(c.ds.get()));
  const Dataspace mspace(H5Screate_simple(static_cast<int>(extent.size()), extent.data(), nullptr));
  if (!fspace || !mspace ||
      H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, extent.data(), nullptr) < 0 ||
      H5Dwrite(c.ds.get(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, data) < 0)
    fail(path, "cannot write " + what);
}

/// True when the dataset's filters are exactly shuffle then deflate, the pipeline that
/// ChunkDeflater reproduces (so that its chunks may be stored directly).
bool shuffle_deflate(hid_t ds) {
  const PropList dcpl(H5Dget_create_plist(ds));
  if (!dcpl || H5Pget_nfilters(dcpl.get()) != 2) return false;
  unsigned flags = 0, cd[8];
  std::size_t ncd = 8;
  unsigned config = 0;
  const H5Z_filter_t first = H5Pget_filter2(dcpl.get(), 0, &flags, &ncd, cd, 0, nullptr, &config);
  ncd = 8;
  const H5Z_filter_t second = H5Pget_filter2(dcpl.get(), 1, &flags, &ncd, cd, 0, nullptr, &config);
  return first == H5Z_FILTER_SHUFFLE && second == H5Z_FILTER_DEFLATE;
}

/// Appends one frame [N][3] of doubles as a whole chunk at row `at`: compressed by
/// `deflater` and stored with H5Dwrite_chunk when the dataset is shuffle+deflate, else
/// through the usual write.
void write_frame_chunk(Column& c, hsize_t at, const std::vector<Vec3>& rows, ChunkDeflater* deflater,
                       const std::string& path, const std::string& what) {
  if (deflater == nullptr) {
    write_rows(c, at, 1, H5T_NATIVE_DOUBLE, rows.data(), path, what);
    return;
  }
  std::vector<hsize_t> dims{at + 1};
  dims.insert(dims.end(), c.tail.begin(), c.tail.end());
  if (H5Dset_extent(c.ds.get(), dims.data()) < 0) fail(path, "cannot extend " + what);
  c.rows = at + 1;
  const hsize_t offset[3] = {at, 0, 0};
  const auto* data = reinterpret_cast<const double*>(rows.data());
  const std::size_t count = 3 * rows.size();
  const auto& packed = deflater->compress(data, count);
  // Filter mask bit i set = filter i skipped: an incompressible chunk is stored as is.
  const herr_t st = packed.empty()
                        ? H5Dwrite_chunk(c.ds.get(), H5P_DEFAULT, 0x3u, offset, count * sizeof(double), data)
                        : H5Dwrite_chunk(c.ds.get(), H5P_DEFAULT, 0u, offset, packed.size(), packed.data());
  if (st < 0) fail(path, "cannot write " + what);
}

/// Writes `values` at row `at` of a 1-D double column, first filling rows the column
/// missed (an observable absent from earlier frames) with NaN, the "absent" marker.
void write_scalars(Column& c, hsize_t at, const std::vector<double>& values, const std::string& path,
                   const std::string& what) {
  if (c.rows < at) {
    const std::vector<double> gap(at - c.rows, kNaN);
    write_rows(c, c.rows, gap.size(), H5T_NATIVE_DOUBLE, gap.data(), path, what);
  }
  write_rows(c, at, values.size(), H5T_NATIVE_DOUBLE, values.data(), path, what);
}

void hard_link(hid_t file, const std::string& target, hid_t loc, const std::string& name, const std::string& path) {
  if (H5Lcreate_hard(file, target.c_str(), loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
    fail(path, "cannot link " + name + " to " + target);
}

/// Names used as HDF5 link names must be plain (no '/', not "." or empty).
bool plain_name(const std::string& s) { return !s.empty() && s != "." && s.find('/') == std::string::npos; }

bool all_finite(const std::vector<Vec3>& v, std::size_t& bad) {
  for (std::size_t i = 0; i < v.size(); ++i)
    if (!std::isfinite(v[i][0]) || !std::isfinite(v[i][1]) || !std::isfinite(v[i][2])) {
      bad = i;
      return false;
    }
  return true;
}

/// Deflate level of an existing dataset (0 when it is not deflated).
int deflate_level_of(hid_t ds) {
  const PropList dcpl(H5Dget_create_plist(ds));
  if (!dcpl) return 0;
  unsigned flags = 0;
  std::size_t nelmts = 1;
  unsigned cd[1] = {0};
  unsigned filter_config = 0;
  if (H5Pget_filter_by_id2(dcpl.get(), H5Z_FILTER_DEFLATE, &flags, &nelmts, cd, 0, nullptr, &filter_config) < 0) {
    hdf5::last_error();  // absent filter: not an error worth keeping
    return 0;
  }
  return static_cast<int>(cd[0]);
}

}  // namespace

struct H5mdWriter::Impl {
  std::string path;
  H5mdWriterOptions options;
  std::size_t n = 0;
  File file;
  Column position, velocity, edges, phase, step, time;
  std::unique_ptr<ChunkDeflater> deflater;  ///< for position and velocity (null: no compression)
  Group observables;
  std::map<std::string, Column> observable;  ///< /observables/<name>/value
  Group trace;                               ///< /jamlines/trace, once a sample exists
  std::map<std::string, Column> trace_value;
  Column trace_step, trace_time;
  std::string trace_axis;  ///< group holding the real trace step/time (others link to it)
  struct Sample {
    std::int64_t step;
    double time;
    std::map<std::string, double> values;
  };
  std::vector<Sample> pending;  ///< trace samples not yet in the file
  hsize_t frames = 0;
  hsize_t trace_rows = 0;
  bool broken = false;  ///< an earlier write failed: the file state is unknown

  void flush_file() {
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) fail(path, "cannot flush");
  }

  void create_observable(const std::string& name) {
    Group g = create_group(observables.get(), name, path);
    observable[name] = create_column(g.get(), "value", H5T_IEEE_F64LE, {}, kSeriesChunk, 0, path, &kNaN);
    hard_link(file.get(), std::string(kPosition) + "/step", g.get(), "step", path);
    hard_link(file.get(), std::string(kPosition) + "/time", g.get(), "time", path);
  }

  void create_trace_column(const std::string& name) {
    if (!trace) {
      // Outside /observables: MDAnalysis reads every child of /observables as a per-frame
      // element, and a group of differently sampled series there stops it reading the file.
      Group jamlines = hdf5::exists(file.get(), "/jamlines") ? open_group(file.get(), "/jamlines", path)
                                                              : create_group(file.get(), "jamlines", path);
      trace = create_group(jamlines.get(), "trace", path);
    }
    Group g = create_group(trace.get(), name, path);
    trace_value[name] = create_column(g.get(), "value", H5T_IEEE_F64LE, {}, kTraceChunk, 0, path, &kNaN);
    if (trace_axis.empty()) {
      // The first column owns the trace's step and time; the others hard-link them
      // (H5MD 1.1 allows shared step/time), so that all columns share one time axis.
      trace_step = create_column(g.get(), "step", H5T_STD_I64LE, {}, kTraceChunk, 0, path);
      trace_time = create_column(g.get(), "time", H5T_IEEE_F64LE, {}, kTraceChunk, 0, path);
      trace_axis = std::string(kTrace) + "/" + name;
    } else {
      hard_link(file.get(), trace_axis + "/step", g.get(), "step", path);
      hard_link(file.get(), trace_axis + "/time", g.get(), "time", path);
    }
  }

  /// Phase 1 for the trace: its values (columns absent from a sample get NaN).
  void write_pending_trace_values() {
    if (pending.empty()) return;
    for (const auto& s : pending)
      for (const auto& [name, v] : s.values)
        if (!trace_value.count(name)) create_trace_column(name);
    for (auto& [name, col] : trace_value) {
      std::vector<double> v(pending.size(), kNaN);
      for (std::size_t i = 0; i < pending.size(); ++i) {
        const auto it = pending[i].values.find(name);
        if (it != pending[i].values.end()) v[i] = it->second;
      }
      write_scalars(col, trace_rows, v, path, "trace " + name);
    }
  }

  /// Phase 2 for the trace: its step and time, which publish the samples.
  void publish_pending_trace() {
    if (pending.empty()) return;
    std::vector<std::int64_t> steps;
    std::vector<double> times;
    for (const auto& s : pending) {
      steps.push_back(s.step);
      times.push_back(s.time);
    }
    write_rows(trace_step, trace_rows, steps.size(), H5T_NATIVE_INT64, steps.data(), path, "trace step");
    write_rows(trace_time, trace_rows, times.size(), H5T_NATIVE_DOUBLE, times.data(), path, "trace time");
    trace_rows += pending.size();
    pending.clear();
  }

  void check_usable() const {
    if (broken) throw FormatError(path, "writer is unusable after an earlier write error");
  }
};

H5mdWriter::H5mdWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

H5mdWriter::H5mdWriter(const std::string& path, const RunInfo& info, const H5mdWriterOptions& options)
    : impl_(std::make_unique<Impl>()) {
  hdf5::silence_errors();
  Impl& w = *impl_;
  w.path = path;
  w.options = options;
  w.n = info.size();
  if (w.n == 0) throw FormatError(path, "cannot write a run without particles");
  if (info.species.size() != w.n)
    throw FormatError(path, "species has " + std::to_string(info.species.size()) + " entries but radius has " +
                                std::to_string(w.n));
  for (std::size_t i = 0; i < w.n; ++i)
    if (!std::isfinite(info.radius[i]) || info.radius[i] <= 0.0)
      throw FormatError(path, "particle " + std::to_string(i) + ": radius must be finite and > 0");
  if (options.deflate_level < 0 || options.deflate_level > 9)
    throw FormatError(path, "deflate level must be in 0..9, got " + std::to_string(options.deflate_level));
  for (const auto& [key, v] : info.parameters.all())
    if (!plain_name(key) || key == "jamlines_schema_version")
      throw FormatError(path, "parameter name '" + key + "' cannot be stored");

  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw FormatError(path, "is a directory");
  if (std::filesystem::exists(path, ec) && !options.overwrite)
    throw FormatError(path, "file exists (pass overwrite to replace it)");

  const PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (!fapl || !hdf5::use_journal_driver(fapl.get())) fail(path, "cannot select the journaling file driver");
  if (options.swmr && H5Pset_libver_bounds(fapl.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST) < 0)
    fail(path, "cannot select the HDF5 1.10 file format");
  const unsigned flags = H5F_ACC_TRUNC | (options.swmr ? H5F_ACC_SWMR_WRITE : 0u);
  // The root group untimed too, as every other object (untimed): two runs give the same
  // bytes. (A named list: closing a temporary would clear HDF5's error stack before fail.)
  const PropList fcpl = untimed(H5P_FILE_CREATE);
  w.file = File(H5Fcreate(path.c_str(), flags, fcpl.get(), fapl.get()));
  if (!w.file) fail(path, "cannot create file");
  const hid_t f = w.file.get();

  // /h5md: version, author, creator (H5MD 1.1, section "H5MD metadata").
  {
    Group h5md = create_group(f, "h5md", path);
    Group author = create_group(h5md.get(), "author", path);
    Group creator = create_group(h5md.get(), "creator", path);
    if (!hdf5::write_attribute(h5md.get(), "version", std::vector<std::int32_t>{1, 1}) ||
        !hdf5::write_attribute(author.get(), "name", options.author) ||
        !hdf5::write_attribute(creator.get(), "name", std::string("jamlines")) ||
        !hdf5::write_attribute(creator.get(), "version", std::string(JAMLINES_VERSION)))
      fail(path, "cannot write /h5md attributes");
  }

  // /particles/all: time-independent species and radius, then the time-dependent elements.
  Group particles = create_group(f, "particles", path);
  Group all = create_group(particles.get(), "all", path);
  {
    const hsize_t n = w.n;
    const Dataspace space(H5Screate_simple(1, &n, nullptr));
    std::vector<std::int32_t> species(w.n);
    for (std::size_t i = 0; i < w.n; ++i) species[i] = static_cast<std::int32_t>(info.species[i]);
    const PropList dcpl = untimed(H5P_DATASET_CREATE);
    const Dataset sp(H5Dcreate2(all.get(), "species", H5T_STD_I32LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
    const Dataset rad(H5Dcreate2(all.get(), "radius", H5T_IEEE_F64LE, space.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT));
    if (!sp || !rad || H5Dwrite(sp.get(), H5T_NATIVE_INT32, H5S_ALL, H5S_ALL, H5P_DEFAULT, species.data()) < 0 ||
        H5Dwrite(rad.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, info.radius.data()) < 0)
      fail(path, "cannot write species and radius");
  }
  const hsize_t n = w.n;
  {
    Group pos = create_group(all.get(), "position", path);
    w.step = create_column(pos.get(), "step", H5T_STD_I64LE, {}, kSeriesChunk, 0, path);
    w.time = create_column(pos.get(), "time", H5T_IEEE_F64LE, {}, kSeriesChunk, 0, path);
    w.position = create_column(pos.get(), "value", H5T_IEEE_F64LE, {n, 3}, 1, options.deflate_level, path);
  }
  if (options.write_velocities) {
    Group vel = create_group(all.get(), "velocity", path);
    w.velocity = create_column(vel.get(), "value", H5T_IEEE_F64LE, {n, 3}, 1, options.deflate_level, path);
    hard_link(f, std::string(kPosition) + "/step", vel.get(), "step", path);
    hard_link(f, std::string(kPosition) + "/time", vel.get(), "time", path);
  }
  {
    Group box = create_group(all.get(), "box", path);
    if (!hdf5::write_attribute(box.get(), "dimension", std::int32_t{3}) ||
        !hdf5::write_fixed_strings(box.get(), "boundary", {"periodic", "periodic", "periodic"}))
      fail(path, "cannot write box attributes");
    Group edges = create_group(box.get(), "edges", path);
    // [T][3][3]: the matrix form, the one MDAnalysis' H5MDReader takes the box from.
    w.edges = create_column(edges.get(), "value", H5T_IEEE_F64LE, {3, 3}, kBoxChunk, 0, path);
    hard_link(f, std::string(kPosition) + "/step", edges.get(), "step", path);
    hard_link(f, std::string(kPosition) + "/time", edges.get(), "time", path);
  }

  if (options.deflate_level > 0) w.deflater = std::make_unique<ChunkDeflater>(options.deflate_level);

  // /observables: phase now, the named observables when a frame first carries them.
  w.observables = create_group(f, "observables", path);
  {
    Group ph = create_group(w.observables.get(), "phase", path);
    w.phase = create_column(ph.get(), "value", H5T_STD_I32LE, {}, kSeriesChunk, 0, path);
    hard_link(f, std::string(kPosition) + "/step", ph.get(), "step", path);
    hard_link(f, std::string(kPosition) + "/time", ph.get(), "time", path);
  }

  // /parameters: one attribute per run parameter, plus jamlines' schema version.
  {
    Group params = create_group(f, "parameters", path);
    for (const auto& entry : info.parameters.all()) {
      const std::string& key = entry.first;  // not a structured binding: clang 14 cannot capture one
      const bool ok = std::visit([&](const auto& x) { return hdf5::write_attribute(params.get(), key, x); }, entry.second);
      if (!ok) fail(path, "cannot write parameter " + key);
    }
    if (!hdf5::write_attribute(params.get(), "jamlines_schema_version", std::int32_t{kH5mdSchemaVersion}))
      fail(path, "cannot write the schema version");
  }
  w.flush_file();
}

H5mdWriter::~H5mdWriter() {
  if (!impl_ || !impl_->file) return;
  try {
    if (!impl_->broken) flush();
  } catch (...) {
    // A destructor cannot report; the frames flushed before remain readable.
  }
}

namespace {

/// What a rewrite must carry over from an existing jamlines file besides its frames.
struct FileTraits {
  H5mdWriterOptions options;
};

FileTraits traits_of(const std::string& path) {
  File file(hdf5::open_read(path));
  if (!file) {
    hdf5::last_error();
    file = File(hdf5::open_swmr_read(path));
  }
  if (!file) fail(path, "cannot open");
  FileTraits t;
  H5F_info2_t info;
  t.options.swmr = H5Fget_info2(file.get(), &info) >= 0 && info.super.version >= 3;
  const Dataset pos(H5Dopen2(file.get(), "/particles/all/position/value", H5P_DEFAULT));
  if (!pos) fail(path, "cannot open position");
  t.options.deflate_level = deflate_level_of(pos.get());
  t.options.write_velocities = hdf5::exists(file.get(), "/particles/all/velocity/value");
  if (hdf5::exists(file.get(), "/h5md/author"))
    if (const auto name = hdf5::read_string_attribute(Group(H5Gopen2(file.get(), "/h5md/author", H5P_DEFAULT)).get(),
                                                      "name");
        name && name->size() == 1)
      t.options.author = name->front();
  t.options.overwrite = true;
  return t;
}

/// Writes frames [0, keep) and trace samples [0, cut) of `reader` into a new file and
/// renames it over `path`. Shrinking datasets in place is what a kill must not
/// interrupt (HDF5 writes fill values into the dropped rows of a partial chunk before
/// the smaller extent reaches the disk, and those rows are still frames then); the
/// rename is atomic, so a kill leaves either the old file or the complete new one.
void rewrite_prefix(const std::string& path, std::size_t keep, const std::map<std::string, std::vector<double>>& trace,
                    std::size_t cut) {
  const std::string tmp = path + ".resume-tmp";
  const FileTraits traits = traits_of(path);
  {
    H5mdReader reader(path);
    H5mdWriter w(tmp, reader.info(), traits.options);
    std::size_t j = 0;
    auto add_trace_until = [&](double step) {
      for (; j < cut && trace.at("step")[j] <= step; ++j) {
        std::map<std::string, double> values;
        for (const auto& [name, column] : trace)
          if (name != "step" && name != "time") values[name] = column[j];
        w.append_trace(static_cast<std::int64_t>(trace.at("step")[j]), trace.at("time")[j], values);
      }
    };
    for (std::size_t k = 0; k < keep; ++k) {
      Frame f = reader.read_frame(k);
      add_trace_until(static_cast<double>(f.step));
      w.append(f);
    }
    add_trace_until(std::numeric_limits<double>::infinity());
    w.flush();
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) throw FormatError(path, "cannot replace the file by its truncated copy: " + ec.message());
}

}  // namespace

std::unique_ptr<H5mdWriter> H5mdWriter::reopen(const std::string& path, std::size_t keep_frames) {
  hdf5::silence_errors();
  std::map<std::string, std::vector<double>> trace;
  std::size_t cut = 0;
  bool rewrite = false;
  {
    // The reader validates the file and knows which frames are complete (a killed writer
    // may have left a partial one).
    H5mdReader reader(path);
    if (reader.schema_version() < 1 || reader.particle_group() != "all")
      throw FormatError(path, "not a jamlines H5MD file: cannot append to it");
    const std::size_t frames = reader.frame_count();
    if (keep_frames > frames)
      throw FormatError(path, "cannot keep " + std::to_string(keep_frames) + " frames: the file has " +
                                  std::to_string(frames) + " complete frames");
    // The trace keeps the samples up to the last kept frame's step (none without frames).
    trace = reader.read_trace();
    const std::size_t samples = trace.count("step") ? trace.at("step").size() : 0;
    if (keep_frames > 0) {
      const auto last_step = static_cast<double>(reader.read_frame(keep_frames - 1).step);
      while (cut < samples && trace.at("step")[cut] <= last_step) ++cut;
    }
    rewrite = keep_frames < frames || cut < samples;
  }
  if (rewrite) rewrite_prefix(path, keep_frames, trace, cut);

  // Now the file holds exactly the frames to keep (plus, after a kill, maybe rows of an
  // unpublished frame, which the next append overwrites): append in place.
  auto impl = std::make_unique<Impl>();
  Impl& w = *impl;
  w.path = path;
  // A killed writer leaves the superblock marked "open for writing"; clearing that mark
  // is what h5clear -s does, through the same file-access property.
  hbool_t clear = 1;
  const PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (!fapl || H5Pset(fapl.get(), "clear_status_flags", &clear) < 0 || !hdf5::use_journal_driver(fapl.get()))
    fail(path, "cannot prepare file access");
  // Few metadata read attempts, as for SWMR readers (hdf5_handle.hpp, open_swmr_read): a
  // damaged block otherwise makes HDF5 retry with doubling sleeps for ever (a reopen in
  // the kill test hung so, asleep in the retry, after a SIGKILL had damaged the file).
  if (H5Pset_metadata_read_attempts(fapl.get(), 16) < 0) fail(path, "cannot prepare file access");
  {
    const PropList fapl_swmr(H5Pcopy(fapl.get()));
    H5Pset_libver_bounds(fapl_swmr.get(), H5F_LIBVER_LATEST, H5F_LIBVER_LATEST);
    w.file = File(H5Fopen(path.c_str(), H5F_ACC_RDWR | H5F_ACC_SWMR_WRITE, fapl_swmr.get()));
  }
  w.options.swmr = w.file.valid();
  if (!w.file) {
    hdf5::last_error();  // a file in the old format cannot be written in SWMR mode
    w.file = File(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get()));
  }
  if (!w.file) {
    // HDF5 locks a file for each process that has it open; a reader holding it (an
    // analysis of the live run, h5py, HDFView) makes the lock fail with EAGAIN.
    const std::string h5 = hdf5::last_error();
    if (h5.find("unable to lock file") != std::string::npos)
      throw FormatError(path, "cannot open for appending: another process has the file open (close it and retry; HDF5: " +
                                  h5 + ")");
    throw FormatError(path, h5.empty() ? "cannot open for appending" : "cannot open for appending (HDF5: " + h5 + ")");
  }
  const hid_t f = w.file.get();
  // A SWMR writer killed after a flush leaves data beyond the end-of-allocation address
  // stored in the superblock (its readers use the file's end instead). New allocations
  // would start at that stale address and overwrite the last frames, so move it to the
  // end of the file first (what h5clear --increment does).
  if (H5Fincrement_filesize(f, 0) < 0) fail(path, "cannot set the end of allocated space");

  w.position = open_column(f, std::string(kPosition) + "/value", path);
  w.step = open_column(f, std::string(kPosition) + "/step", path);
  w.time = open_column(f, std::string(kPosition) + "/time", path);
  w.edges = open_column(f, "/particles/all/box/edges/value", path);
  w.phase = open_column(f, "/observables/phase/value", path);
  w.n = static_cast<std::size_t>(w.position.tail.at(0));
  w.options.deflate_level = deflate_level_of(w.position.ds.get());
  w.options.write_velocities = hdf5::exists(f, "/particles/all/velocity/value");
  if (w.options.write_velocities) w.velocity = open_column(f, "/particles/all/velocity/value", path);
  const bool direct = shuffle_deflate(w.position.ds.get()) &&
                      (!w.options.write_velocities || shuffle_deflate(w.velocity.ds.get()));
  if (direct && w.options.deflate_level > 0) w.deflater = std::make_unique<ChunkDeflater>(w.options.deflate_level);
  if (w.position.tail != std::vector<hsize_t>{w.position.tail.at(0), 3} ||
      (w.velocity.ds && w.velocity.tail != w.position.tail))
    throw FormatError(path, "position/velocity are not [T][N][3]: cannot append");
  // Observables and trace columns are created group, value, step link, time link; a
  // writer killed in between leaves the rest to be completed here.
  w.observables = open_group(f, "/observables", path);
  for (const auto& name : hdf5::child_names(w.observables.get())) {
    if (name == "phase") continue;
    Group g = open_group(w.observables.get(), name, path);
    w.observable[name] = open_or_create_value(f, w.observables.get(), name, g, kSeriesChunk, path);
    for (const char* axis : {"step", "time"})
      if (!hdf5::exists(g.get(), axis)) hard_link(f, std::string(kPosition) + "/" + axis, g.get(), axis, path);
  }
  w.frames = keep_frames;

  if (hdf5::exists(f, kTrace)) {
    w.trace = open_group(f, kTrace, path);
    const auto names = hdf5::child_names(w.trace.get());
    // The axis: the first column that has both. Like a column's value (see
    // open_or_create_value), an axis whose objects were never written holds no published
    // sample: the trace then starts afresh, as when no column had its axis yet.
    for (const auto& name : names)
      if (dataset_opens(w.trace.get(), name + "/step") && dataset_opens(w.trace.get(), name + "/time")) {
        w.trace_axis = std::string(kTrace) + "/" + name;
        w.trace_step = open_column(f, w.trace_axis + "/step", path);
        w.trace_time = open_column(f, w.trace_axis + "/time", path);
        w.trace_rows = std::min(w.trace_step.rows, w.trace_time.rows);  // the published samples
        break;
      }
    for (const auto& name : names) {
      Group g = open_group(w.trace.get(), name, path);
      if (w.trace_axis.empty()) {
        // Killed before the first column had its axis: start the trace afresh.
        if (H5Ldelete(w.trace.get(), name.c_str(), H5P_DEFAULT) < 0) fail(path, "cannot remove trace " + name);
        continue;
      }
      std::string moved_to;
      w.trace_value[name] = open_or_create_value(f, w.trace.get(), name, g, kTraceChunk, path, &moved_to);
      // The axis column set aside keeps the axis (its step and time are intact).
      if (!moved_to.empty() && w.trace_axis == std::string(kTrace) + "/" + name) w.trace_axis = moved_to;
      for (const char* axis : {"step", "time"})
        if (!hdf5::exists(g.get(), axis)) hard_link(f, w.trace_axis + "/" + axis, g.get(), axis, path);
    }
  }
  w.flush_file();
  return std::unique_ptr<H5mdWriter>(new H5mdWriter(std::move(impl)));
}

void H5mdWriter::append(const Frame& frame) {
  hdf5::silence_errors();
  Impl& w = *impl_;
  w.check_usable();
  const auto k = static_cast<std::int64_t>(w.frames);
  if (frame.position.size() != w.n)
    throw FormatError(w.path, "has " + std::to_string(frame.position.size()) + " positions, expected " +
                                  std::to_string(w.n), k);
  std::size_t bad = 0;
  if (!all_finite(frame.position, bad))
    throw FormatError(w.path, "particle " + std::to_string(bad) + ": position is not finite", k);
  if (w.options.write_velocities) {
    if (frame.velocity.size() != w.n)
      throw FormatError(w.path, "has " + std::to_string(frame.velocity.size()) + " velocities, expected " +
                                    std::to_string(w.n), k);
    if (!all_finite(frame.velocity, bad))
      throw FormatError(w.path, "particle " + std::to_string(bad) + ": velocity is not finite", k);
  }
  if (!frame.box.valid()) throw FormatError(w.path, "box is empty", k);
  for (const auto& [name, v] : frame.observables)
    if (!plain_name(name) || name == "phase")
      throw FormatError(w.path, "observable name '" + name + "' cannot be stored", k);

  w.broken = true;  // until both phases went through
  const hsize_t at = w.frames;
  // Phase 1: every value of the frame, flushed. A kill here leaves step/time one row
  // shorter than the values: readers do not count the frame.
  write_frame_chunk(w.position, at, frame.position, w.deflater.get(), w.path, "position");
  if (w.options.write_velocities) write_frame_chunk(w.velocity, at, frame.velocity, w.deflater.get(), w.path, "velocity");
  const Vec3& e = frame.box.edges();
  const double matrix[9] = {e[0], 0.0, 0.0, 0.0, e[1], 0.0, 0.0, 0.0, e[2]};
  write_rows(w.edges, at, 1, H5T_NATIVE_DOUBLE, matrix, w.path, "box");
  const auto phase = static_cast<std::int32_t>(frame.phase);
  write_rows(w.phase, at, 1, H5T_NATIVE_INT32, &phase, w.path, "phase");
  // Every observable gets a row in every frame (NaN when the frame lacks it), so that all
  // are as long as position, as readers that index them by frame (MDAnalysis) expect.
  for (const auto& [name, v] : frame.observables)
    if (!w.observable.count(name)) w.create_observable(name);
  for (auto& [name, col] : w.observable) {
    const auto it = frame.observables.find(name);
    write_scalars(col, at, {it != frame.observables.end() ? it->second : kNaN}, w.path, "observable " + name);
  }
  w.write_pending_trace_values();
  w.flush_file();
  // Phase 2: the pending trace samples' step and time publish them, flushed before the
  // frame's: a kill between the two flushes leaves the trace ahead of the frames, which
  // reopen() cuts back to the kept frames' steps. Published in one flush, a kill in it
  // could keep the frame and lose its samples, and appending after the resume then
  // shifted every later sample by one (the kill test caught that under load).
  w.publish_pending_trace();
  w.flush_file();
  // Phase 3: step and time publish the frame.
  write_rows(w.step, at, 1, H5T_NATIVE_INT64, &frame.step, w.path, "step");
  write_rows(w.time, at, 1, H5T_NATIVE_DOUBLE, &frame.time, w.path, "time");
  w.flush_file();
  w.frames = at + 1;
  w.broken = false;
}

void H5mdWriter::append_trace(std::int64_t step, double time, const std::map<std::string, double>& values) {
  Impl& w = *impl_;
  w.check_usable();
  for (const auto& [name, v] : values)
    if (!plain_name(name) || name == "step" || name == "time")
      throw FormatError(w.path, "trace name '" + name + "' cannot be stored");
  w.pending.push_back({step, time, values});
}

void H5mdWriter::flush() {
  hdf5::silence_errors();
  Impl& w = *impl_;
  w.check_usable();
  w.broken = true;
  if (!w.pending.empty()) {
    w.write_pending_trace_values();
    w.flush_file();
    w.publish_pending_trace();
  }
  w.flush_file();
  w.broken = false;
}

std::size_t H5mdWriter::frames_written() const { return impl_->frames; }

const std::string& H5mdWriter::path() const { return impl_->path; }

}  // namespace jamlines
