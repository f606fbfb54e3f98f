// [certify], [certify.region] and [certify.fixed], each key described once.
#include <cmath>

#include "certify/certify_spec.hpp"

namespace ftstune {
namespace certify {

const std::vector<std::string>& attitude_coordinates() {
  static const std::vector<std::string> names = {"r_x",        "r_y",        "r_z",           "omega_x",
                                                 "omega_y",    "omega_z",    "Omegad_x",      "Omegad_y",
                                                 "Omegad_z",   "Omegad_next_x", "Omegad_next_y", "Omegad_next_z"};
  return names;
}

const std::vector<std::string>& position_coordinates() {
  static const std::vector<std::string> names = {"b_err_x", "b_err_y", "b_err_z", "v_err_x", "v_err_y", "v_err_z"};
  return names;
}

const std::vector<std::string>& coordinates_of(Function f) {
  return f == Function::attitude ? attitude_coordinates() : position_coordinates();
}

namespace {

struct CoordinateDoc {
  const char* unit;
  const char* meaning;
  bool region_by_default;
};

CoordinateDoc attitude_doc(size_t i) {
  static const CoordinateDoc docs[] = {
      {"rad", "rotation vector r of Q_k = exp(r^) (the attitude error, R_d,k = I), x", true},
      {"rad", "r, y", true},
      {"rad", "r, z", true},
      {"rad/s", "omega_k = Omega_k - Q_k^T Omega_d,k (9), x", true},
      {"rad/s", "omega_k, y", true},
      {"rad/s", "omega_k, z", true},
      {"rad/s", "Omega_d,k, the desired angular velocity (tracking; 0: hover), x", false},
      {"rad/s", "Omega_d,k, y", false},
      {"rad/s", "Omega_d,k, z", false},
      {"rad/s", "Omega_d,k+1 (tracking), x", false},
      {"rad/s", "Omega_d,k+1, y", false},
      {"rad/s", "Omega_d,k+1, z", false}};
  return docs[i];
}

CoordinateDoc position_doc(size_t i) {
  static const CoordinateDoc docs[] = {{"m", "b~_k = b_k - b_d,k, x", true},      {"m", "b~_k, y", true},
                                       {"m", "b~_k, z", true},                   {"m/s", "v~_k = v_k - v_d,k, x", true},
                                       {"m/s", "v~_k, y", true},                 {"m/s", "v~_k, z", true}};
  return docs[i];
}

constexpr double kDefaultHalfWidth = 0.5;

Key region_key(const std::string& name, std::optional<std::array<double, 2>>& ref, const CoordinateDoc& d,
               std::function<bool()> applies) {
  Key k = custom_key(name, ValueType::pair, d.unit, "[lower, upper], finite, lower < upper, upper - lower finite",
                     d.meaning);
  k.shape = "[lower, upper]";
  k.default_text = d.region_by_default ? "[-0.5, 0.5]" : "fixed";
  k.get = [&ref, d] {
    return KeyValue(ref.value_or(d.region_by_default ? std::array<double, 2>{-kDefaultHalfWidth, kDefaultHalfWidth}
                                                     : std::array<double, 2>{0.0, 0.0}));
  };
  k.set = [&ref](const KeyValue& v) {
    const auto& p = std::get<std::array<double, 2>>(v);
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && p[0] < p[1]))
      return "must be [lower, upper] with finite lower < upper (got [" + short_number(p[0]) + ", " +
             short_number(p[1]) + "])";
    if (!std::isfinite(p[1] - p[0]))  // the volume fractions divide by the width
      return "must have a finite width upper - lower (got [" + short_number(p[0]) + ", " + short_number(p[1]) + "])";
    ref = p;
    return std::string();
  };
  k.present = [&ref] { return ref.has_value(); };
  k.applies = std::move(applies);
  return k;
}

Key fixed_key(const std::string& name, std::optional<double>& ref, const CoordinateDoc& d, std::function<bool()> applies) {
  Key k = optional_number_key(name, ref, any_number(), d.unit, d.region_by_default ? "in the region" : "0",
                              std::string("the value of ") + name + " when it is not in the region");
  k.applies = std::move(applies);
  return k;
}

}  // namespace

std::vector<ResolvedCoordinate> resolve_coordinates(const CertifySpec& spec) {
  const bool att = spec.function == Function::attitude;
  const auto& names = coordinates_of(spec.function);
  std::vector<ResolvedCoordinate> out;
  for (size_t i = 0; i < names.size(); ++i) {
    const CoordinateDoc d = att ? attitude_doc(i) : position_doc(i);
    const auto& region = att ? spec.attitude_region[i] : spec.position_region[i];
    const auto& fixed = att ? spec.attitude_fixed[i] : spec.position_fixed[i];
    ResolvedCoordinate c;
    c.name = names[i];
    if (fixed) {
      c.lower = c.upper = *fixed;
    } else if (region) {
      c.in_region = true;
      c.lower = (*region)[0];
      c.upper = (*region)[1];
    } else if (d.region_by_default) {
      c.in_region = true;
      c.lower = -kDefaultHalfWidth;
      c.upper = kDefaultHalfWidth;
    }
    out.push_back(c);
  }
  return out;
}

// The [certify] section as data: one schema entry per key (the README's table and every
// check come from it), longer than ~80 lines on purpose.
Section certify_section(CertifySpec& s) {
  auto is = [&s](Function f) { return [&s, f] { return s.function == f; }; };
  auto rate = [&s] { return s.condition == Condition::rate; };
  Key gamma = number_key("gamma", s.gamma, positive(), "", "rate: gamma of dV + gamma V^alpha < 0");
  gamma.applies = rate;
  gamma.applies_when = "with condition = \"rate\"";
  Key alpha = number_key("alpha", s.alpha, left_open_interval(0, 1, "alpha"), "", "rate: alpha (Lemma 3.1)");
  alpha.applies = rate;
  alpha.applies_when = "with condition = \"rate\"";
  Key position_V = choice_key("position_V", s.position_V, "position: V_l = 1/2 l^T l (46) or V_pos (35)");
  position_V.applies = is(Function::position);
  position_V.applies_when = "with function = \"position\"";
  Key psi = choice_key("psi_form", s.psi_form,
                       "attitude, psi part: h(psi^T J psi) by eq (68) (reduced), the core's law + plant (literal), "
                       "or both intersected");
  psi.applies = is(Function::attitude);
  psi.applies_when = "with function = \"attitude\"";
  Key morse = choice_key("morse_form", s.morse_form,
                         "attitude, Morse part: -<Q_{k+1} - Q_k, K> from exp - I (increment), the difference of "
                         "morse() (entries), or both");
  morse.applies = is(Function::attitude);
  morse.applies_when = "with function = \"attitude\"";
  Key pform = choice_key("position_form", s.position_form,
                         "position: V_l by l_{k+1} = L_k l_k (49-50) / V_pos expanded (reduced), the core's law + "
                         "fully actuated plant + law at k+1 (literal), or both");
  pform.applies = is(Function::position);
  pform.applies_when = "with function = \"position\"";
  Key depth = integer_key("max_depth", s.max_depth, 0, "", "largest number of bisections from the region (<= 120)");
  depth.rule = "integer in [0, 120]";
  Section sec{"certify",
              "a certified region: one-step Lyapunov decrease over a box by interval branch and bound (certify)",
              {choice_key("function", s.function, "the Lyapunov function and loop"),
               position_V,
               choice_key("condition", s.condition, "decrease: dV < 0; rate: dV + gamma V^alpha < 0"),
               gamma,
               alpha,
               number_key("v_min", s.v_min, at_least(0), "",
                          "excluded set: boxes with V <= v_min everywhere are not judged (0: none)"),
               psi,
               morse,
               pform,
               choice_key("enclosure", s.enclosure, "natural interval extension, or its intersection with the "
                                                    "mean-value form (centred; also aims the bisection)"),
               depth,
               integer_key("max_boxes", s.max_boxes, 1, "", "box evaluations at most"),
               number_key("max_seconds", s.max_seconds, positive(), "s", "wall-time limit (the only input that "
                                                                         "makes a result depend on timing)"),
               integer_key("refine_refuted", s.refine_refuted, 0, "",
                           "refuted boxes shallower than this depth are bisected further"),
               integer_key("samples", s.samples, 0, "", "seeded points in certified boxes re-evaluated in double"),
               seed_key("seed", s.seed, "seed of those points"),
               integer_key("counterexample_files", s.counterexample_files, 0, "",
                           "problem files written (with --out) for the largest counterexamples")},
              {}};
  Section region{"certify.region", "the region: [lower, upper] per coordinate", {}, {}};
  Section fixed{"certify.fixed", "the values of the coordinates not in the region", {}, {}};
  const auto& an = attitude_coordinates();
  for (size_t i = 0; i < an.size(); ++i) {
    region.keys.push_back(region_key(an[i], s.attitude_region[i], attitude_doc(i), is(Function::attitude)));
    fixed.keys.push_back(fixed_key(an[i], s.attitude_fixed[i], attitude_doc(i), is(Function::attitude)));
  }
  const auto& pn = position_coordinates();
  for (size_t i = 0; i < pn.size(); ++i) {
    region.keys.push_back(region_key(pn[i], s.position_region[i], position_doc(i), is(Function::position)));
    fixed.keys.push_back(fixed_key(pn[i], s.position_fixed[i], position_doc(i), is(Function::position)));
  }
  fixed.finish = [&s]() -> std::optional<KeyError> {
    const bool att = s.function == Function::attitude;
    const auto& names = coordinates_of(s.function);
    for (size_t i = 0; i < names.size(); ++i) {
      const bool r = att ? s.attitude_region[i].has_value() : s.position_region[i].has_value();
      const bool f = att ? s.attitude_fixed[i].has_value() : s.position_fixed[i].has_value();
      if (r && f) return KeyError{names[i], "is given both in [certify.region] and here"};
    }
    bool any = false;
    for (const ResolvedCoordinate& c : resolve_coordinates(s)) any = any || c.in_region;
    if (!any) return KeyError{names[0], "every coordinate is fixed: the region needs at least one"};
    return std::nullopt;
  };
  sec.children = {region, fixed};
  sec.finish = [&s]() -> std::optional<KeyError> {
    if (s.max_depth > 120) return KeyError{"max_depth", "must be an integer in [0, 120] (got " + std::to_string(s.max_depth) + ")"};
    return std::nullopt;
  };
  return sec;
}

std::optional<CertifySpec> read_certify(const ProblemDocument& doc) {
  if (!doc.has("certify")) return std::nullopt;
  CertifySpec spec;
  Section s = certify_section(spec);
  doc.read(s);
  return spec;
}

}  // namespace certify
}  // namespace ftstune
