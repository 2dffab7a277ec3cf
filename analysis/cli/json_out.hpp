// json_out: a small streaming JSON writer for the --json output of transitions, fit,
// modulus and model, and the JSON form of a power-law fit (glue only). Non-finite numbers
// and absent optionals become null.
#pragma once

#include <fmt/core.h>

#include <cmath>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "analysis/fit_range_scan.hpp"

namespace jamlines::cli {

class JsonWriter {
 public:
  JsonWriter& begin_object() { return open('{', true); }
  JsonWriter& begin_array() { return open('[', false); }
  JsonWriter& end() {
    const Level l = stack_.back();
    stack_.pop_back();
    if (l.count > 0) newline();
    out_ += l.object ? '}' : ']';
    if (stack_.empty()) out_ += '\n';
    return *this;
  }
  JsonWriter& key(std::string_view k) {
    separator();
    string_literal(k);
    out_ += ": ";
    pending_key_ = true;
    return *this;
  }
  JsonWriter& value(double x) { return raw(std::isfinite(x) ? fmt::format("{}", x) : "null"); }
  JsonWriter& value(std::int64_t x) { return raw(std::to_string(x)); }
  JsonWriter& value(std::uint64_t x) { return raw(std::to_string(x)); }
  JsonWriter& value(int x) { return value(static_cast<std::int64_t>(x)); }
  JsonWriter& value(bool b) { return raw(b ? "true" : "false"); }
  JsonWriter& value(std::string_view s) {
    separator();
    string_literal(s);
    return *this;
  }
  JsonWriter& value(const char* s) { return value(std::string_view(s)); }
  JsonWriter& value(const std::string& s) { return value(std::string_view(s)); }
  template <class T>
  JsonWriter& value(const std::optional<T>& v) {
    return v ? value(*v) : null();
  }
  template <class T>
  JsonWriter& value(const std::vector<T>& v) {
    begin_array();
    for (const auto& x : v) value(x);
    return end();
  }
  JsonWriter& null() { return raw("null"); }
  template <class T>
  JsonWriter& field(std::string_view k, const T& v) {
    key(k);
    return value(v);
  }
  const std::string& str() const { return out_; }

 private:
  struct Level {
    bool object;
    std::size_t count;
  };
  JsonWriter& open(char c, bool object) {
    separator();
    out_ += c;
    stack_.push_back({object, 0});
    return *this;
  }
  JsonWriter& raw(const std::string& s) {
    separator();
    out_ += s;
    return *this;
  }
  // Before a value: the comma and indentation, unless it follows its key.
  void separator() {
    if (pending_key_) {
      pending_key_ = false;
      return;
    }
    if (stack_.empty()) return;
    if (stack_.back().count++ > 0) out_ += ',';
    newline();
  }
  void newline() {
    out_ += '\n';
    out_.append(2 * stack_.size(), ' ');
  }
  void string_literal(std::string_view s) {
    out_ += '"';
    for (unsigned char c : s) {
      switch (c) {
        case '"':
          out_ += "\\\"";
          break;
        case '\\':
          out_ += "\\\\";
          break;
        case '\n':
          out_ += "\\n";
          break;
        case '\t':
          out_ += "\\t";
          break;
        case '\r':
          out_ += "\\r";
          break;
        default:
          if (c < 0x20)
            out_ += fmt::format("\\u{:04x}", static_cast<unsigned>(c));
          else
            out_ += static_cast<char>(c);
      }
    }
    out_ += '"';
  }
  std::string out_;
  std::vector<Level> stack_;
  bool pending_key_ = false;
};

/// A power-law fit as a JSON object (parameters null when absent; errors null when dof = 0).
inline void write_fit(JsonWriter& j, const analysis::PowerLawFit& f) {
  j.begin_object();
  j.field("status", analysis::to_string(f.status)).field("message", f.message);
  j.field("phi_J", f.params ? std::optional<double>(f.params->phi_j) : std::nullopt);
  j.field("a", f.params ? std::optional<double>(f.params->a) : std::nullopt);
  j.field("P0", f.params ? std::optional<double>(f.params->p0) : std::nullopt);
  j.key("errors");
  if (f.errors)
    j.begin_object().field("phi_J", f.errors->phi_j).field("a", f.errors->a).field("P0", f.errors->p0).end();
  else
    j.null();
  j.key("covariance");
  if (f.covariance) {
    j.begin_array();
    for (int r = 0; r < 3; ++r) {
      j.begin_array();
      for (int c = 0; c < 3; ++c) j.value((*f.covariance)(r, c));
      j.end();
    }
    j.end();
  } else {
    j.null();
  }
  j.field("phi_J_fixed", f.phi_j_fixed).field("chi2", f.chi2).field("dof", static_cast<std::uint64_t>(f.dof));
  j.field("points", static_cast<std::uint64_t>(f.n_points))
      .field("dropped", static_cast<std::uint64_t>(f.n_dropped));
  j.field("phi_min", f.phi_min)
      .field("phi_max", f.phi_max)
      .field("iterations", static_cast<std::uint64_t>(f.iterations));
  j.end();
}

}  // namespace jamlines::cli
