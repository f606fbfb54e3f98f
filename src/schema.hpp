#pragma once
// One description of each problem-file section: its keys, their types, units, rules,
// defaults and help text, each key bound to the field it fills. From these descriptions
// come the loader (ProblemDocument::read), the TOML writer (section_toml), the JSON
// writer (cli/output.cpp) and the README's key table (key_table_markdown); --set edits
// the document before it is read, so it passes the same rules.
//
// A Section is built by a function that binds it to an object, e.g.
//   Section plant_section(Plant& p) {
//     return {"plant", "the rigid body the laws are designed for",
//             {number_key("m", p.m, positive(), "kg", "mass"), ...}};
//   }
// and is used at once (it holds references into that object).

#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "src/names.hpp"
#include "src/problem.hpp"
#include "src/so3.hpp"

namespace ftstune {

enum class ValueType {
  number,     // finite double
  integer,    // integer with a lower bound
  seed,       // non-negative integer (64-bit)
  boolean,
  choice,     // one of a list of names
  text,       // a free string
  vec3,       // [x, y, z]
  mat3,       // a scalar (times I), a diagonal [a, b, c], or three rows
  diag3,      // read like mat3, must be diagonal; written as [a, b, c]
  pair,       // [a, b]
  grid_list,  // [[dt, tf], ...]
  number_list,  // [a, b, ...], finite
  vec3_list,    // [[x, y, z], ...], finite
};

/// A key's value, independent of TOML and JSON.
using KeyValue = std::variant<std::monostate, double, std::int64_t, std::uint64_t, bool, std::string, Vec3d, Mat3d,
                              std::array<double, 2>, std::vector<TimeGrid>, std::vector<double>, std::vector<Vec3d>>;

/// A rule broken by a key of a section: the key's name and the message.
struct KeyError {
  std::string key, message;
};

/// One key of a section, bound to the field it fills.
struct Key {
  std::string name;
  ValueType type = ValueType::number;
  std::string unit, rule, help;
  std::string default_text;           // empty: the default object's value, formatted
  std::vector<std::string> choices;   // ValueType::choice
  std::string shape;                  // ValueType::pair: how the list must look, e.g. "[r_x, r_y]"
  std::int64_t min_integer = 0;       // ValueType::integer
  bool required = false;
  std::function<bool()> applies;                      // empty: always part of the section
  std::string applies_when;                           // for the error when given where it does not apply,
                                                      // e.g. "with condition = \"rate\""
  std::function<KeyValue()> get;                      // the current value
  std::function<std::string(const KeyValue&)> set;    // validates and stores: "" or the rule broken
  std::function<void()> absent;                       // when the file does not give it (empty: keep)
  std::function<bool()> present;                      // optional keys: written only when true
};

/// A table of keys ([name]), its sub-tables, or an array of tables ([[name]], or an inline
/// list `name = [{...}, ...]` inside its parent when `inline_array`).
struct Section {
  Section() = default;
  Section(std::string name_, std::string title_, std::vector<Key> keys_ = {}, std::vector<Section> children_ = {})
      : name(std::move(name_)), title(std::move(title_)), keys(std::move(keys_)), children(std::move(children_)) {}

  std::string name;   // dotted path from the document root, e.g. "tune.cost"
  std::string title;  // one line for the docs
  std::vector<Key> keys;
  std::vector<Section> children;
  std::function<std::optional<KeyError>()> finish;  // rules across keys, checked after reading
  bool array = false, inline_array = false;
  std::function<size_t()> count;
  std::function<void(size_t)> resize;
  std::function<Section(size_t)> element;  // element i, bound; its name is "<name>[i]"
};

// ---- rules of numbers -------------------------------------------------------------------

/// A rule on a number: its text (as the docs and error messages print it) and its test.
struct NumberRule {
  std::string text;
  std::function<bool(double)> ok;
};
NumberRule positive();                                               // > 0
NumberRule at_least(double lo);                                      // >= lo
NumberRule greater_than(double lo);                                  // > lo
NumberRule open_interval(double lo, double hi, const std::string& var);       // lo < var < hi
NumberRule left_open_interval(double lo, double hi, const std::string& var);  // lo < var <= hi
NumberRule any_number();                                             // finite

/// "must be > 0 (got -1)" / "must satisfy 1 < p < 2 (got 2.5)".
std::string rule_message(const std::string& rule, double got);
/// A number for a message: short (10 significant digits), never a 300-digit DBL_MAX.
std::string short_number(double x);
/// Text echoed in a message, cut to `max` characters (a 2 MB key is not printed whole).
std::string shorten(const std::string& s, size_t max = 60);

// ---- keys -------------------------------------------------------------------------------

Key number_key(const std::string& name, double& ref, NumberRule rule, const std::string& unit,
               const std::string& help);
Key integer_key(const std::string& name, long& ref, std::int64_t min, const std::string& unit, const std::string& help);
Key seed_key(const std::string& name, std::uint64_t& ref, const std::string& help);
Key vec3_key(const std::string& name, Vec3d& ref, const std::string& unit, const std::string& rule,
             const std::string& help, std::function<std::string(const Vec3d&)> check = {});
Key mat3_key(const std::string& name, Mat3d& ref, const std::string& unit, const std::string& rule,
             const std::string& help, std::function<std::string(const Mat3d&)> check);
Key diag3_key(const std::string& name, Vec3d& ref, const std::string& rule, const std::string& help,
              std::function<std::string(const Vec3d&)> check);
Key text_key(const std::string& name, std::string& ref, const std::string& rule, const std::string& help,
             std::function<std::string(const std::string&)> check = {});
/// Optional keys: absent in the file means "not set" (nullopt, the default described by
/// `default_text`); written only when set.
Key optional_number_key(const std::string& name, std::optional<double>& ref, NumberRule rule, const std::string& unit,
                        const std::string& default_text, const std::string& help);
Key optional_vec3_key(const std::string& name, std::optional<Vec3d>& ref, const std::string& unit,
                      const std::string& rule, const std::string& default_text, const std::string& help,
                      std::function<std::string(const Vec3d&)> check = {});
/// A key of the given type whose get/set the caller writes (compound or optional values).
Key custom_key(const std::string& name, ValueType type, const std::string& unit, const std::string& rule,
               const std::string& help);
/// An attitude in the four forms engineers write it, one key each: `name` (a rotation matrix,
/// |RᵀR − I| <= 1e-6 and det > 0, projected onto SO(3)), `name_euler_deg` ([roll, pitch, yaw] in
/// degrees, ZYX: R = Rz(yaw) Ry(pitch) Rx(roll)), `name_quaternion` ([w, x, y, z], unit within
/// 1e-6) and `name_rotvec` (rotation vector, rad). Each stores the matrix through `store`; the
/// matrix form is the one written back (`get`, `present`). `forms` counts the forms given:
/// pass it to check_one_rotation in the section's finish.
std::vector<Key> rotation_keys(const std::string& name, std::function<void(const Mat3d&)> store,
                               std::function<KeyValue()> get, std::function<bool()> present, const std::string& help,
                               const std::string& default_text, std::shared_ptr<std::vector<std::string>> forms);
/// More than one form of the same attitude given: the error (key, message), or nullopt.
std::optional<KeyError> check_one_rotation(const std::vector<std::string>& forms);

/// A choice between two names stored as a bool (true = `on`).
Key flag_choice_key(const std::string& name, bool& ref, const std::string& off, const std::string& on,
                    const std::string& help);

template <class E>
Key choice_key(const std::string& name, E& ref, const std::string& help) {
  Key k;
  k.name = name;
  k.type = ValueType::choice;
  k.choices = enum_choices<E>();
  for (const auto& c : k.choices) k.rule += (k.rule.empty() ? "" : ", ") + ("\"" + c + "\"");
  k.help = help;
  k.get = [&ref] { return KeyValue(std::string(to_string(ref))); };
  k.set = [&ref](const KeyValue& v) {
    from_string(std::get<std::string>(v), ref);  // the reader checked it is one of the choices
    return std::string();
  };
  return k;
}

/// Rules shared by several sections.
std::string check_spd(const Mat3d& M);                  // symmetric positive definite
std::string check_morse_K(const Vec3d& k);              // k1 > k2 > k3 >= 1 (Lemma 5.2)
/// dt > 0, tf >= dt, a whole number of steps, at most max_steps of them: the key at fault
/// ("dt" or "tf") and the rule, or nullopt.
std::optional<KeyError> check_time_grid(double dt, double tf, long max_steps);
double smallest_eigenvalue(const Mat3d& M);

// ---- writers and docs ---------------------------------------------------------------------

/// The section as TOML text: "\n[name]\nkey = value\n..." then its children.
std::string section_toml(const Section& s);
/// One TOML value as written in a file (17 significant digits: reads back bit for bit).
std::string toml_value(const KeyValue& v, ValueType type);
/// A value as the docs print it (readable: 4 I, diag(a, b, c), ...).
std::string doc_value(const KeyValue& v, ValueType type);
/// The README's key table of these sections: | key | unit | rule | default | meaning |.
std::string key_table_markdown(const std::vector<Section>& sections);

// ---- the document -----------------------------------------------------------------------

/// A parsed problem file with its --set overrides applied; sections are read from it
/// through their descriptions. Errors are ProblemError naming the file, the key and the rule.
class ProblemDocument {
 public:
  /// Problem files are small text files; a larger one is refused before it is read whole.
  static constexpr size_t kMaxProblemFileBytes = 1 << 20;

  /// Parses TOML text (`name` appears in error messages), then applies "section.key=value"
  /// overrides (the value parsed as TOML, else taken as a bare string).
  static ProblemDocument parse(const std::string& text, const std::string& name,
                               const std::vector<std::string>& overrides = {});
  static ProblemDocument load(const std::string& path, const std::vector<std::string>& overrides = {});

  const std::string& name() const;
  /// A table at this dotted path exists.
  bool has(const std::string& path) const;
  /// Reads one section into the object it is bound to; unknown keys are errors.
  void read(Section& s) const;
  /// Every top-level table is one of `known` (else an "unknown section" error).
  void require_known_sections(const std::vector<std::string>& known) const;

  struct Impl;

 private:
  std::shared_ptr<const Impl> impl_;
};

}  // namespace ftstune
