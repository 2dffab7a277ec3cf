// hdf5_handle: RAII ownership of HDF5 C API identifiers (hid_t) and the small typed
// helpers the H5MD writer and reader share. Internal to jamlines::formats.
#pragma once

#include <hdf5.h>

#include <cstdint>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace jamlines::hdf5 {

/// Owns one identifier and closes it with `Close` (H5Fclose, H5Dclose, ...). Move-only.
template <herr_t (*Close)(hid_t)>
class Handle {
 public:
  Handle() = default;
  explicit Handle(hid_t id) : id_(id) {}
  ~Handle() { reset(); }
  Handle(Handle&& o) noexcept : id_(std::exchange(o.id_, H5I_INVALID_HID)) {}
  Handle& operator=(Handle&& o) noexcept {
    if (this != &o) {
      reset();
      id_ = std::exchange(o.id_, H5I_INVALID_HID);
    }
    return *this;
  }
  Handle(const Handle&) = delete;
  Handle& operator=(const Handle&) = delete;

  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }
  explicit operator bool() const { return valid(); }
  void reset() {
    if (id_ >= 0) Close(id_);  // a failed close cannot be reported from a destructor
    id_ = H5I_INVALID_HID;
  }

 private:
  hid_t id_ = H5I_INVALID_HID;
};

using File = Handle<H5Fclose>;
using Group = Handle<H5Gclose>;
using Dataset = Handle<H5Dclose>;
using Dataspace = Handle<H5Sclose>;
using Datatype = Handle<H5Tclose>;
using Attribute = Handle<H5Aclose>;
using PropList = Handle<H5Pclose>;

/// Turns off HDF5's printing of its error stack for the calling thread (the thread-safe
/// library keeps one setting per thread); failures become FormatError instead.
void silence_errors();
/// The innermost message of the calling thread's HDF5 error stack, e.g. "file signature
/// not found" ("" when the stack is empty); clears the stack.
std::string last_error();

/// Opens `path` read-only.
hid_t open_read(const std::string& path);
/// Opens `path` read-only with SWMR read access (a file of the older SWMR layout whose
/// writer was killed or is still writing), with few metadata read attempts: HDF5 retries a block whose checksum
/// fails with a sleep that doubles each time, which with the default 100 SWMR attempts
/// never ends for a block that is really damaged (seen once after a SIGKILL in the kill
/// test); 16 attempts sleep at most ~65 us, enough for a writer that is mid-flush.
hid_t open_swmr_read(const std::string& path);

/// The size in bytes the file's superblock says it has (base address + end-of-file
/// address, superblock versions 0-3), read without the HDF5 library, so that a file HDF5
/// cannot open can be called truncated; nullopt when no superblock is found.
std::optional<std::uint64_t> superblock_file_size(const std::string& path);

/// True when `path` (relative to `loc`, "a/b/c") names an existing object; checks every
/// component so that a missing intermediate group is not an HDF5 failure.
bool exists(hid_t loc, const std::string& path);
/// H5O_TYPE_GROUP, H5O_TYPE_DATASET, ...; H5O_TYPE_UNKNOWN when absent or unreadable.
H5O_type_t object_type(hid_t loc, const std::string& path);
/// Names of the links of a group, in name order (empty when it cannot be iterated).
std::vector<std::string> child_names(hid_t group);
/// Dimensions of a dataset's dataspace (empty for a scalar); nullopt on failure.
std::optional<std::vector<hsize_t>> dims_of(hid_t dataset);
/// Type class of a dataset or attribute (H5T_NO_CLASS on failure).
H5T_class_t dataset_class(hid_t dataset);
H5T_class_t attribute_class(hid_t attr);

/// Attribute values with conversion to the requested type; nullopt when absent, of an
/// unconvertible class, or unreadable. Strings may be fixed- or variable-length.
std::optional<std::vector<std::string>> read_string_attribute(hid_t obj, const std::string& name);
std::optional<std::vector<std::int64_t>> read_int_attribute(hid_t obj, const std::string& name);
std::optional<std::vector<double>> read_double_attribute(hid_t obj, const std::string& name);

/// Writers of attributes; false on failure (the caller names file and attribute).
bool write_attribute(hid_t obj, const std::string& name, const std::vector<std::int32_t>& v);
bool write_attribute(hid_t obj, const std::string& name, std::int32_t v);
bool write_attribute(hid_t obj, const std::string& name, std::int64_t v);
bool write_attribute(hid_t obj, const std::string& name, double v);
/// A variable-length UTF-8 string scalar.
bool write_attribute(hid_t obj, const std::string& name, const std::string& v);
/// An array of fixed-length, NUL-padded ASCII strings (H5MD's box/boundary).
bool write_fixed_strings(hid_t obj, const std::string& name, const std::vector<std::string>& v);

}  // namespace jamlines::hdf5
