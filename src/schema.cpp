// The schema machinery: rules, keys, the TOML writer and the docs (the reader is
// problem_document.cpp).
#include "src/schema.hpp"

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <sstream>

namespace ftstune {

// ---- rules --------------------------------------------------------------------------------

std::string short_number(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.10g", x);
  return b;
}

namespace {
// A TOML number that reads back to the same double: 17 significant digits, and -0 as the
// float "-0.0" (TOML reads "-0" as the integer 0, which loses the sign).
std::string g17(double x) {
  if (x == 0 && std::signbit(x)) return "-0.0";
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
}  // namespace

std::string rule_message(const std::string& rule, double got) {
  const bool comparison = !rule.empty() && (rule[0] == '>' || rule[0] == '<' || rule[0] == '=');
  return std::string(comparison ? "must be " : "must satisfy ") + rule + " (got " + short_number(got) + ")";
}

NumberRule positive() { return {"> 0", [](double x) { return x > 0; }}; }
NumberRule at_least(double lo) {
  return {">= " + short_number(lo), [lo](double x) { return x >= lo; }};
}
NumberRule greater_than(double lo) {
  return {"> " + short_number(lo), [lo](double x) { return x > lo; }};
}
NumberRule open_interval(double lo, double hi, const std::string& var) {
  return {short_number(lo) + " < " + var + " < " + short_number(hi), [lo, hi](double x) { return x > lo && x < hi; }};
}
NumberRule left_open_interval(double lo, double hi, const std::string& var) {
  return {short_number(lo) + " < " + var + " <= " + short_number(hi),
          [lo, hi](double x) { return x > lo && x <= hi; }};
}
NumberRule any_number() { return {"finite", [](double) { return true; }}; }

double smallest_eigenvalue(const Mat3d& M) {
  // scaled so that entries near DBL_MAX do not overflow inside the solver
  const double scale = M.cwiseAbs().maxCoeff();
  if (!(scale > 0) || !std::isfinite(scale)) return scale > 0 ? NAN : 0.0;
  const Mat3d S = M / scale;
  return scale * Eigen::SelfAdjointEigenSolver<Mat3d>(0.5 * (S + S.transpose()), Eigen::EigenvaluesOnly).eigenvalues()(0);
}

std::string check_spd(const Mat3d& M) {
  const double scale = M.cwiseAbs().maxCoeff();
  if (!((M - M.transpose()).cwiseAbs().maxCoeff() <= 1e-12 * std::max(1.0, scale))) return "must be symmetric";
  const double e = smallest_eigenvalue(M);
  if (!(e > 0)) return "must be positive definite (smallest eigenvalue " + short_number(e) + ")";
  return "";
}

std::string check_morse_K(const Vec3d& k) {
  if (!(k(0) > k(1) && k(1) > k(2) && k(2) >= 1.0))
    return "must be diag(k1, k2, k3) with k1 > k2 > k3 >= 1 (got " + short_number(k(0)) + ", " + short_number(k(1)) +
           ", " + short_number(k(2)) + ")";
  return "";
}

std::optional<KeyError> check_time_grid(double dt, double tf, long max_steps) {
  if (!(dt > 0)) return KeyError{"dt", "must be > 0 (got " + short_number(dt) + ")"};
  if (!(tf >= dt)) return KeyError{"tf", "tf must be >= dt (got " + short_number(tf) + ")"};
  const double n = tf / dt;
  if (!(n <= static_cast<double>(max_steps) * (1 + 1e-9)))
    return KeyError{"tf", "tf/dt = " + short_number(n) + " steps exceeds scenario.max_steps = " +
                              std::to_string(max_steps) + " (each step of a run holds ~0.8 kB)"};
  if (std::fabs(n - std::round(n)) > 1e-6 * std::max(1.0, n))
    return KeyError{"tf", "tf must be a whole number of steps dt (tf/dt = " + short_number(n) + ")"};
  return std::nullopt;
}

std::string shorten(const std::string& s, size_t max) {
  if (s.size() <= max) return s;
  return s.substr(0, max) + "... (" + std::to_string(s.size()) + " characters)";
}

// ---- keys ---------------------------------------------------------------------------------

Key number_key(const std::string& name, double& ref, NumberRule rule, const std::string& unit,
               const std::string& help) {
  Key k;
  k.name = name;
  k.type = ValueType::number;
  k.unit = unit;
  k.rule = rule.text;
  k.help = help;
  k.get = [&ref] { return KeyValue(ref); };
  k.set = [&ref, rule](const KeyValue& v) {
    const double x = std::get<double>(v);
    if (!rule.ok(x)) return rule_message(rule.text, x);
    ref = x;
    return std::string();
  };
  return k;
}

Key integer_key(const std::string& name, long& ref, std::int64_t min, const std::string& unit,
                const std::string& help) {
  Key k;
  k.name = name;
  k.type = ValueType::integer;
  k.unit = unit;
  k.rule = "integer >= " + std::to_string(min);
  k.min_integer = min;
  k.help = help;
  k.get = [&ref] { return KeyValue(static_cast<std::int64_t>(ref)); };
  k.set = [&ref](const KeyValue& v) {
    ref = static_cast<long>(std::get<std::int64_t>(v));
    return std::string();
  };
  return k;
}

Key seed_key(const std::string& name, std::uint64_t& ref, const std::string& help) {
  Key k;
  k.name = name;
  k.type = ValueType::seed;
  k.rule = "integer >= 0";
  k.help = help;
  k.get = [&ref] { return KeyValue(ref); };
  k.set = [&ref](const KeyValue& v) {
    ref = std::get<std::uint64_t>(v);
    return std::string();
  };
  return k;
}

Key custom_key(const std::string& name, ValueType type, const std::string& unit, const std::string& rule,
               const std::string& help) {
  Key k;
  k.name = name;
  k.type = type;
  k.unit = unit;
  k.rule = rule;
  k.help = help;
  return k;
}

namespace {
/// A key whose value is stored as is, after an optional check (returns "" or the rule broken).
template <class V>
Key checked_key(const std::string& name, ValueType type, V& ref, const std::string& unit, const std::string& rule,
                const std::string& help, std::function<std::string(const V&)> check) {
  Key k = custom_key(name, type, unit, rule, help);
  k.get = [&ref] { return KeyValue(ref); };
  k.set = [&ref, check](const KeyValue& v) {
    const V& x = std::get<V>(v);
    if (check)
      if (std::string e = check(x); !e.empty()) return e;
    ref = x;
    return std::string();
  };
  return k;
}
}  // namespace

Key vec3_key(const std::string& name, Vec3d& ref, const std::string& unit, const std::string& rule,
             const std::string& help, std::function<std::string(const Vec3d&)> check) {
  return checked_key(name, ValueType::vec3, ref, unit, rule, help, std::move(check));
}

Key mat3_key(const std::string& name, Mat3d& ref, const std::string& unit, const std::string& rule,
             const std::string& help, std::function<std::string(const Mat3d&)> check) {
  return checked_key(name, ValueType::mat3, ref, unit, rule, help, std::move(check));
}

Key diag3_key(const std::string& name, Vec3d& ref, const std::string& rule, const std::string& help,
              std::function<std::string(const Vec3d&)> check) {
  return checked_key(name, ValueType::diag3, ref, "", rule, help, std::move(check));
}

Key text_key(const std::string& name, std::string& ref, const std::string& rule, const std::string& help,
             std::function<std::string(const std::string&)> check) {
  return checked_key(name, ValueType::text, ref, "", rule, help, std::move(check));
}


Key optional_number_key(const std::string& name, std::optional<double>& ref, NumberRule rule, const std::string& unit,
                        const std::string& default_text, const std::string& help) {
  Key k = custom_key(name, ValueType::number, unit, rule.text, help);
  k.default_text = default_text;
  k.get = [&ref] { return KeyValue(ref.value_or(0.0)); };
  k.set = [&ref, rule](const KeyValue& v) {
    const double x = std::get<double>(v);
    if (!rule.ok(x)) return rule_message(rule.text, x);
    ref = x;
    return std::string();
  };
  k.present = [&ref] { return ref.has_value(); };
  return k;
}

Key optional_vec3_key(const std::string& name, std::optional<Vec3d>& ref, const std::string& unit,
                      const std::string& rule, const std::string& default_text, const std::string& help,
                      std::function<std::string(const Vec3d&)> check) {
  Key k = custom_key(name, ValueType::vec3, unit, rule, help);
  k.default_text = default_text;
  k.get = [&ref] { return KeyValue(ref.value_or(Vec3d::Zero())); };
  k.set = [&ref, check](const KeyValue& v) {
    const Vec3d& x = std::get<Vec3d>(v);
    if (check)
      if (std::string e = check(x); !e.empty()) return e;
    ref = x;
    return std::string();
  };
  k.present = [&ref] { return ref.has_value(); };
  return k;
}

std::vector<Key> rotation_keys(const std::string& name, std::function<void(const Mat3d&)> store,
                               std::function<KeyValue()> get, std::function<bool()> present, const std::string& help,
                               const std::string& default_text, std::shared_ptr<std::vector<std::string>> forms) {
  auto given = [forms](const std::string& key) { forms->push_back(key); };
  Key matrix = custom_key(name, ValueType::mat3, "", "rotation matrix (|R^T R - I| <= 1e-6, det > 0; projected onto SO(3))",
                          help + " (or one of " + name + "_euler_deg, _quaternion, _rotvec)");
  matrix.default_text = default_text;
  matrix.get = get;
  matrix.present = present;
  matrix.set = [store, given, name](const KeyValue& v) {
    given(name);
    Mat3d M = std::get<Mat3d>(v);
    const double orth = orthogonality_error(M);
    if (!(orth <= 1e-6) || M.determinant() <= 0)
      return "must be a rotation matrix (|R0^T R0 - I| = " + short_number(orth) + ", det " +
             short_number(M.determinant()) + ")";
    // Project to SO(3) (polar factor) so the rollout starts on the group; a matrix already
    // orthogonal to rounding is kept as written, so a written problem replays bit for bit.
    if (orth > 1e-14) {
      Eigen::JacobiSVD<Mat3d> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
      M = svd.matrixU() * svd.matrixV().transpose();
    }
    store(M);
    return std::string();
  };
  // the other forms: each converts its value to the matrix (or says the rule broken), is
  // stored as R0 and never written back itself (the matrix is)
  using ToMatrix = std::function<std::string(const KeyValue&, Mat3d&)>;
  auto form = [&](const std::string& suffix, ValueType type, const std::string& unit, const std::string& rule,
                  const std::string& what, KeyValue placeholder, ToMatrix to_matrix) {
    Key k = custom_key(name + suffix, type, unit, rule, help + what);
    k.default_text = "none";
    k.present = [] { return false; };
    k.get = [placeholder] { return placeholder; };
    k.set = [store, given, key = name + suffix, to_matrix](const KeyValue& v) {
      given(key);
      Mat3d R;
      if (std::string e = to_matrix(v, R); !e.empty()) return e;
      store(R);
      return std::string();
    };
    return k;
  };
  Key euler = form("_euler_deg", ValueType::vec3, "deg", "3 numbers within +-1e6",
                   " as [roll, pitch, yaw], ZYX: R = Rz(yaw) Ry(pitch) Rx(roll)", KeyValue(Vec3d(Vec3d::Zero())),
                   [](const KeyValue& v, Mat3d& R) {
                     if (!(std::get<Vec3d>(v).cwiseAbs().maxCoeff() <= 1e6))
                       return std::string("each angle must be within +-1e6 degrees (an angle beyond it has no digits left)");
                     const Vec3d a = std::get<Vec3d>(v) * (M_PI / 180.0);
                     R = Eigen::AngleAxisd(a(2), Vec3d::UnitZ()) * Eigen::AngleAxisd(a(1), Vec3d::UnitY()) *
                         Eigen::AngleAxisd(a(0), Vec3d::UnitX());
                     return std::string();
                   });
  Key quaternion = form("_quaternion", ValueType::number_list, "", "[w, x, y, z], unit within 1e-6",
                        " as a unit quaternion (w first)", KeyValue(std::vector<double>{1, 0, 0, 0}),
                        [](const KeyValue& v, Mat3d& R) {
                          const auto& q = std::get<std::vector<double>>(v);
                          if (q.size() != 4)
                            return "must be a list [w, x, y, z] of 4 numbers (got " + std::to_string(q.size()) + ")";
                          const Eigen::Quaterniond Q(q[0], q[1], q[2], q[3]);
                          if (!(std::abs(Q.norm() - 1.0) <= 1e-6))
                            return "must be a unit quaternion within 1e-6 (|q| = " + short_number(Q.norm()) + ")";
                          R = Q.normalized().toRotationMatrix();
                          return std::string();
                        });
  Key rotvec = form("_rotvec", ValueType::vec3, "rad", "3 numbers, |r| <= 1e6", " as a rotation vector: R = exp(r^)",
                    KeyValue(Vec3d(Vec3d::Zero())), [](const KeyValue& v, Mat3d& R) {
                      if (!(std::get<Vec3d>(v).norm() <= 1e6))
                        return std::string("|r| must be <= 1e6 rad (a rotation beyond it has no digits left)");
                      R = so3_exp(std::get<Vec3d>(v));
                      if (!R.allFinite() || !(orthogonality_error(R) <= 1e-9))
                        return std::string("does not give a rotation in double");
                      return std::string();
                    });
  return {matrix, euler, quaternion, rotvec};
}

std::optional<KeyError> check_one_rotation(const std::vector<std::string>& forms) {
  if (forms.size() <= 1) return std::nullopt;
  return KeyError{forms[1], "gives the attitude " + forms[0] + " already gives: write one form"};
}

Key flag_choice_key(const std::string& name, bool& ref, const std::string& off, const std::string& on,
                    const std::string& help) {
  Key k = custom_key(name, ValueType::choice, "", "\"" + off + "\", \"" + on + "\"", help);
  k.choices = {off, on};
  k.get = [&ref, off, on] { return KeyValue(ref ? on : off); };
  k.set = [&ref, on](const KeyValue& v) {
    ref = std::get<std::string>(v) == on;
    return std::string();
  };
  return k;
}

// ---- writers ------------------------------------------------------------------------------

namespace {
/// A TOML basic string: "..." with \\, \" and control characters escaped.
std::string quoted(const std::string& s) {
  std::string out = "\"";
  for (const char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (c == '"' || c == '\\') {
      out += '\\';
      out += ch;
    } else if (c < 0x20 || c == 0x7f) {
      char b[8];
      std::snprintf(b, sizeof b, "\\u%04x", c);
      out += b;
    } else {
      out += ch;
    }
  }
  return out + "\"";
}
std::string vec_text(const Vec3d& v, std::string (*num)(double)) {
  return "[" + num(v(0)) + ", " + num(v(1)) + ", " + num(v(2)) + "]";
}
bool applies(const Key& k) { return !k.applies || k.applies(); }
bool written(const Key& k) { return applies(k) && (!k.present || k.present()); }
}  // namespace

std::string toml_value(const KeyValue& v, ValueType type) {
  switch (type) {
    case ValueType::number: return g17(std::get<double>(v));
    case ValueType::integer: return std::to_string(std::get<std::int64_t>(v));
    case ValueType::seed: return std::to_string(std::get<std::uint64_t>(v));
    case ValueType::boolean: return std::get<bool>(v) ? "true" : "false";
    case ValueType::choice:
    case ValueType::text: return quoted(std::get<std::string>(v));
    case ValueType::vec3:
    case ValueType::diag3: return vec_text(std::get<Vec3d>(v), g17);
    case ValueType::mat3: {
      const Mat3d& M = std::get<Mat3d>(v);
      std::string s = "[";
      for (int i = 0; i < 3; ++i) s += (i ? ", " : "") + vec_text(M.row(i).transpose(), g17);
      return s + "]";
    }
    case ValueType::pair: {
      const auto& p = std::get<std::array<double, 2>>(v);
      return "[" + g17(p[0]) + ", " + g17(p[1]) + "]";
    }
    case ValueType::grid_list: {
      const auto& g = std::get<std::vector<TimeGrid>>(v);
      std::string s = "[";
      for (size_t i = 0; i < g.size(); ++i) s += (i ? ", " : "") + ("[" + g17(g[i].dt) + ", " + g17(g[i].tf) + "]");
      return s + "]";
    }
    case ValueType::number_list: {
      const auto& x = std::get<std::vector<double>>(v);
      std::string s = "[";
      for (size_t i = 0; i < x.size(); ++i) s += (i ? ", " : "") + g17(x[i]);
      return s + "]";
    }
    case ValueType::vec3_list: {
      const auto& x = std::get<std::vector<Vec3d>>(v);
      std::string s = "[";
      for (size_t i = 0; i < x.size(); ++i) s += (i ? ", " : "") + vec_text(x[i], g17);
      return s + "]";
    }
  }
  return "";
}

namespace {
void write_keys(const Section& s, std::ostringstream& os) {
  for (const Key& k : s.keys)
    if (written(k)) os << k.name << " = " << toml_value(k.get(), k.type) << "\n";
}
void write_section(const Section& s, std::ostringstream& os);
void write_children(const Section& s, std::ostringstream& os) {
  for (const Section& c : s.children) {
    if (!c.inline_array) continue;  // inline lists belong to the parent's table, before sub-tables
    const std::string key = c.name.substr(c.name.rfind('.') + 1);
    os << key << " = [\n";
    for (size_t i = 0; i < c.count(); ++i) {
      const Section e = c.element(i);
      os << "  {";
      bool first = true;
      for (const Key& k : e.keys)
        if (written(k)) {
          os << (first ? " " : ", ") << k.name << " = " << toml_value(k.get(), k.type);
          first = false;
        }
      os << " },\n";
    }
    os << "]\n";
  }
  for (const Section& c : s.children)
    if (!c.inline_array) write_section(c, os);
}
void write_section(const Section& s, std::ostringstream& os) {
  if (s.array) {
    for (size_t i = 0; i < s.count(); ++i) {
      const Section e = s.element(i);
      os << "\n[[" << s.name << "]]\n";
      write_keys(e, os);
      // an element's sub-tables as dotted keys (vehicle.m = 4.4): a [header] would start a new table
      for (const Section& c : e.children)
        for (const Key& k : c.keys)
          if (written(k))
            os << c.name.substr(c.name.rfind('.') + 1) << "." << k.name << " = " << toml_value(k.get(), k.type) << "\n";
    }
    return;
  }
  if (!s.keys.empty()) os << "\n[" << s.name << "]\n";  // a pure container ([disturbance]) has no header
  write_keys(s, os);
  write_children(s, os);
}
}  // namespace

std::string section_toml(const Section& s) {
  std::ostringstream os;
  write_section(s, os);
  return os.str();
}

std::string doc_value(const KeyValue& v, ValueType type) {
  switch (type) {
    case ValueType::number: return short_number(std::get<double>(v));
    case ValueType::vec3:
    case ValueType::diag3: {
      const Vec3d& x = std::get<Vec3d>(v);
      if (type == ValueType::vec3 && x.isZero(0)) return "0";
      return (type == ValueType::diag3 ? "diag(" : "[") + short_number(x(0)) + ", " + short_number(x(1)) + ", " +
             short_number(x(2)) + (type == ValueType::diag3 ? ")" : "]");
    }
    case ValueType::mat3: {
      const Mat3d& M = std::get<Mat3d>(v);
      if (M.isApprox(M(0, 0) * Mat3d::Identity(), 0)) return M(0, 0) == 1 ? "I" : short_number(M(0, 0)) + " I";
      if (M.isDiagonal(0))
        return "diag(" + short_number(M(0, 0)) + ", " + short_number(M(1, 1)) + ", " + short_number(M(2, 2)) + ")";
      return toml_value(v, type);
    }
    case ValueType::pair: {
      const auto& p = std::get<std::array<double, 2>>(v);
      return "[" + short_number(p[0]) + ", " + short_number(p[1]) + "]";
    }
    case ValueType::grid_list: {
      const auto& g = std::get<std::vector<TimeGrid>>(v);
      std::string s = "[";
      for (size_t i = 0; i < g.size(); ++i)
        s += (i ? ", " : "") + ("[" + short_number(g[i].dt) + ", " + short_number(g[i].tf) + "]");
      return s + "]";
    }
    default: return toml_value(v, type);
  }
}

namespace {
std::string cell(const std::string& x) {
  std::string out;
  for (char c : x) out += c == '|' ? std::string("\\|") : std::string(1, c);
  return out;
}
/// A section's name in the docs: array elements' indices dropped (tune.scenario[0].vehicle → tune.scenario.vehicle).
std::string doc_name(const std::string& name) {
  std::string out;
  bool skip = false;
  for (char c : name) {
    if (c == '[') skip = true;
    if (!skip) out += c;
    if (c == ']') skip = false;
  }
  return out;
}
void doc_row(const std::string& section, const Key& k, std::ostringstream& os) {
  const std::string def = k.required ? "required" : !k.default_text.empty() ? k.default_text : doc_value(k.get(), k.type);
  os << "| `" << doc_name(section) << "." << k.name << "` | " << cell(k.unit) << " | " << cell(k.rule) << " | "
     << cell(def) << " | " << cell(k.help) << " |\n";
}
void doc_rows(const Section& s, std::ostringstream& os) {
  if (s.array) {
    if (s.count() == 0) s.resize(1);
    const Section e = s.element(0);
    for (const Key& k : e.keys) doc_row(s.name, k, os);
    for (const Section& c : e.children) doc_rows(c, os);
    return;
  }
  for (const Key& k : s.keys) doc_row(s.name, k, os);
  for (const Section& c : s.children) doc_rows(c, os);
}
}  // namespace

std::string key_table_markdown(const std::vector<Section>& sections) {
  std::ostringstream os;
  os << "| key | unit | rule | default | meaning |\n|---|---|---|---|---|\n";
  for (const Section& s : sections) doc_rows(s, os);
  return os.str();
}

}  // namespace ftstune
