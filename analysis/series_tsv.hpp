// series_tsv: the series.tsv file of `jamlines series` (column contract in README / COMMON):
// its writer, and the reader used by `jamlines transitions|fit|modulus`.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <optional>
#include <ostream>
#include <string>
#include <string_view>
#include <vector>

namespace jamlines::analysis {

struct SnapshotRow;  // defined in analysis/series.hpp

/// One column of series.tsv: its name, meaning and unit (written as a '#' comment line).
struct SeriesColumn {
  std::string name, meaning, unit;
};

/// The columns of series.tsv, in the agreed order; "P_damp" is appended when `damping`.
/// Names: frame step time phase phi phi_tilde phi_tilde_L phi_tilde_S N_L N_S Ntilde_L
/// Ntilde_S n_L n_S c_L c_S Z Z_tilde Z_tilde_LL Z_tilde_LS Z_tilde_SS Z_tilde_SL
/// contacts_LL contacts_LS contacts_SS alpha_LL alpha_LS alpha_SS alpha_max_LL
/// alpha_max_LS alpha_max_SS P P_LL P_LS P_SS P_L P_S E_kin E_pot [P_damp].
const std::vector<SeriesColumn>& series_columns(bool damping);

/// The values of one row, one per entry of series_columns(damping) and in that order
/// (nullopt = NA). "phase" holds the integer code of jamlines::Phase; the writer prints its
/// name. Shared by the TSV writer and `jamlines contacts --json`.
std::vector<std::optional<double>> series_values(const SnapshotRow& row, bool damping);

/// A series.tsv read back. Values that do not exist (written `NA`) are quiet NaN in
/// `rows`; use value() or is_na() to tell them apart from numbers. The "phase" column is
/// text: its name is kept in `phase[row]`, and `rows[row][index("phase")]` holds the
/// integer code of jamlines::Phase (-1 when the name is not a known phase).
struct SeriesTable {
  std::string path;                        ///< file it was read from
  std::vector<std::string> comments;       ///< the '#' lines, without the leading '#'
  std::vector<std::string> columns;        ///< header names, in file order
  std::vector<std::vector<double>> rows;   ///< rows[r][c], one row per frame
  std::vector<std::string> phase;          ///< phase name per row ("" if no phase column)

  std::size_t size() const { return rows.size(); }
  bool has(const std::string& name) const;
  /// Column position; throws std::out_of_range naming the column (and file) when absent.
  std::size_t index(const std::string& name) const;
  /// Value in row `row` of column `name` (NaN where NA); throws std::out_of_range for an
  /// unknown column or a row past the end.
  double at(std::size_t row, const std::string& name) const;
  /// nullopt where the file says NA.
  std::optional<double> value(std::size_t row, const std::string& name) const;
  bool is_na(std::size_t row, const std::string& name) const { return !value(row, name).has_value(); }
  /// A whole column (NaN where NA).
  std::vector<double> column(const std::string& name) const;
  /// Throws FormatError naming the file and every missing column.
  void require(const std::vector<std::string>& names) const;
};

/// Reads series.tsv. Throws FormatError "file: line L: problem" for a missing file, no
/// header, a duplicate column name, a row with the wrong number of fields, or a field that
/// is neither a number nor NA.
SeriesTable read_series_tsv(const std::string& path);
/// The same from the file's text in memory; `path` names the source in the table and in
/// messages.
SeriesTable read_series_tsv_text(std::string_view text, const std::string& path);

/// Writes the '#' comment block (one line per column: name, meaning, unit, plus the notes
/// on the pressure convention) and the header row.
void write_series_header(std::ostream& out, bool damping, const std::vector<std::string>& extra_comments = {});
/// Writes one row (tab-separated, `NA` for absent values, doubles with 17 significant
/// digits so that reading back is exact).
void write_series_row(std::ostream& out, const SnapshotRow& row, bool damping);

/// Writes header and rows (the whole file) to `out`; the command line writes it to a file
/// through cli/output_file.hpp (atomically, never onto an input).
void write_series_tsv(std::ostream& out, const std::vector<SnapshotRow>& rows, bool damping,
                      const std::vector<std::string>& extra_comments = {});

}  // namespace jamlines::analysis
