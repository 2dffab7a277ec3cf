// fuzz_h5md: the H5MD reader (through open_any, as the command line opens files, and with
// the trace) on arbitrary bytes; seeded with jamlines' own files.
#include "formats/h5md_reader.hpp"
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = jamlines::fuzz::input_file(data, size);
  return jamlines::fuzz::guarded([&] {
    auto r = jamlines::open_any(path);
    jamlines::fuzz::read_through(*r);
    if (auto* h5 = dynamic_cast<jamlines::H5mdReader*>(r.get()); h5 && h5->has_trace()) h5->read_trace();
  });
}
