// h5md_writer: the H5MD 1.1 layout of formats/SCHEMA.md in storage allocated up front.
//
// Crash safety (SCHEMA.md, "Crash safety") rests on one rule: once a file is built, no
// write moves or allocates anything in it. Every time-dependent dataset is one chunk
// spanning its whole capacity (frames or trace samples), allocated and filled (NaN, -1)
// when the file is built, unfiltered, with maxdims = capacity. An append then only
//  1. writes raw rows in place inside that chunk (no chunk cache: straight to the file),
//  2. grows the datasets' extents, an 8-byte field of each object header, and flushes;
// the frame is published last: first every dataset but position (and the trace), flushed,
// then position, flushed. A reader counts the shortest of position, step and time (MDAnalysis
// counts position), so a kill anywhere leaves only complete frames visible.
// What would allocate (the first frame or trace sample: HDF5 cannot allocate a chunk of an
// empty dataset; more room; a new column; dropping frames on resume) rebuilds the file:
// a complete copy under a temporary name, renamed over the file (atomic).
// The file uses the oldest format (superblock 0): it has no "open for writing" flag, so a
// writer's kill leaves nothing for h5clear to clear.
#include "formats/h5md_writer.hpp"

#include <fcntl.h>
#include <sys/resource.h>
#include <sys/statvfs.h>
#include <unistd.h>

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>
#include <vector>

#include "formats/error.hpp"
#include "formats/h5md_reader.hpp"
#include "formats/hdf5_handle.hpp"
#include "formats/test_point.hpp"

namespace jamlines {
namespace {

using hdf5::Dataset;
using hdf5::Dataspace;
using hdf5::File;
using hdf5::Group;
using hdf5::PropList;

constexpr std::size_t kDefaultFrames = 16;    ///< room of a file whose writer gave none
constexpr std::size_t kDefaultSamples = 256;  ///< trace samples, likewise
constexpr hsize_t kMaxChunkBytes = hsize_t{1} << 30;  ///< HDF5 allows < 4 GiB per chunk
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr std::int64_t kNoStep = -1;
constexpr std::int32_t kNoPhase = -1;

const char* const kPosition = "/particles/all/position";
const char* const kTrace = "/jamlines/trace";

/// One time-dependent dataset: `rows` visible of `capacity` allocated.
struct Column {
  Dataset ds;
  hsize_t rows = 0;
  hsize_t capacity = 0;       ///< maxdims[0]; 0 for an unlimited (older) dataset
  std::vector<hsize_t> tail;  ///< the other dimensions ([N][3], [3][3] or none)
  bool fixed = false;         ///< this layout: one unfiltered chunk row span = capacity
};

/// What a file is built with: its room and its columns.
struct Spec {
  std::string author = "jamlines";
  bool velocities = true;
  std::size_t frames = kDefaultFrames, samples = kDefaultSamples;
  std::set<std::string> observables, trace;
};

struct Sample {
  std::int64_t step;
  double time;
  std::map<std::string, double> values;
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

/// Dataset access without a chunk cache: every H5Dwrite goes to the file at once, before
/// the flush that publishes it (cached rows would reach the file in the same flush).
PropList direct_access() {
  PropList p(H5Pcreate(H5P_DATASET_ACCESS));
  H5Pset_chunk_cache(p.get(), H5D_CHUNK_CACHE_NSLOTS_DEFAULT, 0, H5D_CHUNK_CACHE_W0_DEFAULT);
  return p;
}

/// File access without HDF5's flock: readers may open the file while it is written (the
/// writer's own lock, WriterLock, keeps out a second writer only).
PropList unlocked_access(const std::string& path) {
  PropList p(H5Pcreate(H5P_FILE_ACCESS));
  if (!p || H5Pset_file_locking(p.get(), 0, 1) < 0) fail(path, "cannot prepare file access");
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

void hard_link(hid_t file, const std::string& target, hid_t loc, const std::string& name, const std::string& path) {
  if (H5Lcreate_hard(file, target.c_str(), loc, name.c_str(), H5P_DEFAULT, H5P_DEFAULT) < 0)
    fail(path, "cannot link " + name + " to " + target);
}

/// The chunk of a dataset [capacity][tail...]: all its rows, split along the particles
/// only where one chunk would exceed kMaxChunkBytes.
std::vector<hsize_t> chunk_of(hsize_t capacity, const std::vector<hsize_t>& tail, const std::string& path) {
  std::vector<hsize_t> chunk{capacity};
  chunk.insert(chunk.end(), tail.begin(), tail.end());
  hsize_t per_row = 8;
  for (std::size_t i = 1; i < tail.size(); ++i) per_row *= tail[i];
  if (capacity * per_row > kMaxChunkBytes) throw FormatError(path, "room for " + std::to_string(capacity) + " rows is too large");
  if (!tail.empty()) chunk[1] = std::clamp<hsize_t>(kMaxChunkBytes / (capacity * per_row), 1, tail[0]);
  return chunk;
}

/// A dataset [rows][tail...] with room for `capacity` rows, its one chunk allocated and
/// filled with `fill` at its first write (the builder writes every row it makes visible).
/// Not H5D_ALLOC_TIME_EARLY: with it HDF5 prepares a chunk-sized fill buffer on every
/// extent change (0.4 s per frame of 6000 particles in a room of 300).
Column create_column(hid_t loc, const std::string& name, hid_t file_type, hid_t fill_type, const void* fill,
                     std::vector<hsize_t> tail, hsize_t rows, hsize_t capacity, const std::string& path) {
  std::vector<hsize_t> dims{rows}, maxdims{capacity};
  dims.insert(dims.end(), tail.begin(), tail.end());
  maxdims.insert(maxdims.end(), tail.begin(), tail.end());
  const std::vector<hsize_t> chunk = chunk_of(capacity, tail, path);
  const Dataspace space(H5Screate_simple(static_cast<int>(dims.size()), dims.data(), maxdims.data()));
  const PropList dcpl = untimed(H5P_DATASET_CREATE);
  if (!space || !dcpl || H5Pset_chunk(dcpl.get(), static_cast<int>(chunk.size()), chunk.data()) < 0 ||
      H5Pset_alloc_time(dcpl.get(), H5D_ALLOC_TIME_INCR) < 0 || H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_ALLOC) < 0 ||
      H5Pset_fill_value(dcpl.get(), fill_type, fill) < 0)
    fail(path, "cannot prepare dataset " + name);
  const PropList dapl = direct_access();
  Column c;
  c.ds = Dataset(H5Dcreate2(loc, name.c_str(), file_type, space.get(), H5P_DEFAULT, dcpl.get(), dapl.get()));
  if (!c.ds) fail(path, "cannot create dataset " + name + " (a full disk?)");
  c.rows = rows;
  c.capacity = capacity;
  c.tail = std::move(tail);
  c.fixed = true;
  return c;
}

Column create_doubles(hid_t loc, const std::string& name, std::vector<hsize_t> tail, hsize_t rows, hsize_t capacity,
                      const std::string& path) {
  return create_column(loc, name, H5T_IEEE_F64LE, H5T_NATIVE_DOUBLE, &kNaN, std::move(tail), rows, capacity, path);
}

/// Grows an empty column to `rows` rows (its chunk is allocated at the first write).
void allocate(Column& c, hsize_t rows, const std::string& path) {
  if (rows == 0) return;
  std::vector<hsize_t> dims{rows};
  dims.insert(dims.end(), c.tail.begin(), c.tail.end());
  if (H5Dset_extent(c.ds.get(), dims.data()) < 0) fail(path, "cannot allocate room (a full disk?)");
  c.rows = rows;
}

/// Rows and room of a dataset; fixed when it is laid out as create_column does.
Column open_column(hid_t loc, const std::string& name, const std::string& path) {
  const PropList dapl = direct_access();
  Column c;
  c.ds = Dataset(H5Dopen2(loc, name.c_str(), dapl.get()));
  if (!c.ds) fail(path, "cannot open dataset " + name);
  const Dataspace space(H5Dget_space(c.ds.get()));
  const int rank = space ? H5Sget_simple_extent_ndims(space.get()) : -1;
  if (rank < 1) fail(path, "dataset " + name + " has no row dimension");
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank)), maxdims(dims.size());
  H5Sget_simple_extent_dims(space.get(), dims.data(), maxdims.data());
  c.rows = dims[0];
  c.capacity = maxdims[0] == H5S_UNLIMITED ? 0 : maxdims[0];
  c.tail.assign(dims.begin() + 1, dims.end());
  const PropList dcpl(H5Dget_create_plist(c.ds.get()));
  std::vector<hsize_t> chunk(dims.size());
  c.fixed = c.capacity > 0 && dcpl && H5Pget_layout(dcpl.get()) == H5D_CHUNKED && H5Pget_nfilters(dcpl.get()) == 0 &&
            H5Pget_chunk(dcpl.get(), rank, chunk.data()) == rank && chunk[0] == c.capacity;
  return c;
}

/// Writes `count` rows at row `at`, growing the visible extent to cover them (never
/// beyond the room: the caller has checked).
void put(Column& c, hsize_t at, hsize_t count, hid_t mem_type, const void* data, const std::string& path,
         const std::string& what) {
  if (count == 0) return;
  std::vector<hsize_t> start{at}, extent{count};
  for (const hsize_t d : c.tail) start.push_back(0), extent.push_back(d);
  if (at + count > c.rows) {
    std::vector<hsize_t> dims{at + count};
    dims.insert(dims.end(), c.tail.begin(), c.tail.end());
    if (H5Dset_extent(c.ds.get(), dims.data()) < 0) fail(path, "cannot extend " + what);
    c.rows = at + count;
  }
  const Dataspace fspace(H5Dget_space(c.ds.get()));
  const Dataspace mspace(H5Screate_simple(static_cast<int>(extent.size()), extent.data(), nullptr));
  if (!fspace || !mspace ||
      H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, extent.data(), nullptr) < 0 ||
      H5Dwrite(c.ds.get(), mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, data) < 0)
    fail(path, "cannot write " + what + " (a full disk?)");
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

/// The writer's claim on the file: an OFD lock (fcntl), which HDF5's flock of readers
/// does not conflict with, so h5py or jamlines can read a file being written while a
/// second writer (a --resume of a run still going) is refused.
class WriterLock {
 public:
  WriterLock() = default;
  explicit WriterLock(const std::string& path) {
    fd_ = ::open(path.c_str(), O_RDWR | O_CLOEXEC);
    if (fd_ < 0) throw FormatError(path, std::string("cannot open for writing: ") + std::strerror(errno));
    struct flock fl {};
    fl.l_type = F_WRLCK;
    fl.l_whence = SEEK_SET;
    if (::fcntl(fd_, F_OFD_SETLK, &fl) < 0) {
      ::close(fd_);
      fd_ = -1;
      throw FormatError(path, "is being written by another process (a jamlines-produce still running?): let it end first");
    }
  }
  ~WriterLock() {
    if (fd_ >= 0) ::close(fd_);
  }
  WriterLock(WriterLock&& o) noexcept : fd_(std::exchange(o.fd_, -1)) {}
  WriterLock& operator=(WriterLock&& o) noexcept {
    std::swap(fd_, o.fd_);
    return *this;
  }

 private:
  int fd_ = -1;
};

std::string temporary_of(const std::string& path) { return path + ".tmp"; }

void rename_over(const std::string& from, const std::string& to) {
  std::error_code ec;
  std::filesystem::rename(from, to, ec);
  if (ec) throw FormatError(to, "cannot replace the file by its new copy " + from + ": " + ec.message());
}

}  // namespace

struct H5mdWriter::Impl {
  std::string path;
  Spec spec;
  std::size_t n = 0;
  WriterLock lock;
  File file;
  Column position, velocity, edges, phase, step, time;
  std::map<std::string, Column> observable;  ///< /observables/<name>/value
  std::map<std::string, Column> trace_value;  ///< /jamlines/trace/<name>/value
  Column trace_step, trace_time;              ///< shared by every trace column
  std::vector<Sample> pending;                ///< trace samples not yet in the file
  bool broken = false;                        ///< an earlier write failed: the file state is unknown

  hsize_t frames() const { return position.rows; }
  hsize_t samples() const { return trace_step.ds ? trace_step.rows : 0; }

  void flush_file() {
    if (H5Fflush(file.get(), H5F_SCOPE_GLOBAL) < 0) fail(path, "cannot flush (a full disk?)");
  }

  void check_usable() const {
    if (broken) throw FormatError(path, "writer is unusable after an earlier write error");
  }

  /// Room in place for the pending samples: allocated (not empty), large enough, every name.
  bool room_for_pending() const {
    if (pending.empty()) return true;
    if (samples() == 0 || samples() + pending.size() > trace_step.capacity) return false;
    for (const auto& s : pending)
      for (const auto& [name, v] : s.values)
        if (!trace_value.count(name)) return false;
    return true;
  }

  bool room_for(const Frame& f) const {
    if (frames() == 0 || frames() + 1 > position.capacity) return false;
    for (const auto& [name, v] : f.observables)
      if (!observable.count(name)) return false;
    return room_for_pending();
  }

  /// Every value of frame `f` at row `at` but its positions, which publish it.
  void write_frame_values(const Frame& f, hsize_t at) {
    if (spec.velocities) put(velocity, at, 1, H5T_NATIVE_DOUBLE, f.velocity.data(), path, "velocity");
    const Vec3& e = f.box.edges();
    const double matrix[9] = {e[0], 0.0, 0.0, 0.0, e[1], 0.0, 0.0, 0.0, e[2]};
    put(edges, at, 1, H5T_NATIVE_DOUBLE, matrix, path, "box");
    const auto ph = static_cast<std::int32_t>(f.phase);
    put(phase, at, 1, H5T_NATIVE_INT32, &ph, path, "phase");
    // Every observable gets a row in every frame (NaN when the frame lacks it), so that all
    // are as long as position, as readers that index them by frame (MDAnalysis) expect.
    for (auto& [name, col] : observable) {
      const auto it = f.observables.find(name);
      const double v = it != f.observables.end() ? it->second : kNaN;
      put(col, at, 1, H5T_NATIVE_DOUBLE, &v, path, "observable " + name);
    }
  }

  /// The frame's element position: value, step and time, which publish it. MDAnalysis
  /// counts the frames by position/value and iterates until position/step ends: the two
  /// must grow in the same flush (their object headers lie side by side: one write).
  void write_position(const Frame& f, hsize_t at) {
    put(position, at, 1, H5T_NATIVE_DOUBLE, f.position.data(), path, "position");
    put(step, at, 1, H5T_NATIVE_INT64, &f.step, path, "step");
    put(time, at, 1, H5T_NATIVE_DOUBLE, &f.time, path, "time");
  }

  /// Samples `s` from row `at` of the trace (NaN where a sample lacks a column).
  void write_samples(hsize_t at, const std::vector<Sample>& s) {
    if (s.empty()) return;
    for (auto& [name, col] : trace_value) {
      std::vector<double> v(s.size(), kNaN);
      for (std::size_t i = 0; i < s.size(); ++i)
        if (const auto it = s[i].values.find(name); it != s[i].values.end()) v[i] = it->second;
      put(col, at, v.size(), H5T_NATIVE_DOUBLE, v.data(), path, "trace " + name);
    }
    std::vector<std::int64_t> steps;
    std::vector<double> times;
    for (const auto& x : s) steps.push_back(x.step), times.push_back(x.time);
    put(trace_step, at, steps.size(), H5T_NATIVE_INT64, steps.data(), path, "trace step");
    put(trace_time, at, times.size(), H5T_NATIVE_DOUBLE, times.data(), path, "trace time");
  }

  void write_pending() {
    write_samples(samples(), pending);
    pending.clear();
  }

  /// Rebuilds the file with room for `extra` (may be null) and the pending samples, which
  /// it then holds.
  void rebuild_with(const Frame* extra);
};

namespace {

using Impl = H5mdWriter::Impl;

/// Builds a file at `path` with `frames` and `samples` rows allocated and visible (to be
/// written in place by the caller), every other row of the room allocated and filled.
std::unique_ptr<Impl> build(const std::string& path, const RunInfo& info, const Spec& s, hsize_t frames, hsize_t samples) {
  auto impl = std::make_unique<Impl>();
  Impl& w = *impl;
  w.path = path;
  w.spec = s;
  w.n = info.size();
  // The root group untimed too, as every other object (untimed): two runs give the same
  // bytes. Default library-version bounds: the oldest format (superblock 0).
  const PropList fcpl = untimed(H5P_FILE_CREATE);
  const PropList fapl = unlocked_access(path);
  w.file = File(H5Fcreate(path.c_str(), H5F_ACC_TRUNC, fcpl.get(), fapl.get()));
  if (!w.file) fail(path, "cannot create file");
  const hid_t f = w.file.get();

  // /h5md: version, author, creator (H5MD 1.1, section "H5MD metadata").
  {
    Group h5md = create_group(f, "h5md", path);
    Group author = create_group(h5md.get(), "author", path);
    Group creator = create_group(h5md.get(), "creator", path);
    if (!hdf5::write_attribute(h5md.get(), "version", std::vector<std::int32_t>{1, 1}) ||
        !hdf5::write_attribute(author.get(), "name", s.author) ||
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
  const hsize_t n = w.n, room = s.frames;
  {
    // Empty first, allocated after, time first (the group's first link allocates its
    // symbol table node right behind it): the object headers of value and step then lie
    // side by side, and the flush that publishes a frame writes them in one write, value
    // first (time before both: a longer time is harmless). MDAnalysis counts frames by
    // value and iterates until step ends, so it must never see step longer than value.
    Group pos = create_group(all.get(), "position", path);
    w.time = create_doubles(pos.get(), "time", {}, 0, room, path);
    w.position = create_doubles(pos.get(), "value", {n, 3}, 0, room, path);
    w.step = create_column(pos.get(), "step", H5T_STD_I64LE, H5T_NATIVE_INT64, &kNoStep, {}, 0, room, path);
    for (Column* c : {&w.position, &w.step, &w.time}) allocate(*c, frames, path);
  }
  auto link_axes = [&](const Group& g) {
    hard_link(f, std::string(kPosition) + "/step", g.get(), "step", path);
    hard_link(f, std::string(kPosition) + "/time", g.get(), "time", path);
  };
  if (s.velocities) {
    Group vel = create_group(all.get(), "velocity", path);
    w.velocity = create_doubles(vel.get(), "value", {n, 3}, frames, room, path);
    link_axes(vel);
  }
  {
    Group box = create_group(all.get(), "box", path);
    if (!hdf5::write_attribute(box.get(), "dimension", std::int32_t{3}) ||
        !hdf5::write_fixed_strings(box.get(), "boundary", {"periodic", "periodic", "periodic"}))
      fail(path, "cannot write box attributes");
    Group edges = create_group(box.get(), "edges", path);
    // [T][3][3]: the matrix form, the one MDAnalysis' H5MDReader takes the box from.
    w.edges = create_doubles(edges.get(), "value", {3, 3}, frames, room, path);
    link_axes(edges);
  }

  // /observables: phase and every named observable, all as long as the frames.
  {
    Group obs = create_group(f, "observables", path);
    Group ph = create_group(obs.get(), "phase", path);
    w.phase = create_column(ph.get(), "value", H5T_STD_I32LE, H5T_NATIVE_INT32, &kNoPhase, {}, frames, room, path);
    link_axes(ph);
    for (const auto& name : s.observables) {
      Group g = create_group(obs.get(), name, path);
      w.observable[name] = create_doubles(g.get(), "value", {}, frames, room, path);
      link_axes(g);
    }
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

  // /jamlines/trace: outside /observables, which MDAnalysis reads as per-frame elements.
  // The first column owns the shared step and time (H5MD 1.1 allows shared axes).
  if (!s.trace.empty()) {
    Group jamlines = create_group(f, "jamlines", path);
    Group trace = create_group(jamlines.get(), "trace", path);
    const std::string axis = std::string(kTrace) + "/" + *s.trace.begin();
    const hsize_t troom = s.samples;
    for (const auto& name : s.trace) {
      Group g = create_group(trace.get(), name, path);
      w.trace_value[name] = create_doubles(g.get(), "value", {}, samples, troom, path);
      if (w.trace_step.ds) {
        hard_link(f, axis + "/step", g.get(), "step", path);
        hard_link(f, axis + "/time", g.get(), "time", path);
        continue;
      }
      w.trace_step = create_column(g.get(), "step", H5T_STD_I64LE, H5T_NATIVE_INT64, &kNoStep, {}, samples, troom, path);
      w.trace_time = create_doubles(g.get(), "time", {}, samples, troom, path);
    }
  }
  return impl;
}

/// Opens a file of this layout for writing in place.
/// Takes `lock` over only when it succeeds.
std::unique_ptr<Impl> open_in_place(const std::string& path, WriterLock&& lock) {
  auto impl = std::make_unique<Impl>();
  Impl& w = *impl;
  w.path = path;
  const PropList fapl = unlocked_access(path);
  w.file = File(H5Fopen(path.c_str(), H5F_ACC_RDWR, fapl.get()));
  if (!w.file) fail(path, "cannot open for appending");
  const hid_t f = w.file.get();
  w.position = open_column(f, std::string(kPosition) + "/value", path);
  w.step = open_column(f, std::string(kPosition) + "/step", path);
  w.time = open_column(f, std::string(kPosition) + "/time", path);
  w.edges = open_column(f, "/particles/all/box/edges/value", path);
  w.phase = open_column(f, "/observables/phase/value", path);
  if (w.position.tail.size() != 2 || w.position.tail[1] != 3) throw FormatError(path, "position is not [T][N][3]: cannot append");
  w.n = static_cast<std::size_t>(w.position.tail[0]);
  w.spec.frames = w.position.capacity;
  w.spec.velocities = hdf5::exists(f, "/particles/all/velocity/value");
  if (w.spec.velocities) w.velocity = open_column(f, "/particles/all/velocity/value", path);
  if (hdf5::exists(f, "/h5md/author"))
    if (const auto a = hdf5::read_string_attribute(Group(H5Gopen2(f, "/h5md/author", H5P_DEFAULT)).get(), "name");
        a && a->size() == 1)
      w.spec.author = a->front();
  const Group obs = open_group(f, "/observables", path);
  for (const auto& name : hdf5::child_names(obs.get()))
    if (name != "phase") {
      w.observable[name] = open_column(obs.get(), name + "/value", path);
      w.spec.observables.insert(name);
    }
  if (hdf5::exists(f, kTrace)) {
    const Group trace = open_group(f, kTrace, path);
    for (const auto& name : hdf5::child_names(trace.get())) {
      w.trace_value[name] = open_column(trace.get(), name + "/value", path);
      w.spec.trace.insert(name);
      if (!w.trace_step.ds) {
        w.trace_step = open_column(trace.get(), name + "/step", path);
        w.trace_time = open_column(trace.get(), name + "/time", path);
      }
    }
    w.spec.samples = w.trace_step.capacity;
  }
  w.lock = std::move(lock);
  return impl;
}

/// True when the file is of this layout and holds exactly `frames` frames and `samples`
/// trace samples in every dataset (a kill can leave some one row ahead of position).
bool exactly(const Impl& w, hsize_t frames, hsize_t samples) {
  auto ok = [](const Column& c, hsize_t rows) { return c.fixed && c.rows == rows; };
  if (!ok(w.position, frames) || !ok(w.step, frames) || !ok(w.time, frames) || !ok(w.edges, frames) ||
      !ok(w.phase, frames) || (w.spec.velocities && !ok(w.velocity, frames)))
    return false;
  for (const auto& [name, c] : w.observable)
    if (!ok(c, frames)) return false;
  if (!w.trace_step.ds) return samples == 0;
  if (!ok(w.trace_step, samples) || !ok(w.trace_time, samples)) return false;
  for (const auto& [name, c] : w.trace_value)
    if (!ok(c, samples)) return false;
  return true;
}

/// The room and columns of an existing file (of this layout or an older one).
Spec spec_of_file(const std::string& path) {
  File file(hdf5::open_read(path));
  if (!file) {
    hdf5::last_error();
    file = File(hdf5::open_swmr_read(path));  // an older file a SWMR writer left open
  }
  if (!file) fail(path, "cannot open");
  const hid_t f = file.get();
  Spec s;
  s.frames = s.samples = 0;
  auto room = [&](const std::string& name) {
    const Dataset ds(H5Dopen2(f, name.c_str(), H5P_DEFAULT));
    const Dataspace space(ds ? H5Dget_space(ds.get()) : H5I_INVALID_HID);
    hsize_t dims[4] = {0, 0, 0, 0}, maxdims[4] = {0, 0, 0, 0};
    if (!space || H5Sget_simple_extent_ndims(space.get()) < 1 || H5Sget_simple_extent_ndims(space.get()) > 4) return std::size_t{0};
    H5Sget_simple_extent_dims(space.get(), dims, maxdims);
    return maxdims[0] == H5S_UNLIMITED ? std::size_t{0} : static_cast<std::size_t>(maxdims[0]);
  };
  s.frames = room(std::string(kPosition) + "/value");
  s.velocities = hdf5::exists(f, "/particles/all/velocity/value");
  if (hdf5::exists(f, "/h5md/author"))
    if (const auto a = hdf5::read_string_attribute(Group(H5Gopen2(f, "/h5md/author", H5P_DEFAULT)).get(), "name");
        a && a->size() == 1)
      s.author = a->front();
  if (hdf5::exists(f, "/observables"))
    for (const auto& name : hdf5::child_names(Group(H5Gopen2(f, "/observables", H5P_DEFAULT)).get()))
      if (name != "phase" && hdf5::object_type(f, "/observables/" + name + "/value") == H5O_TYPE_DATASET)
        s.observables.insert(name);
  if (hdf5::exists(f, kTrace))
    for (const auto& name : hdf5::child_names(Group(H5Gopen2(f, kTrace, H5P_DEFAULT)).get()))
      if (hdf5::object_type(f, std::string(kTrace) + "/" + name + "/value") == H5O_TYPE_DATASET) {
        s.trace.insert(name);
        if (s.samples == 0) s.samples = room(std::string(kTrace) + "/" + name + "/step");
      }
  hdf5::last_error();
  return s;
}

/// Bytes a file built with `s` for `n` particles allocates (its chunks; metadata aside).
double room_bytes(const Spec& s, std::size_t n) {
  const double frame = 8.0 * (3.0 * static_cast<double>(n) * (s.velocities ? 2 : 1) + 9 + 2 + static_cast<double>(s.observables.size())) + 4;
  const double sample = 8.0 * (2.0 + static_cast<double>(s.trace.size()));
  return frame * static_cast<double>(s.frames) + (s.trace.empty() ? 0.0 : sample * static_cast<double>(s.samples));
}

/// Refuses, before HDF5 writes anything, a room that the disk (or the file-size limit)
/// cannot hold: the whole room is written when it is allocated.
void require_space(const std::string& path, const Spec& s, std::size_t n) {
  const double need = room_bytes(s, n) + (1 << 20);
  const std::filesystem::path dir = std::filesystem::absolute(path).parent_path();
  struct statvfs v {};
  double have = std::numeric_limits<double>::infinity();
  if (::statvfs(dir.c_str(), &v) == 0) have = static_cast<double>(v.f_bavail) * static_cast<double>(v.f_frsize);
  struct rlimit lim {};
  const bool limited = ::getrlimit(RLIMIT_FSIZE, &lim) == 0 && lim.rlim_cur != RLIM_INFINITY;
  if (need > have || (limited && need > static_cast<double>(lim.rlim_cur))) {
    const bool disk = need > have;
    throw FormatError(path, fmt::format("needs {:.1f} MB for its room of {} frames and {} trace samples, but {} {:.1f} MB: "
                                        "{} or write elsewhere",
                                        need / 1e6, s.frames, s.trace.empty() ? 0 : s.samples,
                                        disk ? "the disk has" : "the file-size limit (ulimit -f) is",
                                        (disk ? have : static_cast<double>(lim.rlim_cur)) / 1e6,
                                        disk ? "free space" : "raise the limit"));
  }
}

/// Room for `need` rows: the room given, doubled (at least) when it is too small.
std::size_t grown(std::size_t room, std::size_t need, std::size_t fallback) {
  if (room == 0) room = fallback;
  return need <= room ? room : std::max(2 * room, need);
}

/// Writes frames [0, keep) and trace samples [0, cut) of `path`, then `extra` (when not
/// null) and `pending`, into a new file built with `s` (grown to fit them) and renames it
/// over `path`: a kill leaves either the old file or the complete new one.
void rebuild_file(const std::string& path, std::size_t keep, std::size_t cut, Spec s, const Frame* extra,
                  const std::vector<Sample>& pending) {
  const std::string tmp = temporary_of(path);
  {
    H5mdReader reader(path);
    const auto trace = reader.read_trace();
    if (extra != nullptr)
      for (const auto& [name, v] : extra->observables) s.observables.insert(name);
    for (const auto& p : pending)
      for (const auto& [name, v] : p.values) s.trace.insert(name);
    for (const auto& [name, v] : trace)
      if (name != "step" && name != "time") s.trace.insert(name);
    const std::size_t frames = keep + (extra != nullptr ? 1 : 0), samples = cut + pending.size();
    s.frames = grown(s.frames, frames, kDefaultFrames);
    s.samples = grown(s.samples, samples, kDefaultSamples);
    require_space(path, s, reader.info().size());
    std::unique_ptr<Impl> b;
    try {
      b = build(tmp, reader.info(), s, frames, samples);
    } catch (const FormatError& e) {
      std::error_code ec;
      std::filesystem::remove(tmp, ec);
      throw FormatError(path, "cannot rebuild with room for its rows: " + e.problem());
    }
    auto write = [&](const Frame& fr, hsize_t at) {
      b->write_frame_values(fr, at);
      b->write_position(fr, at);
    };
    for (std::size_t k = 0; k < keep; ++k) write(reader.read_frame(k), k);
    if (extra != nullptr) write(*extra, keep);
    std::vector<Sample> kept;
    for (std::size_t j = 0; j < cut; ++j) {
      Sample x{static_cast<std::int64_t>(trace.at("step")[j]), trace.at("time")[j], {}};
      for (const auto& [name, v] : trace)
        if (name != "step" && name != "time") x.values[name] = v[j];
      kept.push_back(std::move(x));
    }
    b->write_samples(0, kept);
    b->write_samples(cut, pending);
    b->flush_file();
  }
  test_point("rebuild:written");
  rename_over(tmp, path);
}

}  // namespace

void H5mdWriter::Impl::rebuild_with(const Frame* extra) {
  const std::size_t keep = frames(), cut = samples();
  const Spec s = spec;
  file.reset();  // every handle closed before the reader opens the file
  for (Column* c : {&position, &velocity, &edges, &phase, &step, &time, &trace_step, &trace_time}) *c = Column{};
  observable.clear();
  trace_value.clear();
  rebuild_file(path, keep, cut, s, extra, pending);
  pending.clear();
  auto fresh = open_in_place(path, WriterLock(path));
  *this = std::move(*fresh);
}

H5mdWriter::H5mdWriter(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}

H5mdWriter::H5mdWriter(const std::string& path, const RunInfo& info, const H5mdWriterOptions& options) {
  hdf5::silence_errors();
  const std::size_t n = info.size();
  if (n == 0) throw FormatError(path, "cannot write a run without particles");
  if (info.species.size() != n)
    throw FormatError(path, "species has " + std::to_string(info.species.size()) + " entries but radius has " +
                                std::to_string(n));
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite(info.radius[i]) || info.radius[i] <= 0.0)
      throw FormatError(path, "particle " + std::to_string(i) + ": radius must be finite and > 0");
  for (const auto& [key, v] : info.parameters.all())
    if (!plain_name(key) || key == "jamlines_schema_version")
      throw FormatError(path, "parameter name '" + key + "' cannot be stored");
  Spec s;
  s.author = options.author;
  s.velocities = options.write_velocities;
  s.frames = options.frame_capacity > 0 ? options.frame_capacity : kDefaultFrames;
  s.samples = options.trace_capacity > 0 ? options.trace_capacity : kDefaultSamples;
  for (const auto& name : options.observables) {
    if (!plain_name(name) || name == "phase") throw FormatError(path, "observable name '" + name + "' cannot be stored");
    s.observables.insert(name);
  }
  for (const auto& name : options.trace_columns) {
    if (!plain_name(name) || name == "step" || name == "time") throw FormatError(path, "trace name '" + name + "' cannot be stored");
    s.trace.insert(name);
  }

  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) throw FormatError(path, "is a directory");
  if (std::filesystem::exists(path, ec) && !options.overwrite)
    throw FormatError(path, "file exists (pass overwrite to replace it)");
  // Built complete under a temporary name: a kill while it is built leaves no half file.
  const std::string tmp = temporary_of(path);
  try {
    build(tmp, info, s, 0, 0)->flush_file();
  } catch (...) {
    std::filesystem::remove(tmp, ec);
    throw;
  }
  rename_over(tmp, path);
  impl_ = open_in_place(path, WriterLock(path));
}

H5mdWriter::~H5mdWriter() {
  if (!impl_ || !impl_->file) return;
  try {
    if (!impl_->broken) flush();
  } catch (...) {
    // A destructor cannot report; the frames flushed before remain readable.
  }
}

std::unique_ptr<H5mdWriter> H5mdWriter::reopen(const std::string& path, std::size_t keep_frames,
                                               const H5mdWriterOptions& room) {
  hdf5::silence_errors();
  WriterLock lock(path);  // first: a writer still running must not see its file replaced
  std::size_t cut = 0;
  {
    // The reader validates the file and knows which frames are complete.
    H5mdReader reader(path);
    if (reader.schema_version() < 1 || reader.particle_group() != "all")
      throw FormatError(path, "not a jamlines H5MD file: cannot append to it");
    const std::size_t frames = reader.frame_count();
    if (keep_frames > frames)
      throw FormatError(path, "cannot keep " + std::to_string(keep_frames) + " frames: the file has " +
                                  std::to_string(frames) + " complete frames");
    // The trace keeps the samples up to the last kept frame's step (none without frames).
    const auto trace = reader.read_trace();
    const std::size_t samples = trace.count("step") ? trace.at("step").size() : 0;
    if (keep_frames > 0) {
      const auto last_step = static_cast<double>(reader.read_frame(keep_frames - 1).step);
      while (cut < samples && trace.at("step")[cut] <= last_step) ++cut;
    }
  }
  Spec want = spec_of_file(path);
  want.frames = std::max({want.frames, room.frame_capacity, keep_frames});
  want.samples = std::max({want.samples, room.trace_capacity, cut});
  const std::size_t names = want.observables.size() + want.trace.size();
  want.observables.insert(room.observables.begin(), room.observables.end());
  want.trace.insert(room.trace_columns.begin(), room.trace_columns.end());
  const bool more_names = want.observables.size() + want.trace.size() > names;

  try {
    auto impl = open_in_place(path, std::move(lock));
    if (exactly(*impl, keep_frames, cut) && !more_names && impl->spec.frames >= want.frames &&
        (impl->spec.trace.empty() || impl->spec.samples >= want.samples))
      return std::unique_ptr<H5mdWriter>(new H5mdWriter(std::move(impl)));
    lock = std::move(impl->lock);  // kept while the file is rebuilt
  } catch (const FormatError&) {
    hdf5::last_error();  // an older layout, or one a SWMR writer left open: rebuilt below
  }
  // Dropping rows in place would make HDF5 write fill values into them before their
  // extent shrinks on disk: a kill in between would leave blank frames. A copy cannot.
  rebuild_file(path, keep_frames, cut, want, nullptr, {});
  return std::unique_ptr<H5mdWriter>(new H5mdWriter(open_in_place(path, WriterLock(path))));
}

void H5mdWriter::append(const Frame& frame) {
  hdf5::silence_errors();
  Impl& w = *impl_;
  w.check_usable();
  const auto k = static_cast<std::int64_t>(w.frames());
  if (frame.position.size() != w.n)
    throw FormatError(w.path, "has " + std::to_string(frame.position.size()) + " positions, expected " +
                                  std::to_string(w.n), k);
  std::size_t bad = 0;
  if (!all_finite(frame.position, bad))
    throw FormatError(w.path, "particle " + std::to_string(bad) + ": position is not finite", k);
  if (w.spec.velocities) {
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

  test_point("frame:begin");
  w.broken = true;  // until the frame is published
  if (!w.room_for(frame)) {
    w.rebuild_with(&frame);  // the new file holds the frame
  } else {
    const hsize_t at = w.frames();
    // Everything but position first, flushed: a kill here leaves position one row
    // shorter than the rest, and every reader counts the frames by position.
    w.write_pending();
    w.write_frame_values(frame, at);
    test_point("frame:values-written");
    w.flush_file();
    test_point("frame:values-flushed");
    w.write_position(frame, at);
    test_point("frame:position-written");
    w.flush_file();
  }
  test_point("frame:published");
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
  if (!w.room_for_pending()) {
    w.rebuild_with(nullptr);
  } else if (!w.pending.empty()) {
    w.write_pending();
    test_point("trace:written");
  }
  w.flush_file();
  w.broken = false;
}

std::size_t H5mdWriter::frames_written() const { return impl_->frames(); }

const std::string& H5mdWriter::path() const { return impl_->path; }

}  // namespace jamlines
