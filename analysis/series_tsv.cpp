// series_tsv: column documentation, writer and reader of series.tsv.
#include "analysis/series_tsv.hpp"

#include <stdexcept>
#include <unordered_set>

#include <fmt/core.h>
#include <fmt/format.h>

#include "analysis/series.hpp"
#include "formats/error.hpp"
#include "formats/snapshot.hpp"
#include "formats/text_scan.hpp"

namespace jamlines::analysis {

const std::vector<SeriesColumn>& series_columns(bool damping) {
  static const std::vector<SeriesColumn> base = {
      {"frame", "frame index in the input file (0-based)", "-"},
      {"step", "simulation step of the frame", "-"},
      {"time", "simulation time of the frame", "file's time unit (t_u for jamlines files)"},
      {"phase", "protocol phase (initial, compression, relaxation, loading, unloading, unknown)", "-"},
      {"phi", "volume fraction, all particles", "dimensionless"},
      {"phi_tilde", "volume fraction of non-rattlers (k-core members)", "dimensionless"},
      {"phi_tilde_L", "volume fraction of large non-rattlers", "dimensionless"},
      {"phi_tilde_S", "volume fraction of small non-rattlers", "dimensionless"},
      {"N_L", "number of large particles", "-"},
      {"N_S", "number of small particles", "-"},
      {"Ntilde_L", "number of large non-rattlers", "-"},
      {"Ntilde_S", "number of small non-rattlers", "-"},
      {"n_L", "fraction of large particles that are non-rattlers, Ntilde_L/N_L", "dimensionless"},
      {"n_S", "fraction of small particles that are non-rattlers, Ntilde_S/N_S", "dimensionless"},
      {"c_L", "fraction of large particles with at least one contact", "dimensionless"},
      {"c_S", "fraction of small particles with at least one contact", "dimensionless"},
      {"Z", "mean contact number of all particles, 2 C / N", "dimensionless"},
      {"Z_tilde", "mean contact number of non-rattlers, contacts within the k-core", "dimensionless"},
      {"Z_tilde_LL", "LL contacts per large non-rattler, eq. (4)", "dimensionless"},
      {"Z_tilde_LS", "LS contacts per large non-rattler, eq. (5)", "dimensionless"},
      {"Z_tilde_SS", "SS contacts per small non-rattler, eq. (6)", "dimensionless"},
      {"Z_tilde_SL", "SL contacts per small non-rattler, eq. (7)", "dimensionless"},
      {"contacts_LL", "number of LL contacts (all particles)", "-"},
      {"contacts_LS", "number of LS contacts (all particles; each mixed contact once)", "-"},
      {"contacts_SS", "number of SS contacts (all particles)", "-"},
      {"alpha_LL", "mean overlap of LL contacts", "units of 2 r_L"},
      {"alpha_LS", "mean overlap of LS contacts", "units of 2 r_L"},
      {"alpha_SS", "mean overlap of SS contacts", "units of 2 r_L"},
      {"alpha_max_LL", "largest overlap of LL contacts", "units of 2 r_L"},
      {"alpha_max_LS", "largest overlap of LS contacts", "units of 2 r_L"},
      {"alpha_max_SS", "largest overlap of SS contacts", "units of 2 r_L"},
      {"P", "pressure tr(sigma)/3, sigma = (1/V) sum_c f l, eq. (B1)", "kappa_n / (2 r_L)"},
      {"P_LL", "pressure of LL contacts, eq. (B4)", "kappa_n / (2 r_L)"},
      {"P_LS", "pressure of LS contacts, each mixed contact once (P_LS = P_SL), eq. (B6)", "kappa_n / (2 r_L)"},
      {"P_SS", "pressure of SS contacts, eq. (B5)", "kappa_n / (2 r_L)"},
      {"P_L", "large-species pressure P_LL + P_LS/2", "kappa_n / (2 r_L)"},
      {"P_S", "small-species pressure P_SS + P_LS/2", "kappa_n / (2 r_L)"},
      {"E_kin", "kinetic energy (file observable, else sum m v^2/2 with density 1)", "kappa_n (2 r_L)^2"},
      {"E_pot", "elastic energy sum_c kappa_n alpha^2 / 2", "kappa_n (2 r_L)^2"},
      {"Q6_LL", "Steinhardt bond order Q6 over the LL contacts' directions (~0.575: one fcc crystal)",
       "dimensionless"},
      {"crystal_L", "fraction of large particles that are crystal-like (>= 7 LL contacts with q6 agreeing > 0.7)",
       "dimensionless"},
  };
  static const std::vector<SeriesColumn> with_damping = [] {
    auto c = base;
    c.push_back({"P_damp", "dashpot part of the pressure, f = gamma_n d(alpha)/dt (not in P)", "kappa_n / (2 r_L)"});
    return c;
  }();
  return damping ? with_damping : base;
}

// ---------------------------------------------------------------- table access

bool SeriesTable::has(const std::string& name) const {
  for (const auto& c : columns)
    if (c == name) return true;
  return false;
}

std::size_t SeriesTable::index(const std::string& name) const {
  for (std::size_t c = 0; c < columns.size(); ++c)
    if (columns[c] == name) return c;
  throw std::out_of_range((path.empty() ? std::string("series table") : path) + ": no column '" + name + "'");
}

double SeriesTable::at(std::size_t row, const std::string& name) const {
  const std::size_t c = index(name);
  if (row >= rows.size())
    throw std::out_of_range((path.empty() ? std::string("series table") : path) + ": row " + std::to_string(row) +
                            " out of range (" + std::to_string(rows.size()) + " rows)");
  return rows[row][c];
}

std::optional<double> SeriesTable::value(std::size_t row, const std::string& name) const {
  const double v = at(row, name);
  if (std::isnan(v)) return std::nullopt;
  return v;
}

std::vector<double> SeriesTable::column(const std::string& name) const {
  const std::size_t c = index(name);
  std::vector<double> out;
  out.reserve(rows.size());
  for (const auto& r : rows) out.push_back(r[c]);
  return out;
}

void SeriesTable::require(const std::vector<std::string>& names) const {
  std::string missing;
  for (const auto& n : names)
    if (!has(n)) missing += (missing.empty() ? "" : ", ") + n;
  if (!missing.empty()) throw FormatError(path, "missing column(s): " + missing);
}

// ---------------------------------------------------------------- writer

std::vector<std::optional<double>> series_values(const SnapshotRow& row, bool damping) {
  const SnapshotQuantities& q = row.q;
  auto n = [](std::size_t v) { return std::optional<double>(static_cast<double>(v)); };
  std::vector<std::optional<double>> v = {
      n(row.frame), static_cast<double>(row.step), row.time,
      static_cast<double>(static_cast<std::int32_t>(row.phase)),
      q.phi, q.phi_tilde, q.phi_tilde_L, q.phi_tilde_S,
      n(q.n_large), n(q.n_small), n(q.ntilde_large), n(q.ntilde_small),
      q.n_L, q.n_S, q.c_L, q.c_S,
      q.Z, q.Z_tilde, q.Z_tilde_LL, q.Z_tilde_LS, q.Z_tilde_SS, q.Z_tilde_SL,
      n(q.contacts[0]), n(q.contacts[1]), n(q.contacts[2]),
      q.alpha_mean[0], q.alpha_mean[1], q.alpha_mean[2],
      q.alpha_max[0], q.alpha_max[1], q.alpha_max[2],
      q.P, q.pressure_by_type[0], q.pressure_by_type[1], q.pressure_by_type[2], q.P_L, q.P_S,
      q.E_kin, q.E_pot, q.Q6_LL, q.crystal_L};
  if (damping) v.push_back(q.P_damp);
  return v;
}

void write_series_header(std::ostream& out, bool damping, const std::vector<std::string>& extra_comments) {
  out << "# jamlines series " << JAMLINES_VERSION << ": one row per frame; columns (name: meaning [unit]):\n";
  for (const auto& c : series_columns(damping)) out << "#   " << c.name << ": " << c.meaning << " [" << c.unit << "]\n";
  out << "# Tilde quantities use non-rattlers only: the k-core of the contact graph (particles with fewer\n"
         "#   than k contacts removed recursively). NA marks a value that does not exist (a species\n"
         "#   absent, an average over no particles or contacts).\n"
         "# Pressures: sigma_ab = (1/V) sum over contacts of f_a l_b, l = x_i - x_j (minimum image),\n"
         "#   f = kappa_n alpha n_ij (elastic, static); P = tr(sigma)/3 = P_LL + P_LS + P_SS with every\n"
         "#   mixed contact counted once. Species pressures P_L = P_LL + P_LS/2, P_S = P_SS + P_LS/2,\n"
         "#   so that P_L + P_S = P (Appendix B writes P_L = P_LL + P_LS, counting mixed contacts twice).\n"
         "# Lengths in units of 2 r_L (the large diameter); phi, n, c, Z are dimensionless.\n";
  for (const auto& e : extra_comments) out << "# " << e << "\n";
  bool first = true;
  for (const auto& c : series_columns(damping)) {
    out << (first ? "" : "\t") << c.name;
    first = false;
  }
  out << "\n";
}

void write_series_row(std::ostream& out, const SnapshotRow& row, bool damping) {
  static const std::size_t phase_col = [] {
    const auto& cols = series_columns(false);
    for (std::size_t c = 0; c < cols.size(); ++c)
      if (cols[c].name == "phase") return c;
    return cols.size();
  }();
  const auto values = series_values(row, damping);
  std::string line;
  line.reserve(640);
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (c) line += '\t';
    if (c == phase_col)
      line += to_string(row.phase);
    else if (!values[c] || !std::isfinite(*values[c]))
      line += "NA";  // never NaN in the file: a value that does not exist is NA
    else
      fmt::format_to(std::back_inserter(line), "{:.17g}", *values[c]);
  }
  line += '\n';
  out << line;
}

void write_series_tsv(std::ostream& out, const std::vector<SnapshotRow>& rows, bool damping,
                      const std::vector<std::string>& extra_comments) {
  write_series_header(out, damping, extra_comments);
  for (const auto& r : rows) write_series_row(out, r, damping);
}

// ---------------------------------------------------------------- reader

namespace {

// One parser for a file (text::LineReader) and a block in memory (text::LineCursor).
template <class Lines>
SeriesTable parse_series(Lines& lines, const std::string& path) {
  SeriesTable t;
  t.path = path;
  bool have_header = false;
  std::size_t phase_col = static_cast<std::size_t>(-1);
  std::vector<std::string_view> fields;
  while (const auto line = lines.next()) {
    const std::string_view v = *line;
    const std::int64_t lineno = lines.line_number();
    if (!v.empty() && v.front() == '#') {
      t.comments.emplace_back(v.substr(1));
      continue;
    }
    if (text::is_blank(v)) continue;
    text::split_at(v, '\t', fields);
    if (!have_header) {
      std::unordered_set<std::string> seen;
      for (const auto f : fields) {
        const std::string name(text::trim(f));
        if (name.empty()) throw FormatError(path, "empty column name in the header", std::nullopt, lineno);
        if (!seen.insert(name).second)
          throw FormatError(path, "duplicate column '" + name + "' in the header", std::nullopt, lineno);
        t.columns.push_back(name);
      }
      for (std::size_t c = 0; c < t.columns.size(); ++c)
        if (t.columns[c] == "phase") phase_col = c;
      have_header = true;
      continue;
    }
    if (fields.size() != t.columns.size())
      throw FormatError(path,
                        "expected " + std::to_string(t.columns.size()) + " tab-separated fields, found " +
                            std::to_string(fields.size()),
                        std::nullopt, lineno);
    std::vector<double> row(fields.size(), std::numeric_limits<double>::quiet_NaN());
    std::string phase_name;
    for (std::size_t c = 0; c < fields.size(); ++c) {
      const std::string_view f = text::trim(fields[c]);
      if (c == phase_col) {
        phase_name = std::string(f);
        const auto p = phase_from_string(phase_name);
        row[c] = p ? static_cast<double>(static_cast<std::int32_t>(*p)) : -1.0;
        continue;
      }
      if (f == "NA") continue;
      const auto x = text::to_double(f);
      if (!x || !std::isfinite(*x))
        throw FormatError(path, "column '" + t.columns[c] + "': " + text::quoted(f) + " is neither a number nor NA",
                          std::nullopt, lineno);
      row[c] = *x;
    }
    t.rows.push_back(std::move(row));
    t.phase.push_back(std::move(phase_name));
  }
  if (!have_header) throw FormatError(path, "no header row (file is empty or holds only comments)");
  return t;
}

}  // namespace

SeriesTable read_series_tsv(const std::string& path) {
  text::LineReader lines(path);
  return parse_series(lines, path);
}

SeriesTable read_series_tsv_text(std::string_view text, const std::string& path) {
  text::LineCursor lines(text);
  return parse_series(lines, path);
}

}  // namespace jamlines::analysis
