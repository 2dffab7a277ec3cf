// mercury_data: one-pass index of a MercuryDPM .data file, and the parse of one frame on demand.
#include "formats/mercury_data.hpp"

#include <fmt/core.h>

#include <array>
#include <cmath>
#include <optional>
#include <stdexcept>

#include "formats/error.hpp"
#include "formats/read_options.hpp"
#include "formats/text_scan.hpp"

namespace jamlines {
namespace {

using text::quoted;

struct Header {
  std::int64_t n = 0;
  double time = 0.0;
  Vec3 lo{}, hi{};
};

constexpr std::array<const char*, MercuryDataReader::kParticleFields> kColumnNames{
    "x", "y", "z", "vx", "vy", "vz", "r", "ax", "ay", "az", "wx", "wy", "wz", "info"};

/// Parses the header line `N t xmin ymin zmin xmax ymax zmax`.
Header parse_header(std::string_view line, const std::string& path, std::int64_t frame, std::int64_t line_no) {
  const auto fail = [&](const std::string& problem) { return FormatError(path, problem, frame, line_no); };
  std::array<std::string_view, MercuryDataReader::kHeaderFields> tok;
  const std::size_t nf = text::split_exact(line, tok.data(), tok.size());
  if (nf != tok.size()) {
    const std::size_t count = text::count_fields(line);
    std::string why;
    if (count == 6) why = ": this is the 2D format (N t xmin ymin xmax ymax), which is not supported";
    if (count == MercuryDataReader::kParticleFields)
      why = ": a particle line where a header was expected (the previous frame has more lines than its N?)";
    throw fail(fmt::format("the frame header has {} fields, expected 8 (N t xmin ymin zmin xmax ymax zmax){}", count, why));
  }
  Header h;
  const auto n = text::to_int(tok[0]);
  if (!n) throw fail("the particle count N (first header field) must be an integer, got " + quoted(tok[0]));
  if (*n <= 0) throw fail("the particle count N must be > 0, got " + quoted(tok[0]));
  h.n = *n;
  std::array<double, 7> v{};
  static constexpr std::array<const char*, 7> kNames{"t", "xmin", "ymin", "zmin", "xmax", "ymax", "zmax"};
  for (std::size_t i = 0; i < 7; ++i) {
    const auto d = text::to_double(tok[i + 1]);
    if (!d) throw fail(fmt::format("header field '{}' is not a number: {}", kNames[i], quoted(tok[i + 1])));
    if (!std::isfinite(*d)) throw fail(fmt::format("header field '{}' is not finite: {}", kNames[i], quoted(tok[i + 1])));
    v[i] = *d;
  }
  h.time = v[0];
  for (std::size_t a = 0; a < 3; ++a) {
    h.lo[a] = v[1 + a];
    h.hi[a] = v[4 + a];
    if (!(h.hi[a] > h.lo[a]))
      throw fail(fmt::format("the domain of axis {} is empty: {}max = {:g} is not above {}min = {:g}", "xyz"[a], "xyz"[a],
                             h.hi[a], "xyz"[a], h.lo[a]));
  }
  return h;
}

/// A header line: 8 (or, for the 2D variant, 6) numbers, the first an integer.
bool first_line_is_header(std::string_view head, std::size_t fields) {
  text::LineCursor cur(head);
  std::optional<std::string_view> l;
  do l = cur.next();
  while (l && text::is_blank(*l));
  if (!l) return false;
  std::vector<std::string_view> tok;
  if (text::split(*l, tok) != fields) return false;
  if (!text::to_int(tok[0])) return false;
  for (std::size_t i = 1; i < fields; ++i)
    if (!text::to_double(tok[i])) return false;
  return true;
}

}  // namespace

bool MercuryDataReader::looks_like(std::string_view head) { return first_line_is_header(head, kHeaderFields); }
bool MercuryDataReader::looks_like_2d(std::string_view head) { return first_line_is_header(head, 6); }

MercuryDataReader::MercuryDataReader(const std::string& path, const ReadOptions& options)
    : path_(path), options_(options) {
  validate(options_);
  text::check_regular_file(path_);
  if (!options_.type_species.empty() || !options_.type_radius.empty())
    warnings_.push_back(path_ + ": a MercuryDPM .data file has no atom types: the type map and type radii are not used");
  build_index();
  Parsed f;
  parse(0, f);
  info_.path = path_;
  info_.format = "mercury-data";
  info_.radius = f.radius;
  try {
    info_.species = species_from_radius(info_.radius);
  } catch (const std::invalid_argument& e) {
    throw FormatError(path_, e.what(), 0);
  }
  if (options_.dt > 0.0) info_.parameters.set("dt", options_.dt);
}

/// A header line among the particle lines of frame k means its N is larger than its lines:
/// the next header was counted as a particle (a frame with more lines than N fails at the
/// next header instead, and parse_header says so).
void MercuryDataReader::refuse_swallowed_header(const FrameIndex& fi, std::int64_t k, std::int64_t n) const {
  const auto m = text::first_misfit_line(path_, fi.body, fi.offset + fi.size - fi.body, fi.first_line + 1, kParticleFields);
  if (m && m->fields == kHeaderFields)
    throw FormatError(path_,
                      fmt::format("read as a particle of frame {}, this line has the 8 fields of a header: frame {} has "
                                  "fewer particle lines than its N = {}",
                                  k, k, n),
                      k, m->line);
}

/// A frame cut short at the end of the file is a truncation only if the lines that are
/// there, up to byte `end` of the frame, are particle lines.
void MercuryDataReader::refuse_garbage(const FrameIndex& fi, std::int64_t k, std::uint64_t end) const {
  if (const auto m = text::first_misfit_line(path_, fi.body, fi.offset + end - fi.body, fi.first_line + 1, kParticleFields))
    throw FormatError(path_,
                      fmt::format("expected 14 columns (x y z vx vy vz r ax ay az wx wy wz info), got {}: not a "
                                  "particle line, so the frame is not merely cut short",
                                  m->fields),
                      k, m->line);
}

void MercuryDataReader::build_index() {
  text::LineReader lr(path_);
  std::optional<std::int64_t> n0;
  bool any_content = false;
  for (;;) {
    std::optional<std::string_view> line;
    do line = lr.next();
    while (line && text::is_blank(*line));
    if (!line) break;
    any_content = true;
    const auto frame = static_cast<std::int64_t>(index_.size());
    FrameIndex fi;
    fi.offset = lr.line_offset();
    fi.first_line = lr.line_number();
    const bool header_cut = !lr.had_newline();
    Header h;
    try {
      h = parse_header(*line, path_, frame, lr.line_number());
    } catch (const FormatError&) {
      if (frame > 0) refuse_swallowed_header(index_.back(), frame - 1, *n0);
      if (!header_cut || frame == 0) throw;
      // A header line cut at the end of the file: the frame never began.
      warnings_.push_back(FormatError(path_, "truncated last frame ignored (its header line is cut)", frame).what());
      break;
    }
    fi.body = lr.end_offset();
    if (!n0) n0 = h.n;
    if (h.n != *n0)
      throw FormatError(path_, fmt::format("the particle count N changes from {} (frame 0) to {}", *n0, h.n), frame,
                        fi.first_line);
    std::int64_t got = 0;
    std::string_view last;
    while (got < h.n) {
      const auto l = lr.next();
      if (!l) break;
      last = *l;
      ++got;
    }
    if (got < h.n) {
      refuse_garbage(fi, frame, lr.end_offset() - fi.offset);
      warnings_.push_back(
          FormatError(path_, fmt::format("truncated last frame ignored ({} of {} particle lines)", got, h.n), frame).what());
      break;
    }
    // A last line without '\n' was cut while being written, perhaps inside its last number
    // (as in the LAMMPS reader): dropped, unless it is the only frame (kept, saying so).
    if (!lr.had_newline() && (text::count_fields(last) < kParticleFields || frame > 0)) {
      refuse_garbage(fi, frame, lr.end_offset() - fi.offset);
      warnings_.push_back(FormatError(path_,
                                      fmt::format("truncated last frame ignored (its last line, line {}, is cut{})",
                                                  lr.line_number(),
                                                  text::count_fields(last) < kParticleFields
                                                      ? ""
                                                      : ": it has no final newline"),
                                      frame)
                              .what());
      break;
    }
    if (!lr.had_newline())
      warnings_.push_back(FormatError(path_,
                                      fmt::format("the file ends without a newline: the last number of line {} is "
                                                  "taken as complete",
                                                  lr.line_number()),
                                      frame)
                              .what());
    fi.size = lr.end_offset() - fi.offset;
    index_.push_back(fi);
  }
  if (!any_content) throw FormatError(path_, "empty file");
  if (index_.empty()) throw FormatError(path_, "no complete frame: " + warnings_.back());
}

void MercuryDataReader::parse(std::size_t k, Parsed& out) {
  const FrameIndex& fi = index_.at(k);
  const auto frame = static_cast<std::int64_t>(k);
  text::read_range(path_, fi.offset, fi.size, buffer_);
  text::LineCursor cur(buffer_, fi.first_line);
  const auto fail = [&](std::int64_t line, const std::string& problem) {
    return FormatError(path_, problem, frame, line);
  };
  std::optional<std::string_view> line;
  do line = cur.next();
  while (line && text::is_blank(*line));
  if (!line) throw fail(cur.line_number(), "the frame ends early: the file changed since it was opened");
  const Header h = parse_header(*line, path_, frame, cur.line_number());
  out.time = h.time;
  out.box = Box({h.hi[0] - h.lo[0], h.hi[1] - h.lo[1], h.hi[2] - h.lo[2]});
  const auto n = static_cast<std::size_t>(h.n);
  out.radius.resize(n);
  out.position.resize(n);
  out.velocity.resize(n);
  std::array<std::string_view, kParticleFields + 1> tok;
  text::DecimalResolution digits;
  for (std::size_t i = 0; i < n; ++i) {
    const auto l = cur.next();
    const std::int64_t ln = cur.line_number();
    if (!l) throw fail(ln, "the frame ends early: the file changed since it was opened");
    const std::size_t nf = text::split_exact(*l, tok.data(), kParticleFields);
    if (nf != kParticleFields)
      throw fail(ln, fmt::format("expected 14 columns (x y z vx vy vz r ax ay az wx wy wz info), got {}",
                                 nf > kParticleFields ? text::count_fields(*l) : nf));
    // Every column must be a finite number, even those not used: a NaN angle still
    // means a broken file.
    std::array<double, kParticleFields> v{};
    for (std::size_t c = 0; c < kParticleFields; ++c) {
      const auto d = text::to_double(tok[c]);
      if (!d) throw fail(ln, fmt::format("column '{}': not a number: {}", kColumnNames[c], quoted(tok[c])));
      if (!std::isfinite(*d)) throw fail(ln, fmt::format("column '{}': not finite: {}", kColumnNames[c], quoted(tok[c])));
      v[c] = *d;
    }
    if (!(v[6] > 0.0)) throw fail(ln, fmt::format("the radius must be > 0, got {:g}", v[6]));
    const Vec3 p{v[0] - h.lo[0], v[1] - h.lo[1], v[2] - h.lo[2]};
    for (std::size_t c = 0; c < 3; ++c) digits.add(tok[c]);
    if (out.box.edges_away(p) > Box::kMaxEdgesAway)
      throw fail(ln, fmt::format("particle {}: {}", i, far_outside_message(out.box, p)));
    out.position[i] = out.box.wrap(p);
    out.velocity[i] = {v[3], v[4], v[5]};
    out.radius[i] = v[6];
    if (!info_.radius.empty() && v[6] != info_.radius[i])
      throw fail(ln, fmt::format("the radius of particle {} changes from {} (frame 0) to {} (the particles "
                                 "must keep their order)",
                                 i, info_.radius[i], v[6]));
  }
  out.position_resolution = digits.resolution();
}

Frame MercuryDataReader::read_frame(std::size_t k) {
  if (k >= index_.size())
    throw std::out_of_range(fmt::format("{}: frame {} requested, the file has {}", path_, k, index_.size()));
  Parsed f;
  parse(k, f);
  Frame out;
  out.time = f.time;
  out.step = options_.dt > 0.0 ? static_cast<std::int64_t>(std::llround(f.time / options_.dt)) : static_cast<std::int64_t>(k);
  out.box = f.box;
  out.position_resolution = f.position_resolution;
  out.position = std::move(f.position);
  out.velocity = std::move(f.velocity);
  return out;
}

}  // namespace jamlines
