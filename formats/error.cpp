// error: formatting of FormatError's one-line message.
#include "formats/error.hpp"

namespace jamlines {
namespace {
std::string compose(const std::string& file, const std::string& problem, std::optional<std::int64_t> frame,
                    std::optional<std::int64_t> line) {
  std::string m = file.empty() ? std::string("<memory>") : file;
  if (frame) m += ": frame " + std::to_string(*frame);
  if (line) m += ": line " + std::to_string(*line);
  m += ": " + problem;
  return m;
}
}  // namespace

FormatError::FormatError(std::string file, std::string problem, std::optional<std::int64_t> frame,
                         std::optional<std::int64_t> line)
    : std::runtime_error(compose(file, problem, frame, line)),
      file_(std::move(file)),
      problem_(std::move(problem)),
      frame_(frame),
      line_(line) {}

}  // namespace jamlines
