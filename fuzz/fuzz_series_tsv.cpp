// fuzz_series_tsv: the series.tsv reader (what transitions, fit and modulus read) on
// arbitrary bytes, and the table's accessors on what it returns.
#include <sstream>

#include "analysis/series_tsv.hpp"
#include "fuzz/fuzz_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return jamlines::fuzz::guarded([&] {
    std::istringstream in(std::string(reinterpret_cast<const char*>(data), size));
    const auto t = jamlines::analysis::read_series_tsv(in, "fuzz.tsv");
    for (const auto& c : t.columns) {
      volatile double sink = 0.0;
      for (double v : t.column(c)) sink = sink + v;
      (void)sink;
    }
    if (t.has("phi") && t.size() > 0) (void)t.value(t.size() - 1, "phi");
  });
}
