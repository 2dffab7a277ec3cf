// error: the one error type of every reader and writer, carrying file/frame/line context.
#pragma once

#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>

namespace jamlines {

/// Thrown by every reader and writer for malformed, truncated or inconsistent input.
/// what() is one line: "<file>: frame <k>: line <l>: <problem>" (parts absent when unknown).
class FormatError : public std::runtime_error {
 public:
  FormatError(std::string file, std::string problem, std::optional<std::int64_t> frame = std::nullopt,
              std::optional<std::int64_t> line = std::nullopt);
  const std::string& file() const { return file_; }
  const std::string& problem() const { return problem_; }
  std::optional<std::int64_t> frame() const { return frame_; }
  std::optional<std::int64_t> line() const { return line_; }

 private:
  std::string file_, problem_;
  std::optional<std::int64_t> frame_, line_;
};

}  // namespace jamlines
