// hdf5_handle: the shared HDF5 helpers (error stack, existence checks, attributes).
#include "formats/hdf5_handle.hpp"

#include <algorithm>
#include <cstdio>
#include <cstring>

namespace jamlines::hdf5 {

void silence_errors() { H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr); }

namespace {
herr_t take_innermost(unsigned n, const H5E_error2_t* err, void* out) {
  // The walk goes from the innermost (the root cause) outwards: keep the first.
  if (n == 0 && err != nullptr && err->desc != nullptr) *static_cast<std::string*>(out) = err->desc;
  return 0;
}
}  // namespace

std::string last_error() {
  std::string msg;
  H5Ewalk2(H5E_DEFAULT, H5E_WALK_UPWARD, take_innermost, &msg);
  H5Eclear2(H5E_DEFAULT);
  // A failed system call comes as several lines with a timestamp: keep its cause.
  const std::string tag = "error message = '";
  if (const std::size_t at = msg.find(tag); at != std::string::npos) {
    const std::size_t end = msg.find('\'', at + tag.size());
    msg = msg.substr(0, msg.find(':')) + ": " + msg.substr(at + tag.size(), end - at - tag.size());
  }
  return msg.substr(0, msg.find('\n'));
}

hid_t open_read(const std::string& path) { return H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT); }

hid_t open_swmr_read(const std::string& path) {
  const PropList fapl(H5Pcreate(H5P_FILE_ACCESS));
  if (!fapl || H5Pset_metadata_read_attempts(fapl.get(), 16) < 0)
    return H5I_INVALID_HID;
  return H5Fopen(path.c_str(), H5F_ACC_RDONLY | H5F_ACC_SWMR_READ, fapl.get());
}

std::optional<std::uint64_t> superblock_file_size(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) return std::nullopt;
  static constexpr unsigned char kSignature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};
  unsigned char sb[64];
  std::optional<std::uint64_t> size;
  // The superblock is at 0 or after a user block of 512, 1024, 2048, ... bytes.
  for (long at = 0; at <= (1L << 30) && !size; at = at == 0 ? 512 : at * 2) {
    if (std::fseek(f, at, SEEK_SET) != 0 || std::fread(sb, 1, sizeof sb, f) < 24) break;
    if (std::memcmp(sb, kSignature, 8) != 0) continue;
    const unsigned version = sb[8];
    // Versions 0 and 1: byte 13 the size of offsets, addresses from 24 (v0) or 28 (v1):
    // base, free space, end of file. Versions 2 and 3: byte 9, addresses from 12: base,
    // superblock extension, end of file.
    const std::size_t width = version <= 1 ? sb[13] : sb[9];
    const std::size_t first = version == 0 ? 24 : version == 1 ? 28 : 12;
    if (version > 3 || (width != 4 && width != 8) || first + 3 * width > sizeof sb) break;
    const auto address = [&](std::size_t k) {
      std::uint64_t v = 0;
      for (std::size_t b = width; b-- > 0;) v = (v << 8) | sb[first + k * width + b];  // little endian
      return v;
    };
    size = address(0) + address(2);
  }
  std::fclose(f);
  return size;
}

bool exists(hid_t loc, const std::string& path) {
  // H5Lexists fails (rather than returning false) when an intermediate link is missing.
  std::size_t pos = 0;
  while (pos <= path.size()) {
    const std::size_t slash = path.find('/', pos);
    const std::string prefix = path.substr(0, slash);
    if (!prefix.empty() && prefix.back() != '/') {
      if (H5Lexists(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
      if (H5Oexists_by_name(loc, prefix.c_str(), H5P_DEFAULT) <= 0) return false;
    }
    if (slash == std::string::npos) break;
    pos = slash + 1;
  }
  return true;
}

H5O_type_t object_type(hid_t loc, const std::string& path) {
  if (!exists(loc, path)) return H5O_TYPE_UNKNOWN;
  H5O_info_t info;
  if (H5Oget_info_by_name2(loc, path.c_str(), &info, H5O_INFO_BASIC, H5P_DEFAULT) < 0) return H5O_TYPE_UNKNOWN;
  return info.type;
}

namespace {
herr_t collect_name(hid_t, const char* name, const H5L_info_t*, void* out) {
  static_cast<std::vector<std::string>*>(out)->emplace_back(name);
  return 0;
}
}  // namespace

std::vector<std::string> child_names(hid_t group) {
  std::vector<std::string> names;
  hsize_t idx = 0;
  if (H5Literate(group, H5_INDEX_NAME, H5_ITER_INC, &idx, collect_name, &names) < 0) return {};
  return names;
}

std::optional<std::vector<hsize_t>> dims_of(hid_t dataset) {
  Dataspace space(H5Dget_space(dataset));
  if (!space) return std::nullopt;
  const int rank = H5Sget_simple_extent_ndims(space.get());
  if (rank < 0) return std::nullopt;
  std::vector<hsize_t> dims(static_cast<std::size_t>(rank));
  if (rank > 0 && H5Sget_simple_extent_dims(space.get(), dims.data(), nullptr) < 0) return std::nullopt;
  return dims;
}

H5T_class_t dataset_class(hid_t dataset) {
  Datatype t(H5Dget_type(dataset));
  return t ? H5Tget_class(t.get()) : H5T_NO_CLASS;
}

H5T_class_t attribute_class(hid_t attr) {
  Datatype t(H5Aget_type(attr));
  return t ? H5Tget_class(t.get()) : H5T_NO_CLASS;
}

namespace {
/// Number of elements of an attribute's dataspace (1 for a scalar); nullopt on failure.
std::optional<std::size_t> element_count(hid_t attr) {
  Dataspace space(H5Aget_space(attr));
  if (!space) return std::nullopt;
  const hssize_t n = H5Sget_simple_extent_npoints(space.get());
  if (n < 0) return std::nullopt;
  return static_cast<std::size_t>(n);
}

Attribute open_attribute(hid_t obj, const std::string& name) {
  if (H5Aexists(obj, name.c_str()) <= 0) return Attribute();
  return Attribute(H5Aopen(obj, name.c_str(), H5P_DEFAULT));
}

template <typename T>
std::optional<std::vector<T>> read_numeric(hid_t obj, const std::string& name, hid_t memtype) {
  const Attribute a = open_attribute(obj, name);
  if (!a) return std::nullopt;
  const H5T_class_t c = attribute_class(a.get());
  if (c != H5T_INTEGER && c != H5T_FLOAT) return std::nullopt;
  const auto n = element_count(a.get());
  if (!n) return std::nullopt;
  std::vector<T> v(*n);
  if (*n > 0 && H5Aread(a.get(), memtype, v.data()) < 0) return std::nullopt;
  return v;
}

Attribute create_attribute(hid_t obj, const std::string& name, hid_t type, hid_t space) {
  if (H5Aexists(obj, name.c_str()) > 0) H5Adelete(obj, name.c_str());
  return Attribute(H5Acreate2(obj, name.c_str(), type, space, H5P_DEFAULT, H5P_DEFAULT));
}
}  // namespace

std::optional<std::vector<std::string>> read_string_attribute(hid_t obj, const std::string& name) {
  const Attribute a = open_attribute(obj, name);
  if (!a || attribute_class(a.get()) != H5T_STRING) return std::nullopt;
  const auto n = element_count(a.get());
  if (!n) return std::nullopt;
  const Datatype ftype(H5Aget_type(a.get()));
  if (!ftype) return std::nullopt;
  std::vector<std::string> out;
  const htri_t vlen = H5Tis_variable_str(ftype.get());
  if (vlen < 0) return std::nullopt;
  if (vlen > 0) {
    const Datatype mtype(H5Tcopy(H5T_C_S1));
    H5Tset_size(mtype.get(), H5T_VARIABLE);
    H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get()));
    std::vector<char*> ptrs(*n, nullptr);
    if (*n > 0 && H5Aread(a.get(), mtype.get(), ptrs.data()) < 0) {
      for (char* p : ptrs) H5free_memory(p);  // a read that fails part-way has allocated some strings
      return std::nullopt;
    }
    for (char* p : ptrs) out.emplace_back(p != nullptr ? p : "");
    const Dataspace space(H5Aget_space(a.get()));
    H5Dvlen_reclaim(mtype.get(), space.get(), H5P_DEFAULT, ptrs.data());
  } else {
    const std::size_t len = H5Tget_size(ftype.get());
    if (len == 0) return std::nullopt;
    const Datatype mtype(H5Tcopy(H5T_C_S1));
    H5Tset_size(mtype.get(), len);
    H5Tset_strpad(mtype.get(), H5T_STR_NULLPAD);
    H5Tset_cset(mtype.get(), H5Tget_cset(ftype.get()));
    std::vector<char> buf(len * *n, '\0');
    if (*n > 0 && H5Aread(a.get(), mtype.get(), buf.data()) < 0) return std::nullopt;
    for (std::size_t i = 0; i < *n; ++i) {
      const char* s = buf.data() + i * len;
      out.emplace_back(s, strnlen(s, len));
    }
  }
  return out;
}

std::optional<std::vector<std::int64_t>> read_int_attribute(hid_t obj, const std::string& name) {
  return read_numeric<std::int64_t>(obj, name, H5T_NATIVE_INT64);
}

std::optional<std::vector<double>> read_double_attribute(hid_t obj, const std::string& name) {
  return read_numeric<double>(obj, name, H5T_NATIVE_DOUBLE);
}

bool write_attribute(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v) {
  const hsize_t n = v.size();
  const Dataspace space(H5Screate_simple(1, &n, nullptr));
  const Attribute a = create_attribute(obj, name, H5T_STD_I32LE, space.get());
  return a && H5Awrite(a.get(), H5T_NATIVE_INT32, v.data()) >= 0;
}

bool write_attribute(hid_t obj, const std::string& name, std::int32_t v) {
  const Dataspace space(H5Screate(H5S_SCALAR));
  const Attribute a = create_attribute(obj, name, H5T_STD_I32LE, space.get());
  return a && H5Awrite(a.get(), H5T_NATIVE_INT32, &v) >= 0;
}

bool write_attribute(hid_t obj, const std::string& name, std::int64_t v) {
  const Dataspace space(H5Screate(H5S_SCALAR));
  const Attribute a = create_attribute(obj, name, H5T_STD_I64LE, space.get());
  return a && H5Awrite(a.get(), H5T_NATIVE_INT64, &v) >= 0;
}

bool write_attribute(hid_t obj, const std::string& name, double v) {
  const Dataspace space(H5Screate(H5S_SCALAR));
  const Attribute a = create_attribute(obj, name, H5T_IEEE_F64LE, space.get());
  return a && H5Awrite(a.get(), H5T_NATIVE_DOUBLE, &v) >= 0;
}

bool write_attribute(hid_t obj, const std::string& name, const std::string& v) {
  const Datatype type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  const Dataspace space(H5Screate(H5S_SCALAR));
  const Attribute a = create_attribute(obj, name, type.get(), space.get());
  const char* p = v.c_str();
  return a && H5Awrite(a.get(), type.get(), &p) >= 0;
}

bool write_fixed_strings(hid_t obj, const std::string& name, const std::vector<std::string>& v) {
  std::size_t len = 1;
  for (const auto& s : v) len = std::max(len, s.size());
  const Datatype type(H5Tcopy(H5T_C_S1));
  H5Tset_size(type.get(), len);
  H5Tset_strpad(type.get(), H5T_STR_NULLPAD);
  const hsize_t n = v.size();
  const Dataspace space(H5Screate_simple(1, &n, nullptr));
  std::vector<char> buf(len * v.size(), '\0');
  for (std::size_t i = 0; i < v.size(); ++i) std::memcpy(buf.data() + i * len, v[i].data(), v[i].size());
  const Attribute a = create_attribute(obj, name, type.get(), space.get());
  return a && H5Awrite(a.get(), type.get(), buf.data()) >= 0;
}

}  // namespace jamlines::hdf5
