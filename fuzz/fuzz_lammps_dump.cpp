// fuzz_lammps_dump: the LAMMPS text-dump reader on arbitrary bytes.
#include "formats/lammps_dump.hpp"
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string& path = jamlines::fuzz::input_file(data, size);
  return jamlines::fuzz::guarded([&] {
    jamlines::LammpsDumpReader r(path);
    jamlines::fuzz::read_through(r);
  });
}
