#include "cli/certificate_file.hpp"

#include <cmath>
#include <initializer_list>
#include <limits>
#include <set>
#include <sstream>

#include "src/atomic_file.hpp"
#include "src/errors.hpp"
#include "src/schema.hpp"  // shorten

namespace ftstune {

using nlohmann::json;

namespace {

constexpr int kMaxJsonNesting = 64;  // a certificate needs 4 levels

/// An integer JSON value in [lo, hi] (an unsigned one beyond long's range is not).
bool integer_in(const json& v, long lo, long hi, long& out) {
  if (!v.is_number_integer()) return false;
  if (v.is_number_unsigned() && v.get<unsigned long long>() > static_cast<unsigned long long>(hi)) return false;
  out = v.get<long>();
  return out >= lo && out <= hi;
}

/// The deepest nesting of arrays and objects in JSON text (strings skipped), stopping at
/// `limit` + 1.
int json_nesting(const std::string& text, int limit) {
  int depth = 0, deepest = 0;
  bool in_string = false;
  for (size_t i = 0; i < text.size(); ++i) {
    const char c = text[i];
    if (in_string) {
      if (c == '\\') ++i;
      else if (c == '"') in_string = false;
      continue;
    }
    if (c == '"') in_string = true;
    else if (c == '[' || c == '{') {
      deepest = std::max(deepest, ++depth);
      if (deepest > limit) return deepest;
    } else if (c == ']' || c == '}') {
      --depth;
    }
  }
  return deepest;
}

/// Reads the fields of one JSON object, naming each by its path ("boxes[3].lower") in errors.
class Fields {
 public:
  Fields(const json& j, std::string at, const std::string& file) : j_(j), at_(std::move(at)), file_(file) {
    if (!j_.is_object()) fail("", "must be an object");
  }
  [[noreturn]] void fail(const std::string& key, const std::string& rule) const {
    const std::string name = at_.empty() ? key : key.empty() ? at_ : at_ + "." + key;
    throw ProblemError(file_ + ": " + name + ": " + rule + " (not a certificate written by ftstune certify)");
  }
  const json& get(const std::string& key) const {
    const auto it = j_.find(key);
    if (it == j_.end()) fail(key, "missing");
    return *it;
  }
  Fields object(const std::string& key) const { return Fields(get(key), name(key), file_); }
  double number(const std::string& key) const {
    const json& v = get(key);
    if (!v.is_number()) fail(key, "must be a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(key, "must be finite");
    return x;
  }
  long integer(const std::string& key, long lo, long hi) const {
    long x = 0;
    if (!integer_in(get(key), lo, hi, x))
      fail(key, "must be an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
    return x;
  }
  bool boolean(const std::string& key) const {
    const json& v = get(key);
    if (!v.is_boolean()) fail(key, "must be true or false");
    return v.get<bool>();
  }
  std::string text(const std::string& key) const {
    const json& v = get(key);
    if (!v.is_string()) fail(key, "must be a string");
    return v.get<std::string>();
  }
  /// An array of exactly n finite numbers.
  std::vector<double> numbers(const std::string& key, size_t n) const {
    const json& v = get(key);
    if (!v.is_array() || v.size() != n) fail(key, "must be an array of " + std::to_string(n) + " numbers");
    std::vector<double> out;
    for (const json& x : v) {
      if (!x.is_number() || !std::isfinite(x.get<double>())) fail(key, "must hold finite numbers");
      out.push_back(x.get<double>());
    }
    return out;
  }
  const json& array(const std::string& key) const {
    const json& v = get(key);
    if (!v.is_array()) fail(key, "must be an array");
    return v;
  }
  /// Refuses any field but these.
  void only(std::initializer_list<const char*> keys) const {
    for (auto it = j_.begin(); it != j_.end(); ++it) {
      bool known = false;
      for (const char* k : keys) known = known || it.key() == k;
      if (!known) fail(shorten(it.key()), "not a field here");
    }
  }
  std::string name(const std::string& key) const { return at_.empty() ? key : at_ + "." + key; }
  const std::string& file() const { return file_; }

 private:
  const json& j_;
  std::string at_;
  const std::string& file_;
};

certify::Verdict verdict_of(const Fields& f, const std::string& key) {
  const std::string s = f.text(key);
  // the names of certify::to_string(Verdict), here so that the reader stands alone (the fuzzer links it)
  const std::pair<const char*, certify::Verdict> names[] = {{"certified", certify::Verdict::certified},
                                                            {"refuted", certify::Verdict::refuted},
                                                            {"excluded", certify::Verdict::excluded},
                                                            {"undecided", certify::Verdict::undecided}};
  for (const auto& [name, v] : names)
    if (s == name) return v;
  f.fail(key, "must be certified, refuted, excluded or undecided");
}

const std::set<std::string>& known_fields() {
  static const std::set<std::string> k = {
      "function",  "position_V",      "function_text",   "condition",         "condition_text",  "rate",
      "v_min",     "coordinates",     "region",          "fixed",             "parameters",      "status",
      "message",   "fractions",       "certified_of_judged", "boxes",         "tree",            "counterexamples",
      "boxes_evaluated", "invalid_evaluations", "inconsistent_enclosures", "max_depth_reached", "limits", "samples",
      "seconds",   "boxes_per_second", "threads",        "problem_toml",      "problem",         "versions",
      "warnings"};
  return k;
}

}  // namespace

json load_certificate_json(const std::string& path) {
  std::string text;
  const std::string why = read_file_reason(path, text, kMaxInputFileBytes);
  if (!why.empty()) throw ProblemError(shorten(path) + ": cannot read the certificate (" + why + ")");
  return parse_certificate_text(text, path);
}

json parse_certificate_text(const std::string& text, const std::string& path) {
  if (json_nesting(text, kMaxJsonNesting) > kMaxJsonNesting)
    throw ProblemError(shorten(path) + ": nested more than " + std::to_string(kMaxJsonNesting) +
                       " deep: not a certificate written by ftstune certify");
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {
    throw ProblemError(shorten(path) + ": not JSON (" + shorten(e.what(), 120) + ")");
  }
  if (!j.is_object()) throw ProblemError(shorten(path) + ": not a JSON object: not a certificate written by ftstune certify");
  return j;
}

certify::Certificate read_certificate(const json& j, const std::string& path_in) {
  const std::string path = shorten(path_in);
  const Fields top(j, "", path);
  for (auto it = j.begin(); it != j.end(); ++it)
    if (!known_fields().count(it.key())) top.fail(shorten(it.key()), "not a field of a certificate");
  certify::Certificate c;
  const json& names = top.array("coordinates");
  if (names.empty() || names.size() > 12) top.fail("coordinates", "must name 1 to 12 coordinates");
  for (const json& x : names) {
    if (!x.is_string()) top.fail("coordinates", "must be strings");
    c.coordinates.push_back(x.get<std::string>());
  }
  const size_t n = c.coordinates.size();
  const Fields region = top.object("region");
  c.lower = region.numbers("lower", n);
  c.upper = region.numbers("upper", n);
  region.only({"lower", "upper"});
  c.v_min = top.number("v_min");
  const json& tree = top.array("tree");
  const json& boxes = top.array("boxes");
  if (boxes.empty()) top.fail("boxes", "must hold at least one box");
  if (tree.size() != 2 * boxes.size() - 1) top.fail("tree", "must have 2 x (number of boxes) - 1 entries");
  c.tree.reserve(tree.size());
  for (const json& t : tree) {
    long d = 0;
    if (!integer_in(t, -1, static_cast<long>(n) - 1, d))
      top.fail("tree", "entries must be -1 (a leaf) or a coordinate index below " + std::to_string(n));
    c.tree.push_back(static_cast<int>(d));
  }
  c.boxes.reserve(boxes.size());
  for (size_t i = 0; i < boxes.size(); ++i) {
    const Fields b(boxes[i], "boxes[" + std::to_string(i) + "]", path);
    certify::Certificate::Box x;
    x.lower = b.numbers("lower", n);
    x.upper = b.numbers("upper", n);
    for (size_t k = 0; k < n; ++k)
      if (!(x.lower[k] <= x.upper[k])) b.fail("lower", "must not exceed upper");
    x.verdict = verdict_of(b, "verdict");
    x.depth = b.integer("depth", 0, 4096);
    if (boxes[i].contains("violated_everywhere")) {
      x.violated_everywhere = b.boolean("violated_everywhere");
      if (x.verdict != certify::Verdict::refuted) b.fail("violated_everywhere", "only a refuted box can be violated everywhere");
    }
    b.only({"lower", "upper", "verdict", "depth", "violated_everywhere"});
    c.boxes.push_back(std::move(x));
  }
  const json& ces = top.array("counterexamples");
  for (size_t i = 0; i < ces.size(); ++i) {
    const Fields p(ces[i], "counterexamples[" + std::to_string(i) + "]", path);
    certify::Certificate::Point x;
    x.point = p.numbers("point", n);
    x.dV = p.number("dV");
    x.V = p.number("V");
    const std::vector<double> e = p.numbers("dV_enclosure", 2);
    x.enclosure_lo = e[0];
    x.enclosure_hi = e[1];
    x.leaf = p.integer("leaf", 0, static_cast<long>(boxes.size()) - 1);
    p.only({"point", "dV", "V", "dV_enclosure", "leaf"});
    c.counterexamples.push_back(std::move(x));
  }
  const Fields f = top.object("fractions");
  c.fractions.certified = f.number("certified");
  c.fractions.refuted = f.number("refuted");
  c.fractions.excluded = f.number("excluded");
  c.fractions.undecided = f.number("undecided");
  c.fractions.violated_everywhere = f.number("violated_everywhere");
  f.only({"certified", "refuted", "excluded", "undecided", "violated_everywhere"});
  c.certified_of_judged = top.number("certified_of_judged");
  c.status = top.text("status");
  const Fields lim = top.object("limits");
  c.hit_depth = lim.boolean("hit_depth");
  c.hit_boxes = lim.boolean("hit_boxes");
  c.hit_time = lim.boolean("hit_time");
  lim.only({"max_depth", "max_boxes", "max_seconds", "hit_depth", "hit_boxes", "hit_time"});
  c.max_depth_reached = top.integer("max_depth_reached", 0, 4096);
  // the run's statistics are not re-proved, but must be possible (cli/certificate_claims.cpp
  // re-derives the message from them)
  const long evaluated = top.integer("boxes_evaluated", 0, std::numeric_limits<long>::max());
  if (evaluated < static_cast<long>(boxes.size()) - 1)
    top.fail("boxes_evaluated", "fewer than the tree's " + std::to_string(boxes.size() - 1) +
                                    " split boxes, each of which was evaluated");
  (void)top.integer("threads", 1, 1 << 20);
  (void)top.integer("invalid_evaluations", 0, std::numeric_limits<long>::max());
  (void)top.integer("inconsistent_enclosures", 0, std::numeric_limits<long>::max());
  for (const char* k : {"seconds", "boxes_per_second"})
    if (!(top.number(k) >= 0)) top.fail(k, "must be >= 0");
  (void)top.text("message");
  const Fields s = top.object("samples");
  c.samples.points = s.integer("points", 0, std::numeric_limits<long>::max());
  c.samples.violations = s.integer("violations", 0, std::numeric_limits<long>::max());
  c.samples.max_g = s.number("max_dV");
  c.samples.max_g_over_V = s.number("max_dV_over_V");
  s.only({"points", "violations", "max_dV", "max_dV_over_V", "seed"});
  return c;
}

}  // namespace ftstune
