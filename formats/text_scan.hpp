// text_scan: the shared machinery of the text-dump readers: a fast sequential line reader,
// whitespace tokenizing and std::from_chars number parsing (no iostreams: a 6000-atom
// frame must parse in a few ms).
#pragma once

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

namespace jamlines::text {

/// Opens `path` for binary reading; throws FormatError for a missing or unreadable file
/// or a directory. Returns the file's size in bytes.
std::uint64_t check_regular_file(const std::string& path);

/// Reads a file sequentially in large chunks and hands out one line at a time (without
/// its '\n' and a trailing '\r'), remembering each line's byte offset and 1-based number.
/// One pass over a file of any size, in constant memory.
class LineReader {
 public:
  explicit LineReader(const std::string& path);
  /// The next line, or nullopt at end of file. The view stays valid until the next call.
  std::optional<std::string_view> next();
  /// Byte offset of the start of the line last returned.
  std::uint64_t line_offset() const { return line_offset_; }
  /// Byte offset just past the line last returned (past its '\n' when it has one).
  std::uint64_t end_offset() const { return end_offset_; }
  /// 1-based number of the line last returned (0 before the first).
  std::int64_t line_number() const { return line_number_; }
  /// False when the line last returned ended at end of file without a '\n'.
  bool had_newline() const { return had_newline_; }

 private:
  bool refill();
  std::string path_;
  std::unique_ptr<std::FILE, int (*)(std::FILE*)> file_;
  std::vector<char> buf_;
  std::size_t begin_ = 0, end_ = 0;  // unread bytes are buf_[begin_, end_)
  std::uint64_t buf_offset_ = 0;     // file offset of buf_[0]
  std::uint64_t line_offset_ = 0, end_offset_ = 0;
  std::int64_t line_number_ = 0;
  bool had_newline_ = true, eof_ = false;
};

/// Reads bytes [offset, offset + size) of `path` into `out` (resized); throws FormatError
/// when the file has become shorter.
void read_range(const std::string& path, std::uint64_t offset, std::uint64_t size, std::string& out);

/// A frame that ends early at the end of a file is a truncation only when every line of it
/// that is there has the `fields` columns of a record (the last one may have fewer: cut).
/// Returns the 1-based number and field count of the first line in bytes [offset,
/// offset + size) of `path` that does not (the block's first line is file line
/// `first_line`), so that garbage is reported as such; nullopt when the lines fit.
struct MisfitLine {
  std::int64_t line = 0;
  std::size_t fields = 0;
};
std::optional<MisfitLine> first_misfit_line(const std::string& path, std::uint64_t offset, std::uint64_t size,
                                            std::int64_t first_line, std::size_t fields);

/// Splits a block of text into lines in place: each call to next() returns the next line
/// (no '\n', no trailing '\r'). `first_line` is the file's number of the block's first line.
class LineCursor {
 public:
  explicit LineCursor(std::string_view text, std::int64_t first_line = 1)
      : text_(text), line_number_(first_line - 1) {}
  /// 1-based file line number of the line last returned.
  std::int64_t line_number() const { return line_number_; }
  std::optional<std::string_view> next() {
    if (pos_ >= text_.size()) return std::nullopt;
    ++line_number_;
    const std::size_t nl = text_.find('\n', pos_);
    const std::size_t stop = nl == std::string_view::npos ? text_.size() : nl;
    std::string_view line = text_.substr(pos_, stop - pos_);
    pos_ = nl == std::string_view::npos ? text_.size() : nl + 1;
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    return line;
  }

 private:
  std::string_view text_;
  std::size_t pos_ = 0;
  std::int64_t line_number_;
};

/// ' ', '\t', '\n', '\v', '\f', '\r' (the last five are the codes 9..13).
inline bool is_space(char c) { return c == ' ' || (c >= '\t' && c <= '\r'); }

/// Line without leading and trailing white space.
std::string_view trim(std::string_view s);
/// True when the line holds only white space.
inline bool is_blank(std::string_view s) { return trim(s).empty(); }

/// Splits `line` at runs of white space into `out` (cleared first); returns the count.
std::size_t split(std::string_view line, std::vector<std::string_view>& out);
/// Number of white-space separated fields of `line`.
std::size_t count_fields(std::string_view line);

/// Splits `line` at every `separator` into `out` (cleared first), empty fields kept (a
/// tab-separated table); returns the count, at least 1.
std::size_t split_at(std::string_view line, char separator, std::vector<std::string_view>& out);

/// Splits `line` into exactly `n` fields written to out[0..n); returns the number of
/// fields found (stops counting at n + 1, so a return != n means a wrong column count).
std::size_t split_exact(std::string_view line, std::string_view* out, std::size_t n);

/// Parses the whole token as a double (a leading '+' allowed); nullopt for anything else.
/// NaN and inf parse: callers reject them with a message that says so.
std::optional<double> to_double(std::string_view token);
/// Parses the whole token as a base-10 integer (a leading '+' allowed).
std::optional<std::int64_t> to_int(std::string_view token);

/// How finely a text dump writes its numbers, estimated from the digits present: a writer
/// with P significant digits (LAMMPS's default %g: 6) rounds a number whose leading digit
/// is at 10^e to a step of 10^(e + 1 - P). Fed every coordinate of a frame, it returns the
/// step of the largest ones: the frame's coordinate resolution.
class DecimalResolution {
 public:
  /// Counts the token's significant digits (leading zeros excluded, trailing zeros
  /// included) and the exponent of its leading digit; zeros and non-decimals are skipped.
  void add(std::string_view token);
  /// 10^(largest leading exponent + 1 - most significant digits); 0 before any add().
  double resolution() const;

 private:
  int max_significant_ = 0;
  int max_lead_ = 0;
  bool any_ = false;
};

/// For messages: the token in quotes, cut to a readable length.
std::string quoted(std::string_view token);

}  // namespace jamlines::text
