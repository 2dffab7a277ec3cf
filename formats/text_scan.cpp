// text_scan: line reading, tokenizing and number parsing shared by the text-dump readers.
#include "formats/text_scan.hpp"

#include <fmt/core.h>
#include <sys/stat.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <charconv>
#include <cstring>
#include <filesystem>
#include <system_error>

#include "formats/error.hpp"

namespace jamlines::text {
namespace {
constexpr std::size_t kChunk = std::size_t{1} << 20;    // 1 MiB reads: few syscalls, small memory
constexpr std::size_t kMaxLine = std::size_t{64} << 20;  // longest line accepted

std::unique_ptr<std::FILE, int (*)(std::FILE*)> open_file(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr) throw FormatError(path, std::string("cannot open: ") + std::strerror(errno));
  return {f, &std::fclose};
}
}  // namespace

std::uint64_t check_regular_file(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) {
    if (ec && ec != std::errc::no_such_file_or_directory) throw FormatError(path, "cannot open: " + ec.message());
    throw FormatError(path, "no such file");
  }
  if (fs::is_directory(st)) throw FormatError(path, "is a directory, not a trajectory file");
  if (!fs::is_regular_file(st)) throw FormatError(path, "not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) throw FormatError(path, "cannot read its size: " + ec.message());
  return size;
}

LineReader::LineReader(const std::string& path) : path_(path), file_(open_file(path)) {
  // A small file needs no 1 MiB buffer (a long line grows it in refill()).
  struct stat st{};
  const bool sized = ::fstat(fileno(file_.get()), &st) == 0 && st.st_size >= 0;
  buf_.resize(sized ? std::clamp<std::size_t>(static_cast<std::size_t>(st.st_size) + 1, 4096, kChunk) : kChunk);
}

bool LineReader::refill() {
  if (eof_) return false;
  // Keep the unread tail, then append fresh bytes after it.
  if (begin_ > 0) {
    std::memmove(buf_.data(), buf_.data() + begin_, end_ - begin_);
    buf_offset_ += begin_;
    end_ -= begin_;
    begin_ = 0;
  }
  if (end_ == buf_.size()) {  // a line longer than the buffer
    // Text dumps have short lines: a huge one means binary or broken content, and
    // growing without bound would hold the whole file in memory.
    if (buf_.size() >= kMaxLine)
      throw FormatError(path_, fmt::format("line {} is longer than {} MiB: not a text dump", line_number_ + 1, kMaxLine >> 20));
    buf_.resize(buf_.size() * 2);
  }
  const std::size_t got = std::fread(buf_.data() + end_, 1, buf_.size() - end_, file_.get());
  if (got == 0) {
    if (std::ferror(file_.get())) throw FormatError(path_, std::string("read error: ") + std::strerror(errno));
    eof_ = true;
    return false;
  }
  end_ += got;
  return true;
}

std::optional<std::string_view> LineReader::next() {
  for (;;) {
    const char* base = buf_.data();
    const void* nl = begin_ < end_ ? std::memchr(base + begin_, '\n', end_ - begin_) : nullptr;
    if (nl != nullptr || (eof_ && begin_ < end_)) {
      const std::size_t stop = nl != nullptr ? static_cast<std::size_t>(static_cast<const char*>(nl) - base) : end_;
      std::string_view line(base + begin_, stop - begin_);
      line_offset_ = buf_offset_ + begin_;
      had_newline_ = nl != nullptr;
      begin_ = had_newline_ ? stop + 1 : stop;
      end_offset_ = buf_offset_ + begin_;
      ++line_number_;
      if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
      return line;
    }
    if (!refill() && begin_ >= end_) return std::nullopt;
  }
}

void read_range(const std::string& path, std::uint64_t offset, std::uint64_t size, std::string& out) {
  auto f = open_file(path);
  out.resize(size);
  if (fseeko(f.get(), static_cast<off_t>(offset), SEEK_SET) != 0)
    throw FormatError(path, std::string("cannot seek: ") + std::strerror(errno));
  const std::size_t got = std::fread(out.data(), 1, size, f.get());
  if (got != size) throw FormatError(path, "file became shorter since it was opened");
}

std::optional<MisfitLine> first_misfit_line(const std::string& path, std::uint64_t offset, std::uint64_t size,
                                            std::int64_t first_line, std::size_t fields) {
  std::string block;
  read_range(path, offset, size, block);
  // A last line without '\n' was cut while being written: it may have fewer fields.
  const std::int64_t cut_line =
      !block.empty() && block.back() != '\n'
          ? first_line + static_cast<std::int64_t>(std::count(block.begin(), block.end(), '\n'))
          : -1;
  LineCursor cur(block, first_line);
  for (auto l = cur.next(); l; l = cur.next()) {
    const std::size_t n = count_fields(*l);
    if (n == fields || (cur.line_number() == cut_line && n < fields)) continue;
    return MisfitLine{cur.line_number(), n};
  }
  return std::nullopt;
}

std::string_view trim(std::string_view s) {
  std::size_t b = 0, e = s.size();
  while (b < e && is_space(s[b])) ++b;
  while (e > b && is_space(s[e - 1])) --e;
  return s.substr(b, e - b);
}

std::size_t split(std::string_view line, std::vector<std::string_view>& out) {
  out.clear();
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    while (i < n && is_space(line[i])) ++i;
    if (i == n) break;
    const std::size_t b = i;
    while (i < n && !is_space(line[i])) ++i;
    out.push_back(line.substr(b, i - b));
  }
  return out.size();
}

std::size_t count_fields(std::string_view line) {
  std::size_t count = 0, i = 0;
  const std::size_t n = line.size();
  while (i < n) {
    while (i < n && is_space(line[i])) ++i;
    if (i == n) break;
    ++count;
    while (i < n && !is_space(line[i])) ++i;
  }
  return count;
}

std::size_t split_at(std::string_view line, char separator, std::vector<std::string_view>& out) {
  out.clear();
  for (std::size_t start = 0;;) {
    const std::size_t stop = line.find(separator, start);
    if (stop == std::string_view::npos) {
      out.push_back(line.substr(start));
      return out.size();
    }
    out.push_back(line.substr(start, stop - start));
    start = stop + 1;
  }
}

std::size_t split_exact(std::string_view line, std::string_view* out, std::size_t n) {
  std::size_t count = 0, i = 0;
  const std::size_t len = line.size();
  const char* p = line.data();
  while (i < len) {
    while (i < len && is_space(p[i])) ++i;
    if (i == len) break;
    const std::size_t b = i;
    while (i < len && !is_space(p[i])) ++i;
    if (count == n) return n + 1;  // too many: the caller only needs to know that
    out[count++] = std::string_view(p + b, i - b);
  }
  return count;
}

std::optional<double> to_double(std::string_view t) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return std::nullopt;
  double v = 0.0;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  // from_chars reports out-of-range (e.g. 1e999) as an error: say "not a number" for it too.
  if (res.ec != std::errc() || res.ptr != t.data() + t.size()) return std::nullopt;
  return v;
}

std::optional<std::int64_t> to_int(std::string_view t) {
  if (!t.empty() && t.front() == '+') t.remove_prefix(1);
  if (t.empty()) return std::nullopt;
  std::int64_t v = 0;
  const auto res = std::from_chars(t.data(), t.data() + t.size(), v);
  if (res.ec != std::errc() || res.ptr != t.data() + t.size()) return std::nullopt;
  return v;
}

void DecimalResolution::add(std::string_view t) {
  std::size_t i = 0;
  if (i < t.size() && (t[i] == '+' || t[i] == '-')) ++i;
  int before_point = 0, digits = 0, first_nonzero = -1;
  bool point = false;
  for (; i < t.size(); ++i) {
    const char c = t[i];
    if (c == '.' && !point) {
      point = true;
    } else if (c >= '0' && c <= '9') {
      if (first_nonzero < 0 && c != '0') first_nonzero = digits;
      ++digits;
      if (!point) ++before_point;
    } else {
      break;
    }
  }
  if (first_nonzero < 0) return;  // zero, or no digits: says nothing about the precision
  int exponent = 0;
  if (i < t.size()) {
    if (t[i] != 'e' && t[i] != 'E') return;
    const auto e = to_int(t.substr(i + 1));
    if (!e || *e < -400 || *e > 400) return;
    exponent = static_cast<int>(*e);
  }
  const int significant = digits - first_nonzero;
  const int lead = before_point - 1 - first_nonzero + exponent;
  max_significant_ = any_ ? std::max(max_significant_, significant) : significant;
  max_lead_ = any_ ? std::max(max_lead_, lead) : lead;
  any_ = true;
}

double DecimalResolution::resolution() const {
  return any_ ? std::pow(10.0, max_lead_ + 1 - max_significant_) : 0.0;
}

std::string quoted(std::string_view token) {
  constexpr std::size_t kMax = 40;
  std::string s = "'";
  // Binary garbage would break the one-line message: show non-printable bytes as '?'.
  for (const char c : token.substr(0, kMax)) s += (c >= 0x20 && c < 0x7f) ? c : '?';
  if (token.size() > kMax) s += "...";
  s += "'";
  return s;
}

}  // namespace jamlines::text
