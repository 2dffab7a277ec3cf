// lammps_dump: one-pass index of a LAMMPS text dump, and the parse of one frame on demand.
#include "formats/lammps_dump.hpp"

#include <fmt/core.h>
#include <fmt/ranges.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <optional>
#include <stdexcept>
#include <unordered_map>

#include "formats/error.hpp"
#include "formats/read_options.hpp"
#include "formats/text_scan.hpp"

namespace jamlines {
namespace {

using text::quoted;

/// What the items before ITEM: ATOMS say.
struct Header {
  std::optional<std::int64_t> step;
  std::optional<double> time;
  std::optional<std::string> units;
  std::optional<std::int64_t> n;
  std::int64_t n_line = 0;  // file line of the NUMBER OF ATOMS value
  bool have_box = false;
  bool flags_missing = false;
  Vec3 lo{}, hi{};
  std::vector<std::string> columns;
};

/// Reads the items of one frame header, starting at `line` (its first item line), through
/// the ITEM: ATOMS line. Returns false when the source ends first (a truncated frame).
/// `Src` is text::LineReader (index pass) or text::LineCursor (frame parse).
template <class Src>
bool read_header(Src& src, std::string_view line, Header& h, const std::string& path, std::int64_t frame) {
  const auto fail = [&](const std::string& problem) { return FormatError(path, problem, frame, src.line_number()); };
  // The line after an item that holds its value; nullopt when the file ends.
  const auto value_line = [&]() -> std::optional<std::string_view> {
    auto v = src.next();
    if (v) return text::trim(*v);
    return std::nullopt;
  };
  for (;;) {
    if (!line.starts_with("ITEM:")) throw fail("expected an 'ITEM:' line, got " + quoted(line));
    const std::string_view item = text::trim(line.substr(5));
    if (item == "TIMESTEP") {
      if (h.step) throw fail("a second ITEM: TIMESTEP before ITEM: ATOMS (a frame without atoms?)");
      const auto v = value_line();
      if (!v) return false;
      const auto step = text::to_int(*v);
      if (!step) throw fail("the timestep must be an integer, got " + quoted(*v));
      h.step = *step;
    } else if (item == "TIME") {
      const auto v = value_line();
      if (!v) return false;
      const auto t = text::to_double(*v);
      if (!t) throw fail("the time must be a number, got " + quoted(*v));
      if (!std::isfinite(*t)) throw fail("the time is not finite: " + quoted(*v));
      h.time = *t;
    } else if (item == "UNITS") {
      const auto v = value_line();
      if (!v) return false;
      h.units = std::string(*v);
    } else if (item == "NUMBER OF ATOMS") {
      const auto v = value_line();
      if (!v) return false;
      const auto n = text::to_int(*v);
      if (!n) throw fail("the number of atoms must be an integer, got " + quoted(*v));
      if (*n <= 0) throw fail("the number of atoms must be > 0, got " + quoted(*v));
      h.n = *n;
      h.n_line = src.line_number();
    } else if (item.starts_with("BOX BOUNDS")) {
      std::vector<std::string_view> flags;
      text::split(item.substr(10), flags);
      for (const auto f : flags)
        if (f == "xy" || f == "xz" || f == "yz")
          throw fail("triclinic box (" + std::string(item) + "): only orthogonal boxes are supported");
      if (flags.empty()) {
        h.flags_missing = true;
      } else if (flags.size() != 3) {
        throw fail("expected three boundary flags after BOX BOUNDS (pp pp pp), got " + quoted(item.substr(10)));
      }
      for (std::size_t a = 0; a < flags.size(); ++a)
        if (flags[a] != "pp")
          throw fail(fmt::format("boundary '{}' on axis {} is not periodic: only periodic boxes (pp pp pp) are "
                                 "supported",
                                 flags[a], "xyz"[a]));
      std::array<std::string_view, 3> tok;
      for (std::size_t a = 0; a < 3; ++a) {
        const auto v = value_line();
        if (!v) return false;
        const std::size_t nf = text::split_exact(*v, tok.data(), 2);
        if (nf == 3 || (nf > 3 && text::count_fields(*v) == 3))
          throw fail("three values on a box bounds line (a triclinic box?): only orthogonal boxes are supported");
        if (nf != 2) throw fail(fmt::format("expected 'lo hi' on the box bounds line of axis {}, got {}", "xyz"[a], quoted(*v)));
        const auto lo = text::to_double(tok[0]), hi = text::to_double(tok[1]);
        if (!lo || !hi) throw fail(fmt::format("box bounds of axis {} are not numbers: {}", "xyz"[a], quoted(*v)));
        if (!std::isfinite(*lo) || !std::isfinite(*hi))
          throw fail(fmt::format("box bounds of axis {} are not finite: {}", "xyz"[a], quoted(*v)));
        if (!(*hi > *lo)) throw fail(fmt::format("box bounds of axis {}: hi must exceed lo, got {}", "xyz"[a], quoted(*v)));
        h.lo[a] = *lo;
        h.hi[a] = *hi;
      }
      h.have_box = true;
    } else if (item == "ATOMS" || item.starts_with("ATOMS ") || item.starts_with("ATOMS\t")) {
      std::vector<std::string_view> cols;
      text::split(item.substr(5), cols);
      if (cols.empty()) throw fail("ITEM: ATOMS names no columns");
      h.columns.assign(cols.begin(), cols.end());
      if (!h.step) throw fail("ITEM: ATOMS without ITEM: TIMESTEP before it");
      if (!h.n) throw fail("ITEM: ATOMS without ITEM: NUMBER OF ATOMS before it");
      if (!h.have_box) throw fail("ITEM: ATOMS without ITEM: BOX BOUNDS before it");
      return true;
    } else {
      throw fail("unknown item " + quoted(line));
    }
    // Next item; blank lines between items are tolerated.
    for (;;) {
      const auto l = src.next();
      if (!l) return false;
      if (!text::is_blank(*l)) {
        line = *l;
        break;
      }
    }
  }
}

/// First non-blank line of a source, or nullopt at its end.
template <class Src>
std::optional<std::string_view> next_nonblank(Src& src) {
  for (;;) {
    const auto l = src.next();
    if (!l || !text::is_blank(*l)) return l;
  }
}

/// The last white-space separated field of a line.
std::string_view last_token(std::string_view line) {
  line = text::trim(line);
  std::size_t b = line.size();
  while (b > 0 && !text::is_space(line[b - 1])) --b;
  return line.substr(b);
}

/// A warning when the steps repeat or go back: several dumps concatenated, or a run
/// restarted into the same file; the frames stay readable by index.
std::optional<std::string> step_order_warning(const std::vector<std::int64_t>& steps) {
  std::unordered_map<std::int64_t, std::size_t> first;
  std::size_t repeated = 0;
  std::optional<std::pair<std::size_t, std::size_t>> example;
  std::optional<std::size_t> back;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const auto [it, fresh] = first.emplace(steps[k], k);
    if (!fresh) {
      ++repeated;
      if (!example) example = {it->second, k};
    }
    if (k > 0 && steps[k] < steps[k - 1] && !back) back = k;
  }
  if (example)
    return fmt::format("{} frame(s) repeat the step of an earlier frame (step {} is frames {} and {}): several "
                       "dumps concatenated? --step refuses a repeated step; select frames by index (--frame)",
                       repeated, steps[example->second], example->first, example->second);
  if (back)
    return fmt::format("the steps go back at frame {} (step {} after {}): several dumps concatenated?", *back,
                       steps[*back], steps[*back - 1]);
  return std::nullopt;
}

enum class PositionKind { Plain, Unwrapped, Scaled, ScaledUnwrapped };

/// Where each needed column is (-1 = absent).
struct Columns {
  int id = -1, type = -1, radius = -1, diameter = -1;
  std::array<int, 3> pos{-1, -1, -1};
  std::array<int, 3> vel{-1, -1, -1};
  PositionKind kind = PositionKind::Plain;
  std::array<std::string, 3> pos_names;

  explicit Columns(const std::vector<std::string>& names) {
    const auto find = [&](const char* name) {
      const auto it = std::find(names.begin(), names.end(), name);
      return it == names.end() ? -1 : static_cast<int>(it - names.begin());
    };
    id = find("id");
    type = find("type");
    radius = find("radius");
    diameter = find("diameter");
    // Preference: wrapped, unwrapped, scaled, scaled unwrapped (all end up wrapped).
    static constexpr std::array<std::pair<PositionKind, std::array<const char*, 3>>, 4> kFamilies{{
        {PositionKind::Plain, {"x", "y", "z"}},
        {PositionKind::Unwrapped, {"xu", "yu", "zu"}},
        {PositionKind::Scaled, {"xs", "ys", "zs"}},
        {PositionKind::ScaledUnwrapped, {"xsu", "ysu", "zsu"}},
    }};
    for (const auto& [k, axes] : kFamilies) {
      const std::array<int, 3> p{find(axes[0]), find(axes[1]), find(axes[2])};
      if (p[0] >= 0 && p[1] >= 0 && p[2] >= 0) {
        pos = p;
        kind = k;
        pos_names = {axes[0], axes[1], axes[2]};
        break;
      }
    }
    vel = {find("vx"), find("vy"), find("vz")};
    if (vel[0] < 0 || vel[1] < 0 || vel[2] < 0) vel = {-1, -1, -1};
  }
  bool has_velocity() const { return vel[0] >= 0; }
  bool has_position() const { return pos[0] >= 0; }
};

}  // namespace

/// One frame as read from the file, rows in file order.
struct LammpsDumpReader::Parsed {
  Header header;
  Box box;
  std::int64_t first_atom_line = 0;  // file line of row 0
  bool has_type = false, has_radius = false, has_velocity = false;
  std::vector<std::int64_t> id;
  std::vector<int> type;
  std::vector<double> radius;
  std::vector<Vec3> position;  // wrapped into [0, L)
  std::vector<Vec3> velocity;
  double position_resolution = 0.0;  // from the digits written (text::DecimalResolution)
};

bool LammpsDumpReader::looks_like(std::string_view head) {
  text::LineCursor cur(head);
  const auto first = next_nonblank(cur);
  if (!first) return false;
  const std::string_view l = text::trim(*first);
  if (!l.starts_with("ITEM:")) return false;
  const std::string_view item = text::trim(l.substr(5));
  return item == "TIMESTEP" || item == "TIME" || item == "UNITS";
}

LammpsDumpReader::LammpsDumpReader(const std::string& path, const ReadOptions& options)
    : path_(path), options_(options) {
  validate(options_);
  text::check_regular_file(path_);
  build_index();
  Parsed frame0;
  parse(0, frame0);
  init_run_info(frame0);
}

void LammpsDumpReader::build_index() {
  text::LineReader lr(path_);
  std::optional<std::int64_t> n0;
  bool any_content = false;
  for (;;) {
    const auto first = next_nonblank(lr);
    if (!first) break;
    any_content = true;
    const auto frame = static_cast<std::int64_t>(index_.size());
    FrameIndex fi;
    fi.offset = lr.line_offset();
    fi.first_line = lr.line_number();
    if (!first->starts_with("ITEM:")) {
      throw FormatError(path_,
                        frame == 0 ? "not a LAMMPS dump: expected 'ITEM: TIMESTEP', got " + quoted(*first)
                                   : fmt::format("expected the 'ITEM:' lines of a frame after the {} atom lines of frame "
                                                 "{}, got {} (more atom lines than NUMBER OF ATOMS?)",
                                                 *n0, frame - 1, quoted(*first)),
                        frame, lr.line_number());
    }
    Header h;
    const auto truncated = [&](const std::string& what) {
      warnings_.push_back(FormatError(path_, "truncated last frame ignored (" + what + ")", frame).what());
    };
    bool complete = false;
    try {
      complete = read_header(lr, *first, h, path_, frame);
    } catch (const FormatError&) {
      // A header line cut while being written is a truncation, not a malformed file.
      if (frame == 0 || lr.had_newline()) throw;
      truncated(fmt::format("the file ends inside its header: line {} is cut", lr.line_number()));
      break;
    }
    if (!complete) {
      truncated("the file ends inside its header");
      break;
    }
    if (!n0) n0 = *h.n;
    if (*h.n != *n0)
      throw FormatError(path_, fmt::format("NUMBER OF ATOMS changes from {} (frame 0) to {}", *n0, *h.n), frame, h.n_line);
    if (h.flags_missing && frame == 0)
      warnings_.push_back(path_ + ": ITEM: BOX BOUNDS has no boundary flags: the box is taken as periodic");
    const std::size_t ncols = h.columns.size();
    const std::uint64_t atoms_offset = lr.end_offset();
    const std::int64_t atoms_line = lr.line_number() + 1;
    // A short frame at the end is a truncation only if the lines that are there are atom lines.
    const auto refuse_garbage = [&] {
      if (const auto m = text::first_misfit_line(path_, atoms_offset, lr.end_offset() - atoms_offset, atoms_line, ncols))
        throw FormatError(path_,
                          fmt::format("expected {} columns ({}), got {}: not an atom line, so the frame is not merely "
                                      "cut short",
                                      ncols, fmt::join(h.columns, " "), m->fields),
                          frame, m->line);
    };
    std::int64_t got = 0;
    std::string_view last;
    while (got < *h.n) {
      const auto l = lr.next();
      if (!l) break;
      if (l->starts_with("ITEM:"))
        throw FormatError(path_, fmt::format("only {} atom lines before the next item, NUMBER OF ATOMS says {}", got, *h.n),
                          frame, lr.line_number());
      last = *l;
      ++got;
    }
    if (got < *h.n) {
      refuse_garbage();
      truncated(fmt::format("{} of {} atom lines", got, *h.n));
      break;
    }
    // A last line without '\n' was cut while being written: with too few fields plainly,
    // with all of them possibly inside its last number (-7.56 of -7.56546). LAMMPS ends every
    // line with '\n', so such a frame is dropped; a file of that one frame is kept, saying so.
    if (!lr.had_newline() && text::count_fields(last) < ncols) {
      refuse_garbage();
      truncated(fmt::format("its last atom line, line {}, is cut", lr.line_number()));
      break;
    }
    if (!lr.had_newline() && frame > 0) {
      truncated(fmt::format("its last atom line, line {}, has no final newline: cut inside its last number?",
                            lr.line_number()));
      break;
    }
    if (!lr.had_newline())
      warnings_.push_back(FormatError(path_,
                                      fmt::format("the file ends without a newline: the last number of line {}, {}, "
                                                  "is taken as complete",
                                                  lr.line_number(), quoted(last_token(last))),
                                      frame)
                              .what());
    fi.size = lr.end_offset() - fi.offset;
    fi.step = *h.step;
    index_.push_back(fi);
  }
  std::vector<std::int64_t> steps(index_.size());
  for (std::size_t k = 0; k < index_.size(); ++k) steps[k] = index_[k].step;
  if (auto w = step_order_warning(steps)) warnings_.push_back(path_ + ": " + *w);
  if (!any_content) throw FormatError(path_, "empty file");
  if (index_.empty()) throw FormatError(path_, "no complete frame: " + warnings_.back());
}

void LammpsDumpReader::parse(std::size_t k, Parsed& out) {
  const FrameIndex& fi = index_.at(k);
  const auto frame = static_cast<std::int64_t>(k);
  text::read_range(path_, fi.offset, fi.size, buffer_);
  text::LineCursor cur(buffer_, fi.first_line);
  const auto fail = [&](std::int64_t line, const std::string& problem) {
    return FormatError(path_, problem, frame, line);
  };
  const auto first = next_nonblank(cur);
  Header& h = out.header;
  if (!first || !read_header(cur, *first, h, path_, frame))
    throw fail(cur.line_number(), "the frame ends early: the file changed since it was opened");

  const Columns c(h.columns);
  const std::int64_t atoms_line = cur.line_number();
  if (c.id < 0) throw fail(atoms_line, "no 'id' column in ITEM: ATOMS (needed to match atoms between frames)");
  if (!c.has_position())
    throw fail(atoms_line, "no complete set of position columns (x y z, xu yu zu, xs ys zs or xsu ysu zsu)");
  const bool need_type = !options_.type_species.empty() || (c.radius < 0 && c.diameter < 0);
  if (need_type && c.type < 0) {
    throw fail(atoms_line, options_.type_species.empty()
                               ? "no radius, diameter or type column: the radius of the atoms is unknown"
                               : "no 'type' column, but a type map was given");
  }
  out.has_type = c.type >= 0;
  out.has_radius = c.radius >= 0 || c.diameter >= 0;
  out.has_velocity = c.has_velocity();
  out.box = Box({h.hi[0] - h.lo[0], h.hi[1] - h.lo[1], h.hi[2] - h.lo[2]});
  out.first_atom_line = atoms_line + 1;

  const auto n = static_cast<std::size_t>(*h.n);
  out.id.resize(n);
  out.type.assign(out.has_type ? n : 0, 0);
  out.radius.assign(out.has_radius ? n : 0, 0.0);
  out.position.resize(n);
  out.velocity.resize(out.has_velocity ? n : 0);

  const std::size_t ncols = h.columns.size();
  std::vector<std::string_view> tok(ncols + 1);
  const auto number = [&](std::size_t col, std::int64_t line) {
    const std::string_view t = tok[col];
    const auto v = text::to_double(t);
    if (!v) throw fail(line, fmt::format("column '{}': not a number: {}", h.columns[col], quoted(t)));
    if (!std::isfinite(*v)) throw fail(line, fmt::format("column '{}': not finite: {}", h.columns[col], quoted(t)));
    return *v;
  };
  const auto integer = [&](std::size_t col, std::int64_t line) {
    const std::string_view t = tok[col];
    const auto v = text::to_int(t);
    if (!v) throw fail(line, fmt::format("column '{}': not an integer: {}", h.columns[col], quoted(t)));
    return *v;
  };
  const Vec3& L = out.box.edges();
  // Scaled coordinates are fractions of the edge measured from lo; the others are absolute.
  const bool scaled = c.kind == PositionKind::Scaled || c.kind == PositionKind::ScaledUnwrapped;
  text::DecimalResolution digits;
  for (std::size_t i = 0; i < n; ++i) {
    const auto l = cur.next();
    const std::int64_t line = cur.line_number();
    if (!l) throw fail(line, "the frame ends early: the file changed since it was opened");
    const std::size_t nf = text::split_exact(*l, tok.data(), ncols);
    if (nf != ncols)
      throw fail(line, fmt::format("expected {} columns ({}), got {}", ncols, fmt::join(h.columns, " "),
                                   nf > ncols ? text::count_fields(*l) : nf));
    out.id[i] = integer(static_cast<std::size_t>(c.id), line);
    if (out.has_type) {
      const auto t = integer(static_cast<std::size_t>(c.type), line);
      if (t < 0 || t > 1'000'000'000) throw fail(line, fmt::format("atom type {} out of range", t));
      out.type[i] = static_cast<int>(t);
    }
    if (c.radius >= 0) out.radius[i] = number(static_cast<std::size_t>(c.radius), line);
    else if (c.diameter >= 0) out.radius[i] = 0.5 * number(static_cast<std::size_t>(c.diameter), line);
    if (out.has_radius && !(out.radius[i] > 0.0))
      throw fail(line, fmt::format("the radius must be > 0, got {:g}", out.radius[i]));
    Vec3 p{};
    for (std::size_t a = 0; a < 3; ++a) {
      const double v = number(static_cast<std::size_t>(c.pos[a]), line);
      digits.add(tok[static_cast<std::size_t>(c.pos[a])]);
      p[a] = scaled ? v * L[a] : v - h.lo[a];
    }
    if (out.box.edges_away(p) > Box::kMaxEdgesAway)
      throw fail(line, fmt::format("atom id {}: {}", out.id[i], far_outside_message(out.box, p)));
    out.position[i] = out.box.wrap(p);
    if (out.has_velocity)
      for (std::size_t a = 0; a < 3; ++a) out.velocity[i][a] = number(static_cast<std::size_t>(c.vel[a]), line);
  }
  out.position_resolution = digits.resolution() * (scaled ? *std::max_element(L.begin(), L.end()) : 1.0);
}

void LammpsDumpReader::init_run_info(const Parsed& f) {
  const std::size_t n = f.id.size();
  // Particle order: ascending atom id.
  std::vector<std::size_t> order(n);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return f.id[a] < f.id[b]; });
  for (std::size_t i = 1; i < n; ++i)
    if (f.id[order[i]] == f.id[order[i - 1]]) {
      const auto later = std::max(order[i], order[i - 1]), earlier = std::min(order[i], order[i - 1]);
      throw FormatError(path_,
                        fmt::format("duplicate atom id {} (also on line {})", f.id[later],
                                    f.first_atom_line + static_cast<std::int64_t>(earlier)),
                        0, f.first_atom_line + static_cast<std::int64_t>(later));
    }
  ids_.resize(n);
  for (std::size_t i = 0; i < n; ++i) ids_[i] = f.id[order[i]];
  if (f.has_type) {
    types_.resize(n);
    for (std::size_t i = 0; i < n; ++i) types_[i] = f.type[order[i]];
  }

  info_.path = path_;
  info_.format = "lammps-dump";
  info_.radius.resize(n);
  const auto row_line = [&](std::size_t i) { return f.first_atom_line + static_cast<std::int64_t>(order[i]); };
  if (f.has_radius) {
    for (std::size_t i = 0; i < n; ++i) info_.radius[i] = f.radius[order[i]];
    if (!options_.type_radius.empty())
      warnings_.push_back(path_ + ": the dump has a radius column: the type radii given are not used");
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const auto it = options_.type_radius.find(types_[i]);
      if (it == options_.type_radius.end())
        throw FormatError(path_,
                          fmt::format("no radius or diameter column, and no radius given for atom type {} (use "
                                      "--type-radius TYPE:R,...)",
                                      types_[i]),
                          0, row_line(i));
      info_.radius[i] = it->second;
    }
  }
  if (!options_.type_species.empty()) {
    info_.species.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
      const auto it = options_.type_species.find(types_[i]);
      if (it == options_.type_species.end())
        throw FormatError(path_, fmt::format("atom type {} is not in the type map", types_[i]), 0, row_line(i));
      info_.species[i] = it->second;
    }
    if (const auto bad = species_size_conflict(info_.radius, info_.species))
      throw FormatError(path_,
                        fmt::format("the type map makes small particles larger than large ones (type {} = S has "
                                    "radius {:g}, type {} = L has {:g}: delta = {:.3g} > 1): swap L and S in the map",
                                    types_[bad->first], info_.radius[bad->first], types_[bad->second],
                                    info_.radius[bad->second], info_.radius[bad->first] / info_.radius[bad->second]),
                        0);
  } else {
    try {
      info_.species = species_from_radius(info_.radius);
    } catch (const std::invalid_argument& e) {
      throw FormatError(path_, e.what(), 0);
    }
  }
  if (f.header.units) info_.parameters.set("lammps_units", *f.header.units);
  if (options_.dt > 0.0) info_.parameters.set("dt", options_.dt);
  if (!f.header.time && !(options_.dt > 0.0))
    warnings_.push_back(path_ + ": no ITEM: TIME and no time step given: time is unknown and set to 0 (give dt to "
                                "get time = step * dt)");
}

Frame LammpsDumpReader::read_frame(std::size_t k) {
  if (k >= index_.size())
    throw std::out_of_range(fmt::format("{}: frame {} requested, the file has {}", path_, k, index_.size()));
  Parsed f;
  parse(k, f);
  const std::size_t n = ids_.size();
  const auto frame = static_cast<std::int64_t>(k);
  Frame out;
  out.step = *f.header.step;
  out.time = f.header.time ? *f.header.time : static_cast<double>(out.step) * options_.dt;
  out.box = f.box;
  out.position_resolution = f.position_resolution;
  out.position.resize(n);
  if (f.has_velocity) out.velocity.resize(n);
  std::vector<char> seen(n, 0);
  for (std::size_t r = 0; r < n; ++r) {
    const std::int64_t line = f.first_atom_line + static_cast<std::int64_t>(r);
    // Row -> particle: the rank of its id among frame 0's sorted ids.
    const auto it = std::lower_bound(ids_.begin(), ids_.end(), f.id[r]);
    if (it == ids_.end() || *it != f.id[r])
      throw FormatError(path_, fmt::format("atom id {} is not in frame 0 (the atoms must be the same in every frame)", f.id[r]),
                        frame, line);
    const auto i = static_cast<std::size_t>(it - ids_.begin());
    if (seen[i]) throw FormatError(path_, fmt::format("duplicate atom id {}", f.id[r]), frame, line);
    seen[i] = 1;
    if (f.has_radius && f.radius[r] != info_.radius[i])
      throw FormatError(path_,
                        fmt::format("the radius of atom id {} changes from {} (frame 0) to {}", f.id[r],
                                    info_.radius[i], f.radius[r]),
                        frame, line);
    if (f.has_type && !types_.empty() && f.type[r] != types_[i])
      throw FormatError(path_,
                        fmt::format("the type of atom id {} changes from {} (frame 0) to {}", f.id[r], types_[i], f.type[r]),
                        frame, line);
    out.position[i] = f.position[r];
    if (f.has_velocity) out.velocity[i] = f.velocity[r];
  }
  return out;
}

}  // namespace jamlines
