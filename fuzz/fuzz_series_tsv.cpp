// fuzz_series_tsv: the series.tsv reader (what transitions, fit and modulus read) on
// arbitrary bytes, from a file and from memory, and the table's accessors on what it returns.
#include <cstdio>
#include <cstdlib>
#include <optional>
#include <string_view>

#include "analysis/series_tsv.hpp"
#include "fuzz/fuzz_input.hpp"

namespace {

std::optional<jamlines::analysis::SeriesTable> read(bool from_file, const std::uint8_t* data, std::size_t size) {
  namespace ja = jamlines::analysis;
  try {
    if (from_file) return ja::read_series_tsv(jamlines::fuzz::input_file(data, size));
    return ja::read_series_tsv_text(std::string_view(reinterpret_cast<const char*>(data), size), "fuzz.tsv");
  } catch (const jamlines::FormatError&) {
    return std::nullopt;
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  return jamlines::fuzz::guarded([&] {
    const auto t = read(false, data, size);
    // The file and the same bytes in memory go through one parser: they must agree.
    const auto f = read(true, data, size);
    if (t.has_value() != f.has_value() || (t && (t->columns != f->columns || t->size() != f->size()))) {
      std::fprintf(stderr, "fuzz: series.tsv read from a file and from memory disagree\n");
      std::abort();
    }
    if (!t) return;
    for (const auto& c : t->columns) {
      volatile double sink = 0.0;
      for (double v : t->column(c)) sink = sink + v;
      (void)sink;
    }
    if (t->has("phi") && t->size() > 0) (void)t->value(t->size() - 1, "phi");
  });
}
