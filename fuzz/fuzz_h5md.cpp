// fuzz_h5md: the H5MD reader (through open_any, as the command line opens files, and with
// the trace) on arbitrary bytes; seeded with jamlines' own files. After each input no HDF5
// object may be left open: a handle lost on an error path would keep the file open.
#include <hdf5.h>

#include "formats/h5md_reader.hpp"
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = jamlines::fuzz::input_file(data, size);
  jamlines::fuzz::guarded([&] {
    auto r = jamlines::open_any(path);
    jamlines::fuzz::read_through(*r);
    if (auto* h5 = dynamic_cast<jamlines::H5mdReader*>(r.get()); h5 && h5->has_trace()) h5->read_trace();
  });
  if (const ssize_t open = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_ALL); open > 0) {
    std::fprintf(stderr, "fuzz: %zd HDF5 objects left open\n", open);
    std::abort();
  }
  return 0;
}
