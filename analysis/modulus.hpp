// modulus: bulk modulus K = phi dP/dphi = phi P0 a (phi - phi_J)^(a-1) (Sec. V) at
// phi_J + 0.01 of a transition (Fig. 14), split by species (K_L, K_S) and by contact type
// (K_LL, K_SS, K_LS), with statistical and fit-range errors and the five-point cross-check.
//
// One consistent decomposition, so that the sums hold to round-off:
//  - K_L and K_S come from power-law fits of P_L and P_S (the paper's Sec. V and Appendix
//    C), and K = K_L + K_S by definition (as the paper writes it). A fit of the total P is
//    not used: P is a sum of two power laws with different onsets where there are two
//    transitions, which no single power law follows.
//  - A contact-type modulus is the species' modulus times the share of that species'
//    stiffness the contact type carries there: c = (dP_ij/dphi) / (dP_species/dphi), both
//    slopes from a least-squares line through the frames within +-share_half_width of the
//    reading point (inside the species fit's points). The mixed contacts count half on
//    each species (P_L = P_LL + P_LS/2, P_S = P_SS + P_LS/2), so K_LL = c_LL K_L,
//    K_SS = c_SS K_S, K_LS = c_LS,L K_L + c_LS,S K_S; the slope is linear in the data, so
//    the shares of a species add to 1 and K_LL + K_SS + K_LS = K_L + K_S = K. (Own
//    power-law fits of the contact types would break the sums, and P_LS, rising smoothly
//    between the transitions, belongs to neither of them.) The errors of a share are not
//    propagated: it multiplies its species' errors.
// Errors: statistical from the fit covariance, systematic from the fit range (half the
// spread of K over the fits of the plateau window); a sum adds the statistical parts in
// quadrature and the systematic parts linearly (the range choices of the parts may move
// together); the total is sqrt(stat^2 + sys^2).
#pragma once

#include <cstddef>
#include <optional>
#include <span>
#include <string>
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
  double offset = 0.01;  ///< K is read at phi_J + offset (the paper: 1 % above phi_J)
  /// A fit is used for K only when its phi_J lies in [phi_J - this, phi_J + one frame
  /// spacing] of the transition its part belongs to (the frame spacing: the resolution of
  /// the transition's phi_J) ...
  double phi_j_below = 0.02;
  double a_max = 3.0;  ///< ... and its exponent is at most this (Sec. V: a ~ 1.1-1.5)
  /// Every fit for K uses the points up to the site's phi_J + this only: K is a local
  /// slope at 1 % above jamming, and far above it the overlaps bend the power law (Appendix
  /// C). A part starts above the phi_J of the transition it belongs to, so at a second
  /// transition P_L's fit spans both (the paper's K_L) and P_S's is narrow.
  double narrow_range = 0.03;
  /// At a second transition P_S's fit has phi_J held at or above phi_J2 - phi_j_below (a
  /// bounded fit: on the bound when the free fit runs below) and a prior a_S ~ N(a_L, this)
  /// (Appendix C: a_S kept close to a_L), a_L from the P_L fit used for K_L there.
  /// Dimensionless.
  double a_prior_width = 0.1;
  /// Half-width of the window (in phi) of the local slopes behind the contact-type shares:
  /// half the offset, the frames nearest the reading point. Dimensionless.
  double share_half_width = 0.005;
  RangeScanOptions scan{};  ///< fit-range scan and plateau per part (phi_start, must_cover set here)
  void validate() const;
};

/// The pressures of the branch, one entry per frame; an absent part (no such species or
/// contacts) is empty or all NaN. P_L = P_LL + P_LS/2 and P_S = P_SS + P_LS/2.
struct PressureParts {
  std::vector<double> p, p_l, p_s, p_ll, p_ss, p_ls;
};

/// Where K is read.
struct ModulusSite {
  double phi_j = 0.0;  ///< phi_J of the transition where K is read (volume fraction)
  /// For a second transition: phi_J of the first. The large particles jammed there, so
  /// P_L's fit belongs to the first transition, P_S's to the second.
  std::optional<double> phi_j_first;
  std::string label = "first";  ///< the transition's name in the parts' belongs_to
};

enum class PartStatus { ok, not_jammed, failed };
const char* to_string(PartStatus s);

struct ModulusPart {
  std::string name, pressure;  ///< "K_L" and "P_L", ...
  PartStatus status = PartStatus::failed;
  std::string reason;  ///< why failed or not jammed; how derived when ok
  double k = 0.0;      ///< at phi_eval (0 when not jammed or failed)
  ErrorParts error;    ///< statistical and fit-range parts
  /// Species parts (and K when there are no species columns): the part's own fit.
  std::string belongs_to;          ///< "first" or "second": whose phi_J bounds the fit
  double phi_ref = 0.0;            ///< that transition's phi_J
  std::optional<RangeScan> scan;   ///< the whole scan (Figs. 15-16)
  std::optional<PowerLawFit> fit;  ///< the chosen fit, when it passed the checks
  std::string fit_rule;            ///< the range and prior used, in words
  /// Contact-type parts: the shares c of each species' stiffness at phi_eval (file comment).
  std::optional<double> share_l, share_s;
  /// Five-point cross-check at phi_eval: phi dP/dphi of the data on the jammed side,
  /// linearly interpolated between frames.
  std::optional<double> five_point_at_eval;
  std::vector<std::optional<double>> k_fit, k_five_point;  ///< per frame of ModulusReport::phi
  bool interpolation() const { return fit && fit->interpolation(); }
};

struct ModulusReport {
  double phi_ref = 0.0, phi_eval = 0.0;  ///< phi_J of the transition, and phi_J + offset
  double resolution = 0.0;               ///< median frame spacing of the branch
  std::vector<double> phi;               ///< the branch, ascending
  std::vector<ModulusPart> parts;        ///< K, K_L, K_S, K_LL, K_SS, K_LS (the present ones)
  const ModulusPart* part(const std::string& name) const;
};

/// Why a fit may not give K at the transition phi_ref it belongs to (empty: it may): not
/// converged, phi_J outside [phi_ref - phi_j_below, phi_ref + resolution] (resolution: the
/// frame spacing, the grid resolution of the transition's phi_J), or a > a_max.
std::string why_not_for_k(const PowerLawFit& f, double phi_ref, double resolution, const ModulusOptions& o = {});

/// The median spacing of distinct phi values (0 for fewer than two).
double frame_spacing(std::span<const double> phi);

/// Fits the species' pressures at the site and derives every modulus (see the file
/// comment). Never evaluates a fit outside the points it used: a part whose data do not
/// allow K at phi_eval is failed with the reason. Throws std::invalid_argument for
/// mismatched lengths, NaN in phi or in a present part, repeated phi values, or fewer than
/// 5 frames.
ModulusReport compute_moduli(std::span<const double> phi, const PressureParts& parts, const ModulusSite& site,
                             const ModulusOptions& options = {});

}  // namespace jamlines::analysis
