#include "psvf/assist/assist_params.hpp"

#include <algorithm>
#include <cmath>
#include <map>
#include <sstream>

#include "../core/check.hpp"

namespace psvf::assist {
namespace {
using Field = double AssistParams::*;

const std::map<std::string, Field>& fields() {
  static const std::map<std::string, Field> f = {
      {"rot_scale", &AssistParams::rot_scale}, {"beta", &AssistParams::beta},
      {"gamma", &AssistParams::gamma},         {"c_tau", &AssistParams::c_tau},
      {"rho", &AssistParams::rho},             {"c_max", &AssistParams::c_max},
      {"c_min", &AssistParams::c_min},         {"conf_lo", &AssistParams::conf_lo},
      {"conf_hi", &AssistParams::conf_hi},     {"admittance", &AssistParams::admittance},
      {"gain", &AssistParams::gain},           {"max_linear_speed", &AssistParams::max_linear_speed},
      {"max_angular_speed", &AssistParams::max_angular_speed},
      {"c0", &AssistParams::c0},               {"c1", &AssistParams::c1},
      {"alpha_max", &AssistParams::alpha_max}, {"r_in", &AssistParams::r_in},
      {"r_out", &AssistParams::r_out},         {"kappa", &AssistParams::kappa},
  };
  return f;
}

const std::map<std::string, std::vector<std::string>>& keys_by_law() {
  static const std::map<std::string, std::vector<std::string>> k = [] {
    const std::vector<std::string> shared = {"rot_scale", "beta", "gamma"};
    const std::vector<std::string> auton = {"gain", "max_linear_speed", "max_angular_speed"};
    auto with = [&](std::vector<std::string> extra, bool autonomous = false) {
      std::vector<std::string> out = shared;
      if (autonomous) out.insert(out.end(), auton.begin(), auton.end());
      out.insert(out.end(), extra.begin(), extra.end());
      return out;
    };
    return std::map<std::string, std::vector<std::string>>{
        {"none", with({})},
        {"psvf", with({"c_tau", "method"})},
        {"psvf_goal", with({"method", "rho", "c_max", "c_min", "conf_lo", "conf_hi"})},
        {"line_vf", with({"c_tau", "admittance"})},
        {"ortho_impedance", with({"c_tau", "admittance"})},
        {"blend", with({"c0", "c1", "alpha_max"}, true)},
        {"blend_envelope", with({"alpha_max", "r_in", "r_out"}, true)},
        {"hindsight", with({"kappa"}, true)},
    };
  }();
  return k;
}

// Levenshtein distance, for "did you mean".
size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<size_t> row(b.size() + 1);
  for (size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (size_t i = 1; i <= a.size(); ++i) {
    size_t prev = row[0];
    row[0] = i;
    for (size_t j = 1; j <= b.size(); ++j) {
      const size_t cur = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, prev + (a[i - 1] == b[j - 1] ? 0 : 1)});
      prev = cur;
    }
  }
  return row[b.size()];
}

void check_key(const std::string& key, const std::string& law) {
  const auto& all = all_keys();
  if (std::find(all.begin(), all.end(), key) == all.end()) {
    std::string best;
    size_t bd = 3;
    for (const auto& k : all)
      if (size_t d = edit_distance(key, k); d < bd) bd = d, best = k;
    detail::fail("unknown assistance parameter '" + key + "'" +
                 (best.empty() ? std::string() : " (did you mean '" + best + "'?)"));
  }
  if (law.empty()) return;
  const auto& used = law_keys(law);
  if (std::find(used.begin(), used.end(), key) == used.end()) {
    std::string list;
    for (const auto& k : used) list += (list.empty() ? "" : ", ") + k;
    detail::fail("parameter '" + key + "' is not used by the law '" + law + "' (it takes " + list + ")");
  }
}

void require(bool ok, const char* field, double value, const char* what) {
  if (ok) return;
  std::ostringstream s;
  s << field << " = " << value << " " << what;
  detail::fail(s.str());
}
}  // namespace

const std::vector<std::string>& all_keys() {
  static const std::vector<std::string> k = [] {
    std::vector<std::string> out;
    for (const auto& [name, f] : fields()) out.push_back(name);
    out.push_back("method");
    std::sort(out.begin(), out.end());
    return out;
  }();
  return k;
}

const std::vector<std::string>& law_keys(const std::string& law) {
  const auto& k = keys_by_law();
  auto it = k.find(law);
  if (it == k.end()) {
    std::string list;
    for (const auto& [name, keys] : k) list += (list.empty() ? "" : ", ") + name;
    detail::fail("law: unknown assistance law '" + law + "' (known: " + list + ")");
  }
  return it->second;
}

void AssistParams::set(const std::string& key, double value, const std::string& law) {
  check_key(key, law);
  if (key == "method") detail::fail("method: expected \"greedy\" or \"cone\", got a number");
  this->*fields().at(key) = value;
}

double AssistParams::get(const std::string& key) const {
  check_key(key, "");
  if (key == "method") detail::fail("method: not a number (\"greedy\" or \"cone\")");
  return this->*fields().at(key);
}

void AssistParams::set(const std::string& key, const std::string& value, const std::string& law) {
  check_key(key, law);
  if (key != "method") detail::fail(key + ": expected a number, got the string \"" + value + "\"");
  method = method_from_string(value);
}

void AssistParams::validate() const {
  auto finite = [](double x) { return std::isfinite(x); };
  require(finite(rot_scale) && rot_scale > 0.0, "rot_scale", rot_scale, "must be finite and > 0");
  require(finite(beta) && beta >= 0.0, "beta", beta, "must be finite and >= 0");
  require(gamma >= 0.0 && gamma <= 1.0, "gamma", gamma, "must be in [0, 1]");
  require(c_tau >= 0.0 && c_tau <= 1.0, "c_tau", c_tau, "must be in [0, 1]");
  require(rho > 0.0 && rho <= 1.0, "rho", rho, "must be in (0, 1]");
  require(c_max >= 0.0 && c_max <= 1.0, "c_max", c_max, "must be in [0, 1]");
  require(c_min >= 0.0 && c_min <= c_max, "c_min", c_min, "must be in [0, c_max]");
  require(finite(conf_lo), "conf_lo", conf_lo, "must be finite");
  require(finite(conf_hi) && conf_hi > conf_lo, "conf_hi", conf_hi, "must be finite and > conf_lo");
  require(finite(admittance) && admittance >= 0.0, "admittance", admittance, "must be finite and >= 0");
  require(finite(gain) && gain >= 0.0, "gain", gain, "must be finite and >= 0");
  require(finite(max_linear_speed) && max_linear_speed > 0.0, "max_linear_speed", max_linear_speed,
          "must be finite and > 0");
  require(finite(max_angular_speed) && max_angular_speed > 0.0, "max_angular_speed", max_angular_speed,
          "must be finite and > 0");
  require(finite(c0), "c0", c0, "must be finite");
  require(finite(c1) && c1 > c0, "c1", c1, "must be finite and > c0");
  require(alpha_max >= 0.0 && alpha_max <= 1.0, "alpha_max", alpha_max, "must be in [0, 1]");
  require(finite(r_in) && r_in >= 0.0, "r_in", r_in, "must be finite and >= 0");
  require(finite(r_out) && r_out > r_in, "r_out", r_out, "must be finite and > r_in");
  require(finite(kappa) && kappa >= 0.0, "kappa", kappa, "must be finite and >= 0");
}

}  // namespace psvf::assist
