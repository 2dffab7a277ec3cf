// partials: the per-snapshot quantities of docs/conventions.md §4: non-rattler fractions, packing
// fractions, partial contact numbers (eqs. 4-7), overlaps, stress and pressures per contact
// type (Appendix B), energies.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>

#include "analysis/contact_network.hpp"
#include "analysis/rattlers.hpp"
#include "formats/snapshot.hpp"

namespace jamlines::analysis {

using Mat3 = std::array<Vec3, 3>;

struct PartialsOptions {
  /// Normal stiffness, used when the run's parameters have no "kappa_n" (see
  /// with_run_parameters); units of the file's stiffness (1 in jamlines units).
  double kappa_n = 1.0;
  /// Also compute the dashpot part f = gamma_n d(alpha)/dt (needs velocities and gamma_n).
  bool damping = false;
  /// Normal damping coefficient (force per velocity), used when the run's parameters have
  /// no "gamma_n"; required for `damping` then.
  std::optional<double> gamma_n;
  /// Rate of the affine deformation L'/L (units of 1/t_u) when the velocities are relative
  /// to the affine flow (jamlines' producer writes them so): the relative velocity at a
  /// contact is then v_i - v_j + rate l. A frame's "strain_rate" observable wins over it.
  double strain_rate = 0.0;
  /// The length unit of every reported quantity, 2 r_L, in the file's length unit.
  /// nullopt: twice the largest radius of the large species (of all particles if there is
  /// no large one); 1 for jamlines files.
  std::optional<double> length_unit;
  /// Throws std::invalid_argument naming the option for kappa_n not finite and > 0,
  /// gamma_n not finite and >= 0, or length_unit not finite and > 0.
  void validate() const;
};

/// `options` with kappa_n and gamma_n taken from the run's parameters where present
/// (the file's values win over the fallbacks), validated.
PartialsOptions with_run_parameters(PartialsOptions options, const RunInfo& info);

/// Everything measured on one snapshot. nullopt marks a value that does not exist (a
/// species absent from the file, an average over nothing): written NA / null, never NaN.
/// Lengths in units of 2 r_L; stress and pressures in units of kappa_n / (2 r_L) with
/// f = kappa_n alpha (dimensionless for jamlines files); energies in kappa_n (2 r_L)^2.
struct SnapshotQuantities {
  std::size_t n_particles = 0;
  std::size_t n_large = 0, n_small = 0;            ///< N_L, N_S
  std::size_t ntilde_large = 0, ntilde_small = 0;  ///< non-rattlers per species
  std::optional<double> n_L, n_S;  ///< non-rattler fractions N~_L / N_L, N~_S / N_S
  std::optional<double> c_L, c_S;  ///< fractions with at least one contact
  double phi = 0.0;                ///< volume fraction of all particles
  double phi_tilde = 0.0;          ///< of non-rattlers
  std::optional<double> phi_tilde_L, phi_tilde_S;

  std::optional<double> Z;  ///< 2 C / N, all contacts and particles
  std::optional<double> Z_tilde;  ///< 2 C~ / N~, contacts between non-rattlers
  std::optional<double> Z_tilde_LL, Z_tilde_LS;  ///< per large non-rattler, eqs. (4), (5)
  std::optional<double> Z_tilde_SS, Z_tilde_SL;  ///< per small non-rattler, eqs. (6), (7)

  std::array<std::size_t, 3> contacts{0, 0, 0};       ///< all contacts per PairType
  std::array<std::size_t, 3> core_contacts{0, 0, 0};  ///< contacts between non-rattlers
  std::array<std::optional<double>, 3> alpha_mean{};  ///< mean overlap per type, units of 2 r_L
  std::array<std::optional<double>, 3> alpha_max{};   ///< largest overlap per type

  /// Elastic (static) stress sigma_ab = (1/V) sum_c f_a l_b per contact type (eq. B2, each
  /// mixed contact once) and in total.
  std::array<Mat3, 3> stress_by_type{};
  Mat3 stress{};
  /// Pressures tr(sigma)/3 per contact type (eqs. B4-B6); nullopt for a type that
  /// cannot occur because a species is absent. P = P_LL + P_LS + P_SS.
  std::array<std::optional<double>, 3> pressure_by_type{};
  double P = 0.0;
  /// Species pressures P_L = P_LL + P_LS/2, P_S = P_SS + P_LS/2, so that P_L + P_S = P.
  /// (Appendix B writes P_L = P_LL + P_LS, which counts every mixed contact twice.)
  std::optional<double> P_L, P_S;

  /// Dashpot part, only with PartialsOptions::damping.
  bool has_damping = false;
  std::array<Mat3, 3> damping_stress_by_type{};
  Mat3 damping_stress{};
  std::array<std::optional<double>, 3> damping_pressure_by_type{};
  std::optional<double> P_damp;

  double E_pot = 0.0;           ///< sum_c kappa_n alpha^2 / 2
  std::optional<double> E_kin;  ///< the frame's "kinetic_energy" observable, else sum m v^2 / 2 (density 1)

  /// Order of the large particles' own network (analysis/bond_order.hpp), filled by
  /// SnapshotAnalyzer: Q6 over the LL contacts and the crystal-like fraction of large ones.
  std::optional<double> Q6_LL, crystal_L;

  double length_unit = 1.0;  ///< 2 r_L in the file's length unit
  double kappa_n = 1.0;      ///< stiffness used
  std::optional<double> gamma_n;
};

/// Partials of one snapshot from its contact network and rattler analysis (freud style:
/// options in the constructor, compute(), const getter).
class Partials {
 public:
  explicit Partials(PartialsOptions options = {});

  /// `velocity` may be empty unless damping is requested; `kinetic_energy` and
  /// `strain_rate` are the frame's own observables if it has them. Throws std::invalid_argument for mismatched sizes, or
  /// damping without velocities or gamma_n.
  void compute(const Box& box, std::span<const double> radius, std::span<const Species> species,
               std::span<const Vec3> velocity, const ContactNetwork& network, const Rattlers& rattlers,
               std::optional<double> kinetic_energy = std::nullopt, std::optional<double> strain_rate = std::nullopt);
  void compute(const RunInfo& info, const Frame& frame, const ContactNetwork& network, const Rattlers& rattlers);

  const PartialsOptions& options() const { return options_; }
  bool computed() const { return computed_; }
  /// Throws std::logic_error before compute().
  const SnapshotQuantities& quantities() const;

 private:
  PartialsOptions options_;
  bool computed_ = false;
  SnapshotQuantities q_;
};

/// 2 r_L of a particle set: twice the largest radius of the large species, or of all
/// particles when there is no large one.
double large_diameter(std::span<const double> radius, std::span<const Species> species);

}  // namespace jamlines::analysis
