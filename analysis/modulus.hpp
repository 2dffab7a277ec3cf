// modulus: bulk modulus K = phi dP/dphi = phi P0 a (phi - phi_J)^(a-1) (Sec. V) per part
// (K_L, K_S, K_LL, K_SS, K_LS) and total, at phi_J + 0.01 (Fig. 14) with errors propagated
// from the fit covariance, and the cross-check K = phi dP/dphi by the five-point derivative.
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "analysis/fit_range_scan.hpp"

namespace jamlines::analysis {

/// K from a power-law fit at one phi; dimensionless (units of kappa_n / (2 r_L), as P).
struct ModulusValue {
  double phi = 0.0;             ///< where evaluated
  double k = 0.0;               ///< 0 at or below the fit's phi_J (that part is not jammed)
  std::optional<double> error;  ///< standard error from the covariance of (phi_J, a, P0)
  bool jammed = false;          ///< phi > phi_J of the fit
};

/// K = phi P0 a (phi - phi_J)^(a-1), error^2 = g^T C g with g = dK/d(phi_J, a, P0):
/// dK/dphi_J = -K (a-1)/(phi - phi_J), dK/da = K (1/a + ln(phi - phi_J)), dK/dP0 = K/P0.
/// Throws std::invalid_argument when the fit has no parameters or phi is not finite.
ModulusValue bulk_modulus(const PowerLawFit& fit, double phi);

/// K_i = phi_i dP/dphi at every point (phi strictly increasing, >= 5 points).
std::vector<double> bulk_modulus_five_point(std::span<const double> phi, std::span<const double> p);

struct ModulusOptions {
  double offset = 0.01;     ///< K is read at phi_ref + offset (the paper: 1 % above phi_J)
  RangeScanOptions scan{};  ///< fit-range scan and plateau per part (phi_start is set to phi_ref)
  void validate() const;
};

struct ModulusPart {
  std::string pressure;                 ///< "P", "P_L", ... (the fitted column)
  std::string name;                     ///< "K", "K_L", ...
  RangeScan scan;                       ///< the whole scan (Figs. 15-16)
  std::optional<PowerLawFit> fit;       ///< the chosen fit
  std::optional<ModulusValue> at_eval;  ///< K from the fit at phi_eval
  /// Five-point cross-check at phi_eval: phi dP/dphi of the data on the jammed side
  /// (frames above phi_ref and above the last with P <= p_floor max P), linearly
  /// interpolated between frames.
  std::optional<double> five_point_at_eval;
  std::vector<std::optional<double>> k_fit, k_five_point;  ///< per frame of ModulusReport::phi
};

struct ModulusReport {
  double phi_ref = 0.0, phi_eval = 0.0;  ///< phi_J of the transition used, and phi_J + offset
  std::vector<double> phi;               ///< the branch, ascending
  std::vector<ModulusPart> parts;
};

/// Fits every part (pressure columns, e.g. {"P", ...}) above phi_ref and evaluates K.
/// Parts whose values are all NaN (absent, e.g. P_SS without small particles) are skipped.
/// Throws std::invalid_argument for mismatched lengths, NaN in phi or in a present part,
/// or repeated phi values.
ModulusReport compute_moduli(std::span<const double> phi,
                             const std::vector<std::pair<std::string, std::vector<double>>>& parts,
                             double phi_ref, const ModulusOptions& options = {});

}  // namespace jamlines::analysis
