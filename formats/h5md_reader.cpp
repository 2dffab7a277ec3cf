// h5md_reader: reads H5MD 1.1 trajectories (jamlines' schema in formats/SCHEMA.md and
// the variants other H5MD writers produce) into RunInfo and Frames, validating as it goes.
#include "formats/h5md_reader.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>
#include <optional>
#include <set>
#include <stdexcept>
#include <unordered_map>

#include "formats/error.hpp"
#include "formats/hdf5_handle.hpp"
#include "formats/read_options.hpp"

namespace jamlines {
namespace {

using hdf5::Dataset;
using hdf5::Dataspace;
using hdf5::File;
using hdf5::Group;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
const char* const kTrace = "/jamlines/trace";  ///< the fine time series (SCHEMA.md)

[[noreturn]] void fail(const std::string& path, const std::string& what, std::optional<std::int64_t> frame = {}) {
  const std::string h5 = hdf5::last_error();
  throw FormatError(path, h5.empty() ? what : what + " (HDF5: " + h5 + ")", frame);
}

bool numeric(H5T_class_t c) { return c == H5T_INTEGER || c == H5T_FLOAT; }

/// Reads a whole numeric dataset, converted to T (float32 -> double, any int -> int64).
template <typename T>
std::vector<T> read_all(hid_t ds, hid_t mem_type, std::size_t count, const std::string& path, const std::string& what) {
  std::vector<T> v(count);
  if (count > 0 && H5Dread(ds, mem_type, H5S_ALL, H5S_ALL, H5P_DEFAULT, v.data()) < 0) fail(path, "cannot read " + what);
  return v;
}

/// Reads rows [row, row + 1) of a dataset whose first dimension counts frames.
void read_row(hid_t ds, const std::vector<hsize_t>& dims, hsize_t row, hid_t mem_type, void* out,
              const std::string& path, const std::string& what, std::int64_t frame) {
  std::vector<hsize_t> start(dims.size(), 0), count(dims);
  start[0] = row;
  count[0] = 1;
  const Dataspace fspace(H5Dget_space(ds));
  const Dataspace mspace(H5Screate_simple(static_cast<int>(count.size()), count.data(), nullptr));
  if (!fspace || !mspace ||
      H5Sselect_hyperslab(fspace.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(), nullptr) < 0 ||
      H5Dread(ds, mem_type, mspace.get(), fspace.get(), H5P_DEFAULT, out) < 0)
    fail(path, "cannot read " + what, frame);
}

std::size_t product(const std::vector<hsize_t>& dims, std::size_t from) {
  std::size_t p = 1;
  for (std::size_t i = from; i < dims.size(); ++i) p *= static_cast<std::size_t>(dims[i]);
  return p;
}

std::string shape(const std::vector<hsize_t>& dims) {
  std::string s;
  for (const hsize_t d : dims) {
    s += '[';  // appended piecewise: GCC 12 warns (falsely, -Wrestrict) on "[" + str + "]"
    s += std::to_string(d);
    s += ']';
  }
  return s.empty() ? "scalar" : s;
}

/// A time-dependent element of H5MD (a group with step, time and value). `length` is
/// the number of complete samples: the shortest of value, step and time.
struct Element {
  std::string name;  ///< path in the file, for messages
  Dataset value;
  std::vector<hsize_t> dims;  ///< of value; dims[0] is the number of samples written
  std::vector<std::int64_t> step;
  std::vector<double> time;
  std::size_t length = 0;
};

/// step or time of an element: an array [L], or H5MD's fixed-interval form (a scalar
/// interval with an optional "offset" attribute) expanded over `samples`.
template <typename T>
std::vector<T> read_axis(hid_t group, const std::string& name, std::size_t samples, hid_t mem_type,
                         const std::string& path, const std::string& where) {
  const Dataset ds(H5Dopen2(group, name.c_str(), H5P_DEFAULT));
  if (!ds) fail(path, where + "/" + name + " is missing");
  const auto dims = hdf5::dims_of(ds.get());
  if (!dims || !numeric(hdf5::dataset_class(ds.get())) || dims->size() > 1)
    fail(path, where + "/" + name + " is not a numeric scalar or 1-D dataset");
  if (dims->size() == 1) return read_all<T>(ds.get(), mem_type, static_cast<std::size_t>((*dims)[0]), path, where + "/" + name);
  const T interval = read_all<T>(ds.get(), mem_type, 1, path, where + "/" + name)[0];
  T offset = 0;
  if (mem_type == H5T_NATIVE_INT64) {
    if (const auto o = hdf5::read_int_attribute(ds.get(), "offset"); o && o->size() == 1) offset = static_cast<T>((*o)[0]);
  } else if (const auto o = hdf5::read_double_attribute(ds.get(), "offset"); o && o->size() == 1) {
    offset = static_cast<T>((*o)[0]);
  }
  std::vector<T> v(samples);
  for (std::size_t k = 0; k < samples; ++k) v[k] = offset + static_cast<T>(k) * interval;
  return v;
}

/// Opens the element at `where` (relative to `loc`); nullopt when it is not a group with a value.
std::optional<Element> open_element(hid_t loc, const std::string& where, const std::string& path) {
  if (hdf5::object_type(loc, where) != H5O_TYPE_GROUP || hdf5::object_type(loc, where + "/value") != H5O_TYPE_DATASET)
    return std::nullopt;
  const Group g(H5Gopen2(loc, where.c_str(), H5P_DEFAULT));
  if (!g) fail(path, "cannot open " + where);
  Element e;
  e.name = where;
  e.value = Dataset(H5Dopen2(g.get(), "value", H5P_DEFAULT));
  if (!e.value) fail(path, "cannot open " + where + "/value");
  const auto dims = hdf5::dims_of(e.value.get());
  if (!dims || dims->empty()) fail(path, where + "/value has no frame dimension");
  if (!numeric(hdf5::dataset_class(e.value.get()))) fail(path, where + "/value is not numeric");
  e.dims = *dims;
  const auto samples = static_cast<std::size_t>(e.dims[0]);
  e.step = read_axis<std::int64_t>(g.get(), "step", samples, H5T_NATIVE_INT64, path, where);
  e.time = read_axis<double>(g.get(), "time", samples, H5T_NATIVE_DOUBLE, path, where);
  e.length = std::min({samples, e.step.size(), e.time.size()});
  return e;
}

/// For each frame, the index of the element's sample that belongs to it (or -1). An
/// element sampled with the frames (jamlines links step/time to position's) maps by
/// index; otherwise a frame takes the sample with its step, or with `latest_before`
/// the last sample at or before its step (a box that holds until it changes; steps sorted).
std::vector<std::ptrdiff_t> map_to_frames(const Element& e, const std::vector<std::int64_t>& frame_steps,
                                          bool latest_before) {
  std::vector<std::ptrdiff_t> idx(frame_steps.size(), -1);
  const std::size_t common = std::min(e.length, frame_steps.size());
  if (std::equal(frame_steps.begin(), frame_steps.begin() + static_cast<std::ptrdiff_t>(common), e.step.begin())) {
    for (std::size_t k = 0; k < common; ++k) idx[k] = static_cast<std::ptrdiff_t>(k);
    if (!latest_before || common == e.length) return idx;
  }
  const bool sorted = std::is_sorted(e.step.begin(), e.step.begin() + static_cast<std::ptrdiff_t>(e.length));
  std::unordered_map<std::int64_t, std::ptrdiff_t> first;
  for (std::size_t j = e.length; j-- > 0;) first[e.step[j]] = static_cast<std::ptrdiff_t>(j);
  for (std::size_t k = 0; k < frame_steps.size(); ++k) {
    if (idx[k] >= 0) continue;
    if (const auto it = first.find(frame_steps[k]); it != first.end()) {
      idx[k] = it->second;
    } else if (latest_before && sorted) {
      const auto end = e.step.begin() + static_cast<std::ptrdiff_t>(e.length);
      idx[k] = std::upper_bound(e.step.begin(), end, frame_steps[k]) - e.step.begin() - 1;  // -1: none before
    }
  }
  return idx;
}

/// Edges from a [3] vector or a diagonal [3][3] matrix (orthorhombic boxes only).
Vec3 edges_from(const double* v, bool matrix, const std::string& path, std::optional<std::int64_t> frame) {
  if (!matrix) return {v[0], v[1], v[2]};
  const double scale = std::max({std::fabs(v[0]), std::fabs(v[4]), std::fabs(v[8])});
  for (const int i : {1, 2, 3, 5, 6, 7})
    if (!(std::fabs(v[i]) <= 1e-12 * scale))
      throw FormatError(path, "box edges matrix has off-diagonal entries: only orthorhombic boxes are supported", frame);
  return {v[0], v[4], v[8]};
}

Box make_box(const Vec3& e, const std::string& path, std::optional<std::int64_t> frame) {
  for (std::size_t a = 0; a < 3; ++a)
    if (!std::isfinite(e[a]) || e[a] <= 0.0)
      throw FormatError(path, "box edge " + std::to_string(a) + " is " + std::to_string(e[a]) +
                                  ": must be finite and > 0", frame);
  return Box(e);
}

/// True for a [3] or [3][3] shape (after the frame dimension when `skip` is 1).
bool edges_shape(const std::vector<hsize_t>& dims, std::size_t skip, bool& matrix) {
  if (dims.size() == skip + 1 && dims[skip] == 3) return !(matrix = false);
  if (dims.size() == skip + 2 && dims[skip] == 3 && dims[skip + 1] == 3) return (matrix = true);
  return false;
}

/// A time-independent per-particle dataset [N], or the first frame of a time-dependent
/// element whose value is [T][N] (H5MD allows either for species and radius).
template <typename T>
std::optional<std::vector<T>> read_per_particle(hid_t group, const std::string& name, hid_t mem_type,
                                                const std::string& path, const std::string& where,
                                                std::vector<std::string>& warnings) {
  const H5O_type_t type = hdf5::object_type(group, name);
  if (type == H5O_TYPE_DATASET) {
    const Dataset ds(H5Dopen2(group, name.c_str(), H5P_DEFAULT));
    const auto dims = ds ? hdf5::dims_of(ds.get()) : std::nullopt;
    if (!dims) fail(path, "cannot open " + where);
    if (dims->size() != 1 || !numeric(hdf5::dataset_class(ds.get())))
      fail(path, where + " must be a numeric [N] dataset, is " + shape(*dims));
    return read_all<T>(ds.get(), mem_type, static_cast<std::size_t>((*dims)[0]), path, where);
  }
  if (type == H5O_TYPE_GROUP) {
    auto e = open_element(group, name, path);
    if (!e || e->dims.size() != 2 || e->length == 0) fail(path, where + " is a group without a [T][N] value");
    std::vector<T> v(static_cast<std::size_t>(e->dims[1]));
    read_row(e->value.get(), e->dims, 0, mem_type, v.data(), path, where, 0);
    warnings.push_back(where + " is time-dependent: its first frame is used for the whole run");
    return v;
  }
  return std::nullopt;
}

}  // namespace

/// Why HDF5 cannot open a file that has its signature: cut short (its superblock says how
/// long it should be), or broken.
std::string unopenable_file(const std::string& path, const std::string& hdf5_error) {
  std::error_code ec;
  const auto size = std::filesystem::file_size(path, ec);
  const auto declared = hdf5::superblock_file_size(path);
  const std::string why = hdf5_error.empty() ? "" : " (HDF5: " + hdf5_error + ")";
  if (!ec && declared && size < *declared)
    return "truncated HDF5 file: it has " + std::to_string(size) + " bytes, its superblock says " +
           std::to_string(*declared) + " (a copy or transfer cut short?)" + why;
  if (!declared) return "not a readable HDF5 file: an HDF5 signature but no valid superblock after it" + why;
  return "cannot open the HDF5 file: its metadata is damaged" + why;
}

struct H5mdReader::Impl {
  std::string path;
  File file;
  std::vector<std::string> warnings;
  std::string group;  ///< particle group name
  int schema = 0;
  RunInfo info;
  std::size_t frames = 0;
  Element position;
  bool position_float32 = false;  ///< stored as float32: positions carry its rounding
  std::optional<Element> velocity;
  std::vector<std::ptrdiff_t> velocity_index;
  // Box: one for the run, or per frame from a time-dependent edges element.
  std::optional<Box> static_box;
  std::optional<Element> edges;
  bool edges_matrix = false;
  std::vector<std::ptrdiff_t> edges_index;
  std::vector<Phase> phase;                              ///< per frame
  std::map<std::string, std::vector<double>> observable;  ///< per frame, NaN = absent
  bool trace = false;

  void open_file();
  void read_h5md_metadata();
  void read_parameters();
  void read_particles();
  void read_box(hid_t particle_group);
  void read_species_radius(hid_t particle_group, std::size_t n);
  void read_observables();
};

void H5mdReader::Impl::open_file() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw FormatError(path, "no such file");
  if (fs::is_directory(st)) throw FormatError(path, "is a directory, not an H5MD file");
  if (const auto size = fs::file_size(path, ec); !ec && size == 0) throw FormatError(path, "empty file");
  if (H5Fis_hdf5(path.c_str()) <= 0) {
    hdf5::last_error();
    throw FormatError(path, "not an HDF5 file (no HDF5 signature)");
  }
  file = File(hdf5::open_read(path));
  if (!file) {
    // A writer of the older SWMR layout that was killed (or is still running) leaves the
    // file marked as open for writing; SWMR read access opens it as it is on disk.
    const std::string first = hdf5::last_error();
    file = File(hdf5::open_swmr_read(path));
    if (!file) {
      hdf5::last_error();
      throw FormatError(path, unopenable_file(path, first));
    }
    warnings.push_back("file was not closed by its writer (killed, or still writing): reading the frames it completed");
  }
}

void H5mdReader::Impl::read_h5md_metadata() {
  const hid_t f = file.get();
  if (hdf5::object_type(f, "/h5md") != H5O_TYPE_GROUP) {
    warnings.push_back("no /h5md group: not declared as H5MD, read as H5MD anyway");
    return;
  }
  const Group h5md(H5Gopen2(f, "/h5md", H5P_DEFAULT));
  const auto version = h5md ? hdf5::read_int_attribute(h5md.get(), "version") : std::nullopt;
  if (!version || version->size() != 2)
    warnings.push_back("/h5md has no version attribute [major, minor]");
  else if ((*version)[0] != 1)
    warnings.push_back("H5MD version " + std::to_string((*version)[0]) + "." + std::to_string((*version)[1]) +
                       " (this reader follows 1.1)");
}

void H5mdReader::Impl::read_parameters() {
  const hid_t f = file.get();
  if (hdf5::object_type(f, "/parameters") != H5O_TYPE_GROUP) return;
  const Group g(H5Gopen2(f, "/parameters", H5P_DEFAULT));
  if (!g) fail(path, "cannot open /parameters");
  H5O_info_t oi;
  if (H5Oget_info2(g.get(), &oi, H5O_INFO_NUM_ATTRS) < 0) fail(path, "cannot list /parameters");
  for (hsize_t i = 0; i < oi.num_attrs; ++i) {
    const ssize_t len = H5Aget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, nullptr, 0, H5P_DEFAULT);
    if (len < 0) fail(path, "cannot list /parameters");
    std::string name(static_cast<std::size_t>(len), '\0');
    H5Aget_name_by_idx(g.get(), ".", H5_INDEX_NAME, H5_ITER_INC, i, name.data(), name.size() + 1, H5P_DEFAULT);
    const hdf5::Attribute a(H5Aopen(g.get(), name.c_str(), H5P_DEFAULT));
    const H5T_class_t c = a ? hdf5::attribute_class(a.get()) : H5T_NO_CLASS;
    if (name == "jamlines_schema_version") {
      const auto v = hdf5::read_int_attribute(g.get(), name);
      if (!v || v->size() != 1) throw FormatError(path, "/parameters/jamlines_schema_version is not one integer");
      if ((*v)[0] < 1) throw FormatError(path, "invalid jamlines schema version " + std::to_string((*v)[0]));
      if ((*v)[0] > kH5mdSchemaVersion)
        throw FormatError(path, "jamlines schema version " + std::to_string((*v)[0]) +
                                    " is newer than this build of jamlines reads (" +
                                    std::to_string(kH5mdSchemaVersion) + "): update jamlines");
      schema = static_cast<int>((*v)[0]);
      continue;
    }
    if (c == H5T_INTEGER) {
      const auto v = hdf5::read_int_attribute(g.get(), name);
      if (v && v->size() == 1) {
        info.parameters.set(name, (*v)[0]);
        continue;
      }
    } else if (c == H5T_FLOAT) {
      const auto v = hdf5::read_double_attribute(g.get(), name);
      if (v && v->size() == 1) {
        info.parameters.set(name, (*v)[0]);
        continue;
      }
    } else if (c == H5T_STRING) {
      const auto v = hdf5::read_string_attribute(g.get(), name);
      if (v && v->size() == 1) {
        info.parameters.set(name, (*v)[0]);
        continue;
      }
    }
    warnings.push_back("parameter " + name + " is not a single integer, real or string: ignored");
  }
}

void H5mdReader::Impl::read_species_radius(hid_t pg, std::size_t n) {
  const std::string where = "/particles/" + group;
  auto radius = read_per_particle<double>(pg, "radius", H5T_NATIVE_DOUBLE, path, where + "/radius", warnings);
  auto species = read_per_particle<std::int64_t>(pg, "species", H5T_NATIVE_INT64, path, where + "/species", warnings);
  if (species && species->size() != n)
    throw FormatError(path, where + "/species has " + std::to_string(species->size()) + " particles but position has " +
                                std::to_string(n));
  if (radius && radius->size() != n)
    throw FormatError(path, where + "/radius has " + std::to_string(radius->size()) + " particles but position has " +
                                std::to_string(n));
  if (species) {
    for (const auto s : *species)
      if (s != 0 && s != 1) {
        if (!radius)
          throw FormatError(path, where + "/species has code " + std::to_string(s) +
                                      " (jamlines uses 0 large, 1 small) and there is no radius to derive species from");
        warnings.push_back(where + "/species has codes other than 0/1: species derived from radius instead");
        species.reset();
        break;
      }
  }
  if (!radius) {
    // A parameter may give the radii: jamlines' length unit is the large diameter
    // (r_L = 1/2) and delta = r_S / r_L; or one "radius" for every particle.
    const auto delta = info.parameters.get_double("delta");
    const auto r = info.parameters.get_double("radius");
    if (species && delta) {
      radius.emplace(n);
      for (std::size_t i = 0; i < n; ++i) (*radius)[i] = (*species)[i] == 1 ? 0.5 * *delta : 0.5;
      warnings.push_back("no radius dataset: radii from species and the parameter delta (r_L = 1/2)");
    } else if (r) {
      radius.emplace(n, *r);
      warnings.push_back("no radius dataset: every radius from the parameter radius");
    } else {
      throw FormatError(path, "no " + where + "/radius and no parameter (delta with species, or radius) to derive it from");
    }
  }
  for (std::size_t i = 0; i < n; ++i)
    if (!std::isfinite((*radius)[i]) || (*radius)[i] <= 0.0)
      throw FormatError(path, "particle " + std::to_string(i) + ": radius " + std::to_string((*radius)[i]) +
                                  " must be finite and > 0");
  info.radius = std::move(*radius);
  info.species.assign(n, Species::Large);
  if (species) {
    for (std::size_t i = 0; i < n; ++i) info.species[i] = (*species)[i] == 1 ? Species::Small : Species::Large;
    if (const auto bad = species_size_conflict(info.radius, info.species))
      throw FormatError(path, where + "/species makes small particles larger than large ones (particle " +
                                  std::to_string(bad->first) + ", small, has radius " +
                                  std::to_string(info.radius[bad->first]) + "; particle " + std::to_string(bad->second) +
                                  ", large, has " + std::to_string(info.radius[bad->second]) +
                                  "): jamlines' codes are 0 large, 1 small");
    return;
  }
  // Species from the radii: two distinct radii, the larger is Large; one radius, all Large.
  const std::set<double> distinct(info.radius.begin(), info.radius.end());
  if (distinct.size() > 2)
    throw FormatError(path, "no species and " + std::to_string(distinct.size()) +
                                " distinct radii: a bidisperse packing has at most two");
  const double large = *distinct.rbegin();
  for (std::size_t i = 0; i < n; ++i) info.species[i] = info.radius[i] == large ? Species::Large : Species::Small;
}

void H5mdReader::Impl::read_box(hid_t pg) {
  const std::string where = "/particles/" + group + "/box";
  if (hdf5::object_type(pg, "box") != H5O_TYPE_GROUP) throw FormatError(path, "no " + where + " group");
  const Group box(H5Gopen2(pg, "box", H5P_DEFAULT));
  if (!box) fail(path, "cannot open " + where);
  if (const auto dim = hdf5::read_int_attribute(box.get(), "dimension"); dim && !(dim->size() == 1 && (*dim)[0] == 3))
    throw FormatError(path, where + ": dimension is not 3: only 3-D packings are supported");
  const auto boundary = hdf5::read_string_attribute(box.get(), "boundary");
  if (!boundary) {
    warnings.push_back(where + " has no boundary attribute: taken as periodic");
  } else {
    if (boundary->size() != 3) throw FormatError(path, where + ": boundary must name 3 axes");
    for (std::size_t a = 0; a < 3; ++a)
      if ((*boundary)[a] != "periodic")
        throw FormatError(path, where + ": boundary of axis " + std::to_string(a) + " is '" + (*boundary)[a] +
                                    "': only periodic boxes are supported");
  }
  const H5O_type_t type = hdf5::object_type(box.get(), "edges");
  if (type == H5O_TYPE_DATASET) {
    const Dataset ds(H5Dopen2(box.get(), "edges", H5P_DEFAULT));
    const auto dims = ds ? hdf5::dims_of(ds.get()) : std::nullopt;
    if (!dims || !edges_shape(*dims, 0, edges_matrix) || !numeric(hdf5::dataset_class(ds.get())))
      fail(path, where + "/edges must be a numeric [3] or [3][3] dataset");
    const auto v = read_all<double>(ds.get(), H5T_NATIVE_DOUBLE, product(*dims, 0), path, where + "/edges");
    static_box = make_box(edges_from(v.data(), edges_matrix, path, std::nullopt), path, std::nullopt);
    return;
  }
  if (type != H5O_TYPE_GROUP) throw FormatError(path, "no " + where + "/edges");
  edges = open_element(box.get(), "edges", path);
  if (!edges || !edges_shape(edges->dims, 1, edges_matrix))
    throw FormatError(path, where + "/edges/value must be [T][3] or [T][3][3]");
  edges_index = map_to_frames(*edges, position.step, true);
}

void H5mdReader::Impl::read_particles() {
  const hid_t f = file.get();
  if (hdf5::object_type(f, "/particles") != H5O_TYPE_GROUP)
    throw FormatError(path, "no /particles group: not an H5MD particle trajectory");
  const Group particles(H5Gopen2(f, "/particles", H5P_DEFAULT));
  if (!particles) fail(path, "cannot open /particles");
  if (hdf5::object_type(particles.get(), "all") == H5O_TYPE_GROUP) {
    group = "all";
  } else {
    for (const auto& name : hdf5::child_names(particles.get()))
      if (hdf5::object_type(particles.get(), name) == H5O_TYPE_GROUP) {
        group = name;
        break;
      }
    if (group.empty()) throw FormatError(path, "/particles holds no particle group");
    warnings.push_back("no /particles/all: reading /particles/" + group);
  }
  const Group pg(H5Gopen2(particles.get(), group.c_str(), H5P_DEFAULT));
  if (!pg) fail(path, "cannot open /particles/" + group);
  const std::string where = "/particles/" + group;

  auto pos = open_element(pg.get(), "position", path);
  if (!pos) throw FormatError(path, "no " + where + "/position (a group with step, time and value)");
  position = std::move(*pos);
  if (position.dims.size() != 3 || position.dims[2] != 3)
    throw FormatError(path, where + "/position/value must be [T][N][3], is " + shape(position.dims));
  {
    const hdf5::Datatype t(H5Dget_type(position.value.get()));
    position_float32 = t && H5Tget_class(t.get()) == H5T_FLOAT && H5Tget_size(t.get()) <= 4;
  }
  frames = position.length;
  if (position.dims[0] != frames)
    warnings.push_back(where + "/position has " + std::to_string(position.dims[0]) + " values but " +
                       std::to_string(std::min(position.step.size(), position.time.size())) +
                       " steps/times: the incomplete frames are ignored");
  position.step.resize(frames);
  position.time.resize(frames);
  const auto n = static_cast<std::size_t>(position.dims[1]);

  read_species_radius(pg.get(), n);
  read_box(pg.get());

  velocity = open_element(pg.get(), "velocity", path);
  if (velocity) {
    if (velocity->dims.size() != 3 || velocity->dims[1] != n || velocity->dims[2] != 3)
      throw FormatError(path, where + "/velocity/value must be [T][" + std::to_string(n) + "][3], is " +
                                  shape(velocity->dims));
    velocity_index = map_to_frames(*velocity, position.step, false);
    const auto missing = std::count(velocity_index.begin(), velocity_index.end(), -1);
    if (missing > 0)
      warnings.push_back(where + "/velocity misses " + std::to_string(missing) + " of the frames: they have no velocity");
  } else if (hdf5::exists(pg.get(), "velocity")) {
    throw FormatError(path, where + "/velocity is not a group with step, time and value");
  }
}

void H5mdReader::Impl::read_observables() {
  phase.assign(frames, Phase::Unknown);
  const hid_t f = file.get();
  if (hdf5::object_type(f, kTrace) == H5O_TYPE_GROUP) {
    const Group t(H5Gopen2(f, kTrace, H5P_DEFAULT));
    trace = t && !hdf5::child_names(t.get()).empty();
  }
  if (hdf5::object_type(f, "/observables") != H5O_TYPE_GROUP) return;
  const Group g(H5Gopen2(f, "/observables", H5P_DEFAULT));
  if (!g) fail(path, "cannot open /observables");
  for (const auto& name : hdf5::child_names(g.get())) {
    // An observable a writer was killed while creating may lack its step or time: the
    // frames stay readable without it.
    std::optional<Element> e;
    try {
      e = open_element(g.get(), name, path);
    } catch (const FormatError& err) {
      warnings.push_back("/observables/" + name + " ignored: " + err.problem());
      continue;
    }
    if (!e) {
      warnings.push_back("/observables/" + name + " is not a time-dependent element: ignored");
      continue;
    }
    if (e->dims.size() != 1) {
      warnings.push_back("/observables/" + name + " is not a scalar per frame: ignored");
      continue;
    }
    const auto idx = map_to_frames(*e, position.step, false);
    const auto values = read_all<double>(e->value.get(), H5T_NATIVE_DOUBLE, static_cast<std::size_t>(e->dims[0]), path,
                                         "/observables/" + name);
    if (name == "phase") {
      for (std::size_t k = 0; k < frames; ++k) {
        if (idx[k] < 0) continue;
        const double c = values[static_cast<std::size_t>(idx[k])];
        if (c >= -1 && c <= 4 && c == std::floor(c)) {
          phase[k] = static_cast<Phase>(static_cast<int>(c));
        } else {
          throw FormatError(path, "/observables/phase has unknown code " + std::to_string(c),
                            static_cast<std::int64_t>(k));
        }
      }
      continue;
    }
    std::vector<double> per_frame(frames, kNaN);
    for (std::size_t k = 0; k < frames; ++k)
      if (idx[k] >= 0) per_frame[k] = values[static_cast<std::size_t>(idx[k])];
    observable[name] = std::move(per_frame);
  }
}

H5mdReader::H5mdReader(const std::string& path) : impl_(std::make_unique<Impl>()) {
  hdf5::silence_errors();
  Impl& r = *impl_;
  r.path = path;
  r.info.path = path;
  r.info.format = "h5md";
  try {
    r.open_file();
    r.read_h5md_metadata();
    r.read_parameters();
    r.read_particles();
    r.read_observables();
  } catch (const std::bad_alloc&) {
    throw FormatError(path, "dataset too large to read (inconsistent dimensions?)");
  } catch (const std::length_error&) {
    throw FormatError(path, "dataset too large to read (inconsistent dimensions?)");
  }
  warnings_ = std::move(r.warnings);
}

H5mdReader::~H5mdReader() = default;

const RunInfo& H5mdReader::info() const { return impl_->info; }

std::size_t H5mdReader::frame_count() const { return impl_->frames; }

int H5mdReader::schema_version() const { return impl_->schema; }

const std::string& H5mdReader::particle_group() const { return impl_->group; }

Frame H5mdReader::read_frame(std::size_t k) {
  hdf5::silence_errors();
  Impl& r = *impl_;
  if (k >= r.frames)
    throw std::out_of_range(r.path + ": frame " + std::to_string(k) + " requested, the file has " +
                            std::to_string(r.frames));
  const auto fk = static_cast<std::int64_t>(k);
  const std::size_t n = r.info.size();
  Frame fr;
  fr.step = r.position.step[k];
  fr.time = r.position.time[k];
  fr.phase = r.phase[k];
  if (r.static_box) {
    fr.box = *r.static_box;
  } else {
    const std::ptrdiff_t j = r.edges_index[k];
    if (j < 0) throw FormatError(r.path, "no box edges at or before step " + std::to_string(fr.step), fk);
    double v[9];
    read_row(r.edges->value.get(), r.edges->dims, static_cast<hsize_t>(j), H5T_NATIVE_DOUBLE, v, r.path, "box edges", fk);
    fr.box = make_box(edges_from(v, r.edges_matrix, r.path, fk), r.path, fk);
  }
  fr.position.resize(n);
  double largest = 0.0;  // largest |coordinate| outside the box, for the float32 resolution
  read_row(r.position.value.get(), r.position.dims, k, H5T_NATIVE_DOUBLE, fr.position.data(), r.path, "position", fk);
  for (std::size_t i = 0; i < n; ++i) {
    Vec3& x = fr.position[i];
    if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2]))
      throw FormatError(r.path, "particle " + std::to_string(i) + ": position is not finite", fk);
    // Other writers may store unwrapped images or a box centred on 0.
    if (x[0] < 0.0 || x[1] < 0.0 || x[2] < 0.0 || x[0] >= fr.box.edge(0) || x[1] >= fr.box.edge(1) ||
        x[2] >= fr.box.edge(2)) {
      if (fr.box.edges_away(x) > Box::kMaxEdgesAway)
        throw FormatError(r.path, "particle " + std::to_string(i) + ": " + far_outside_message(fr.box, x), fk);
      largest = std::max({largest, std::fabs(x[0]), std::fabs(x[1]), std::fabs(x[2])});
      x = fr.box.wrap(x);
    }
  }
  // float32 positions are rounded to their ulp at the largest coordinate.
  if (r.position_float32) {
    for (const auto& e : fr.box.edges()) largest = std::max(largest, e);
    fr.position_resolution = std::ldexp(1.0, std::ilogb(largest) - 23);
  }
  if (r.velocity && r.velocity_index[k] >= 0) {
    fr.velocity.resize(n);
    read_row(r.velocity->value.get(), r.velocity->dims, static_cast<hsize_t>(r.velocity_index[k]), H5T_NATIVE_DOUBLE,
             fr.velocity.data(), r.path, "velocity", fk);
    for (std::size_t i = 0; i < n; ++i)
      if (!std::isfinite(fr.velocity[i][0]) || !std::isfinite(fr.velocity[i][1]) || !std::isfinite(fr.velocity[i][2]))
        throw FormatError(r.path, "particle " + std::to_string(i) + ": velocity is not finite", fk);
  }
  for (const auto& [name, values] : r.observable)
    if (!std::isnan(values[k])) fr.observables[name] = values[k];
  return fr;
}

bool H5mdReader::has_trace() const { return impl_->trace; }

std::map<std::string, std::vector<double>> H5mdReader::read_trace() {
  hdf5::silence_errors();
  Impl& r = *impl_;
  std::map<std::string, std::vector<double>> out;
  if (!r.trace) return out;
  const Group g(H5Gopen2(r.file.get(), kTrace, H5P_DEFAULT));
  if (!g) fail(r.path, std::string("cannot open ") + kTrace);
  std::optional<Element> axis;
  std::size_t length = std::numeric_limits<std::size_t>::max();
  std::map<std::string, Element> columns;
  for (const auto& name : hdf5::child_names(g.get())) {
    std::optional<Element> e;
    try {
      e = open_element(g.get(), name, r.path);
    } catch (const FormatError& err) {
      r.warnings.push_back(std::string(kTrace) + "/" + name + " ignored: " + err.problem());
      continue;
    }
    if (!e || e->dims.size() != 1 || name == "step" || name == "time") {
      r.warnings.push_back(std::string(kTrace) + "/" + name + " is not a scalar time series: ignored");
      continue;
    }
    length = std::min(length, e->length);
    if (!axis) {
      axis.emplace();
      axis->step = e->step;
      axis->time = e->time;
    } else if (!std::equal(axis->step.begin(),
                           axis->step.begin() + static_cast<std::ptrdiff_t>(std::min({axis->step.size(), e->step.size(), length})),
                           e->step.begin())) {
      throw FormatError(r.path, std::string(kTrace) + "/" + name + " has other steps than the rest of the trace");
    }
    columns.emplace(name, std::move(*e));
  }
  if (!axis) return out;
  for (auto& [name, e] : columns) {
    auto v = read_all<double>(e.value.get(), H5T_NATIVE_DOUBLE, static_cast<std::size_t>(e.dims[0]), r.path,
                              std::string(kTrace) + "/" + name);
    v.resize(length);
    out[name] = std::move(v);
  }
  std::vector<double> steps(length), times(length);
  for (std::size_t j = 0; j < length; ++j) {
    steps[j] = static_cast<double>(axis->step[j]);
    times[j] = axis->time[j];
  }
  out["step"] = std::move(steps);
  out["time"] = std::move(times);
  return out;
}

}  // namespace jamlines
