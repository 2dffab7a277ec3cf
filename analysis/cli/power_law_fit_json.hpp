// power_law_fit_json: a power-law fit as JSON (fit, modulus); parameters null when absent,
// errors and covariance null when dof = 0.
#pragma once

#include "analysis/cli/json.hpp"
#include "analysis/power_law_fit.hpp"

namespace jamlines::analysis {

inline void to_json(cli::Json& j, const PowerLawFit& f) {
  const auto param = [&](double PowerLawParams::*p) {
    return f.params ? std::optional<double>((*f.params).*p) : std::nullopt;
  };
  j = cli::Json::object();
  j["status"] = to_string(f.status);
  j["message"] = f.message;
  j["phi_J"] = param(&PowerLawParams::phi_j);
  j["a"] = param(&PowerLawParams::a);
  j["P0"] = param(&PowerLawParams::p0);
  j["errors"] = nullptr;
  if (f.errors) j["errors"] = {{"phi_J", f.errors->phi_j}, {"a", f.errors->a}, {"P0", f.errors->p0}};
  j["covariance"] = nullptr;
  if (f.covariance) {
    auto& c = j["covariance"];
    for (int r = 0; r < 3; ++r) c.push_back({(*f.covariance)(r, 0), (*f.covariance)(r, 1), (*f.covariance)(r, 2)});
  }
  j["phi_J_fixed"] = f.phi_j_fixed;
  j["chi2"] = f.chi2;
  j["dof"] = f.dof;
  j["points"] = f.n_points;
  j["dropped"] = f.n_dropped;
  j["phi_min"] = f.phi_min;
  j["phi_max"] = f.phi_max;
  j["iterations"] = f.iterations;
}

}  // namespace jamlines::analysis
