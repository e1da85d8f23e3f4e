#pragma once
/// \file assist_params.hpp
/// The parameters of every assistance law, one plain struct with defaults (docs/assist.md gives
/// each with its unit and reasoning). A law reads the fields it uses; set() builds the struct from
/// a TOML table or a dict, key by key, and rejects keys that the chosen law does not use.
#include <string>
#include <vector>

#include "psvf/core/status.hpp"

namespace psvf::assist {

struct AssistParams {
  // --- shared
  double rot_scale = 0.1;   ///< [m/rad] weight of rotation in fixture vectors, distances, twists (> 0)
  // --- goal posterior (every law gets the same one)
  double beta = 30.0;       ///< [1/m] evidence per metre of approach
  double gamma = 1.0;       ///< retention of old evidence per update, [0, 1]
  // --- psvf, line_vf, ortho_impedance
  double c_tau = 0.2;       ///< attenuation of the residual, [0, 1]
  Method method = Method::kGreedy;  ///< psvf, psvf_goal: "greedy" (paper) or "cone"
  // --- psvf_goal
  double rho = 0.5;         ///< goals with P(g) ≥ rho · max P are in δ*, (0, 1]
  double c_max = 1.0;       ///< c_τ at low confidence, [0, 1]
  double c_min = 0.2;       ///< c_τ at high confidence, [0, c_max]
  double conf_lo = 0.5;     ///< confidence at or below which c_τ = c_max
  double conf_hi = 0.95;    ///< confidence at or above which c_τ = c_min (> conf_lo)
  // --- line_vf, ortho_impedance
  double admittance = 1.0;  ///< c: output per unit input (≥ 0)
  // --- blend, blend_envelope, hindsight: the autonomous twist a = gain · [p* − p; log(q* ⊗ q⁻¹)]
  double gain = 2.0;               ///< [1/s] (≥ 0)
  double max_linear_speed = 0.2;   ///< [m/s] cap of ‖a_v‖: the user's largest linear speed (> 0)
  double max_angular_speed = 0.8;  ///< [rad/s] cap of ‖a_ω‖: the user's largest angular speed (> 0)
  // --- blend: α = clip((conf − c0)/(c1 − c0), 0, alpha_max)
  double c0 = 0.5;
  double c1 = 0.9;                 ///< > c0
  double alpha_max = 0.8;          ///< [0, 1]; also blend_envelope's largest α
  // --- blend_envelope: α = alpha_max · clip((r_out − d)/(r_out − r_in), 0, 1)
  double r_in = 0.03;              ///< [m] full α inside (≥ 0)
  double r_out = 0.15;             ///< [m] no α outside (> r_in)
  // --- hindsight: v = φ + kappa Σ_g P(g) a_g
  double kappa = 0.5;              ///< (≥ 0)

  /// Sets one numeric field by name. Throws std::invalid_argument for an unknown key (with a
  /// "did you mean"), or a key that `law` does not use (law empty: any law's key is taken).
  void set(const std::string& key, double value, const std::string& law = "");
  /// Sets `method` ("greedy" / "cone"); other keys throw.
  void set(const std::string& key, const std::string& value, const std::string& law = "");
  /// Value of a numeric field by name (throws std::invalid_argument for an unknown or non-numeric key).
  double get(const std::string& key) const;
  /// Throws std::invalid_argument naming the first bad field and its value.
  void validate() const;
};

/// The keys `law` reads (shared and posterior keys included); throws for an unknown law name.
const std::vector<std::string>& law_keys(const std::string& law);
/// Every key of AssistParams.
const std::vector<std::string>& all_keys();

}  // namespace psvf::assist
