// fuzz_mercury_data: the MercuryDPM .data reader on arbitrary bytes.
#include "formats/mercury_data.hpp"
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = jamlines::fuzz::input_file(data, size);
  return jamlines::fuzz::guarded([&] {
    jamlines::MercuryDataReader r(path);
    jamlines::fuzz::read_through(r);
  });
}
