// The problem document: TOML parsed with toml++, --set overrides applied to it, and
// sections read from it through their descriptions (src/schema.hpp).
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <toml++/toml.h>

#include "src/atomic_file.hpp"
#include "src/schema.hpp"

namespace ftstune {

// ---- the document -------------------------------------------------------------------------

struct ProblemDocument::Impl {
  std::string name;
  toml::table root;
};

namespace {

[[noreturn]] void fail(const std::string& file, const std::string& where, const std::string& message) {
  throw ProblemError(file + ": " + where + ": " + message);
}

/// The structure a problem file may have, checked on the text before toml++ sees it (its
/// parser and the tables it builds recurse, so a 50 000-part [a.a.a...] header overflows the
/// stack): a key of at most kMaxKeyParts dotted parts, arrays and inline tables nested at
/// most kMaxNesting deep. A problem file needs 4 parts and 3 levels. "" when kept.
constexpr int kMaxKeyParts = 16, kMaxNesting = 16;

std::string structure_rule(const std::string& text) {
  // First, independent of any reading of strings (a scanner fooled by one would let a key
  // through): no line holds more than 10 000 dots. toml++ bounds nested arrays and inline tables
  // itself (256); a dotted key is one line, and 20 000 parts still parse, 50 000 do not. 10 000
  // leaves room for long lists of numbers on one line (waypoints).
  {
    long dots = 0, line = 1;
    for (const char c : text) {
      if (c == '\n') {
        dots = 0;
        ++line;
      } else if (c == '.' && ++dots > 10000) {
        return "line " + std::to_string(line) + ": more than 10000 '.' on one line";
      }
    }
  }
  int depth = 0, parts = 1, line = 1;
  std::vector<char> open;  // '[' or '{' (or 'h' for a table header)
  bool key = true;         // reading a key (line start, a header, after '{' or ',' in an inline table)
  const size_t n = text.size();
  const auto where = [&line] { return "line " + std::to_string(line) + ": "; };
  for (size_t i = 0; i < n; ++i) {
    const char c = text[i];
    if (c == '\n') {
      ++line;
      if (open.empty() || open.back() == 'h') key = true, parts = 1;
      continue;
    }
    if (c == '#') {  // a comment runs to the end of the line
      while (i + 1 < n && text[i + 1] != '\n') ++i;
      continue;
    }
    if (c == '"' || c == '\'') {  // strings: skip, minding escapes and the multi-line forms
      const bool triple = i + 2 < n && text[i + 1] == c && text[i + 2] == c;
      i += triple ? 3 : 1;
      for (; i < n; ++i) {
        if (text[i] == '\n') ++line;
        if (c == '"' && text[i] == '\\') {
          ++i;
          continue;
        }
        if (text[i] == c && (!triple || (i + 2 < n && text[i + 1] == c && text[i + 2] == c))) {
          // a multi-line string may end in up to five quotes ("""a""""" is a""): the last three close it
          if (triple)
            while (i + 3 < n && text[i + 3] == c) ++i;
          if (triple) i += 2;
          break;
        }
      }
      continue;
    }
    if (key && c == '.' && ++parts > kMaxKeyParts)
      return where() + "a key of more than " + std::to_string(kMaxKeyParts) + " dotted parts";
    if (c == '=' && key) key = false, parts = 1;
    if (c == '[' || c == '{') {
      if (key && c == '[' && (open.empty() || open.back() == 'h')) {  // a table header [a.b] or [[a.b]]
        open.push_back('h');
        continue;
      }
      if (++depth > kMaxNesting)
        return where() + "arrays or inline tables nested more than " + std::to_string(kMaxNesting) + " deep";
      open.push_back(c);
      key = c == '{';
      parts = 1;
    } else if (c == ']' || c == '}') {
      if (!open.empty()) {
        if (open.back() != 'h') --depth;
        open.pop_back();
      }
      if (!open.empty() && open.back() == '{') key = false;
    } else if (c == ',' && !open.empty() && open.back() == '{') {
      key = true, parts = 1;
    }
  }
  return "";
}

/// "section.key=value": value parsed as a TOML value, else taken as a bare string.
void apply_override(toml::table& root, const std::string& assignment, const std::string& file) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos || eq == 0)
    throw ProblemError(file + ": --set " + shorten(assignment) + ": must be section.key=value");
  const std::string path = assignment.substr(0, eq);
  const std::string value = assignment.substr(eq + 1);
  std::vector<std::string> parts;
  for (size_t start = 0;;) {
    const size_t dot = path.find('.', start);
    parts.push_back(path.substr(start, dot - start));
    if (dot == std::string::npos) break;
    start = dot + 1;
  }
  if (parts.size() < 2) throw ProblemError(file + ": --set " + shorten(assignment) + ": key must be section.key");
  if (parts.size() > static_cast<size_t>(kMaxKeyParts))
    throw ProblemError(file + ": --set " + shorten(path) + ": a key of more than " + std::to_string(kMaxKeyParts) +
                       " dotted parts");
  if (const std::string rule = structure_rule("v = " + value); !rule.empty())
    throw ProblemError(file + ": --set " + shorten(path) + ": the value has " + rule.substr(rule.find(": ") + 2));
  for (const auto& p : parts)
    if (p.empty()) throw ProblemError(file + ": --set " + shorten(path) + ": key must be section.key (an empty part)");
  toml::table* t = &root;
  for (size_t i = 0; i + 1 < parts.size(); ++i) {
    toml::node* n = t->get(parts[i]);
    if (!n) {
      t->insert_or_assign(parts[i], toml::table{});
      n = t->get(parts[i]);
    }
    if (!n->is_table()) throw ProblemError(file + ": --set " + shorten(path) + ": " + shorten(parts[i]) + " is not a table");
    t = n->as_table();
  }
  // The value is one TOML value ("v = <value>" parses to exactly the key v), else a bare
  // string; anything that parses to more (a newline and another key) is refused, not cut.
  toml::table parsed;
  bool is_toml = true;
  try {
    parsed = toml::parse("v = " + value);
  } catch (const toml::parse_error&) {
    is_toml = false;
  }
  if (is_toml && parsed.size() == 1 && parsed.get("v")) {
    parsed.get("v")->visit([&](auto&& node) { t->insert_or_assign(parts.back(), node); });
  } else if (is_toml || value.find_first_of("\n\r") != std::string::npos) {
    throw ProblemError(file + ": --set " + shorten(path) + ": the value must be one TOML value (got \"" +
                       shorten(value) + "\")");
  } else {
    t->insert_or_assign(parts.back(), value);
  }
}

const toml::table* table_at(const toml::table& root, const std::string& path, const std::string& file) {
  const toml::table* t = &root;
  size_t start = 0;
  for (;;) {
    const size_t dot = path.find('.', start);
    const std::string part = path.substr(start, dot - start);
    const toml::node* n = t->get(part);
    if (!n) return nullptr;
    const std::string so_far = path.substr(0, dot);
    if (!n->is_table()) fail(file, so_far, "must be a table ([" + so_far + "])");
    t = n->as_table();
    if (dot == std::string::npos) return t;
    start = dot + 1;
  }
}

class Reader {
 public:
  Reader(const std::string& file) : file_(file) {}

  void read_section(Section& s, const toml::table* tbl) const {
    std::set<std::string> used;
    std::map<std::string, std::string> not_applying;  // keys of the section that do not apply here
    for (Key& k : s.keys) {
      if (k.applies && !k.applies()) {
        not_applying[k.name] = k.applies_when;
        continue;
      }
      used.insert(k.name);
      const toml::node* n = tbl ? tbl->get(k.name) : nullptr;
      if (!n) {
        if (k.required) fail(file_, s.name + "." + k.name, "is required");
        if (k.absent) k.absent();
        continue;
      }
      const KeyValue v = convert(*n, k, s.name + "." + k.name);
      if (std::string e = k.set(v); !e.empty()) fail(file_, s.name + "." + k.name, e);
    }
    for (Section& c : s.children) {
      const std::string leaf = c.name.substr(c.name.rfind('.') + 1);
      used.insert(leaf);
      const toml::node* n = tbl ? tbl->get(leaf) : nullptr;
      if (c.array) {
        if (!n) continue;
        const toml::array* arr = n->as_array();
        if (!arr || arr->empty()) fail(file_, c.name, "must be a list of tables ([[" + c.name + "]])");
        c.resize(arr->size());
        for (size_t i = 0; i < arr->size(); ++i) {
          Section e = c.element(i);
          const toml::table* et = arr->get(i)->as_table();
          if (!et) fail(file_, e.name, "must be a table");
          read_section(e, et);
        }
      } else {
        if (n && !n->is_table()) fail(file_, c.name, "must be a table");
        read_section(c, n ? n->as_table() : nullptr);
      }
    }
    if (s.finish)
      if (auto e = s.finish()) fail(file_, s.name + "." + e->key, e->message);
    if (tbl)
      for (auto&& [key, value] : *tbl) {
        (void)value;
        const std::string name(key.str());
        if (used.count(name)) continue;
        if (const auto it = not_applying.find(name); it != not_applying.end())
          fail(file_, s.name + "." + name,
               "applies only " + (it->second.empty() ? "with other settings of [" + s.name + "]" : it->second) +
                   " (not an unknown key: it does not apply to this " + s.name + ")");
        fail(file_, s.name + "." + shorten(name), "unknown key");
      }
  }

 private:
  double number(const toml::node& n, const std::string& where) const {
    if (auto v = n.as_floating_point()) return v->get();
    if (auto v = n.as_integer()) return static_cast<double>(v->get());
    fail(file_, where, "must be a number");
  }
  double finite_number(const toml::node& n, const std::string& where) const {
    const double x = number(n, where);
    if (!std::isfinite(x)) fail(file_, where, "must be finite (got " + short_number(x) + ")");
    return x;
  }
  static const toml::array* list(const toml::node& n, size_t size) {
    const toml::array* a = n.as_array();
    return a && a->size() == size ? a : nullptr;
  }
  Mat3d matrix(const toml::node& n, const std::string& where) const {
    const std::string shape = "must be a scalar, a list of 3 numbers, or 3 rows of 3 numbers";
    Mat3d M;
    if (n.is_number()) return finite_number(n, where) * Mat3d::Identity();
    const toml::array* a = list(n, 3);
    if (!a) fail(file_, where, shape);
    if ((*a)[0].is_number()) {
      Vec3d d;
      for (int i = 0; i < 3; ++i) d(i) = finite_number(*a->get(i), where);
      return d.asDiagonal();
    }
    for (int i = 0; i < 3; ++i) {
      const toml::array* row = list(*a->get(i), 3);
      if (!row) fail(file_, where, shape);
      for (int j = 0; j < 3; ++j) M(i, j) = finite_number(*row->get(j), where);
    }
    return M;
  }

  KeyValue convert(const toml::node& n, const Key& k, const std::string& where) const {
    switch (k.type) {
      case ValueType::number: return finite_number(n, where);
      case ValueType::integer: {
        auto i = n.as_integer();
        if (!i || i->get() < k.min_integer)
          fail(file_, where, "must be an integer >= " + std::to_string(k.min_integer));
        return static_cast<std::int64_t>(i->get());
      }
      case ValueType::seed: {
        auto i = n.as_integer();
        if (!i || i->get() < 0) fail(file_, where, "must be a non-negative integer");
        return static_cast<std::uint64_t>(i->get());
      }
      case ValueType::boolean: {
        auto b = n.as_boolean();
        if (!b) fail(file_, where, "must be true or false");
        return b->get();
      }
      case ValueType::choice: {
        std::string list;
        for (const auto& a : k.choices) list += (list.empty() ? "" : " | ") + ("\"" + a + "\"");
        auto s = n.as_string();
        if (!s) fail(file_, where, "must be one of " + list);
        for (const auto& a : k.choices)
          if (s->get() == a) return a;
        fail(file_, where, "must be one of " + list + " (got \"" + shorten(s->get()) + "\")");
      }
      case ValueType::text: {
        auto s = n.as_string();
        if (!s) fail(file_, where, "must be a string");
        return s->get();
      }
      case ValueType::vec3: {
        const toml::array* a = list(n, 3);
        if (!a) fail(file_, where, "must be a list of 3 numbers");
        Vec3d v;
        for (int i = 0; i < 3; ++i) v(i) = finite_number(*a->get(i), where);
        return v;
      }
      case ValueType::mat3: return matrix(n, where);
      case ValueType::diag3: {
        const Mat3d M = matrix(n, where);
        if ((M - Mat3d(M.diagonal().asDiagonal())).norm() != 0.0) fail(file_, where, "must be diagonal");
        return Vec3d(M.diagonal());
      }
      case ValueType::pair: {
        const toml::array* a = list(n, 2);
        if (!a) fail(file_, where, "must be a list " + k.shape);
        return std::array<double, 2>{finite_number(*a->get(0), where), finite_number(*a->get(1), where)};
      }
      case ValueType::grid_list: {
        const toml::array* a = n.as_array();
        if (!a || a->empty()) fail(file_, where, "must be a non-empty list of [dt, tf] pairs");
        std::vector<TimeGrid> grids;
        for (const auto& item : *a) {
          const toml::array* p = list(item, 2);
          if (!p) fail(file_, where, "each entry must be a pair [dt, tf]");
          grids.push_back({finite_number(*p->get(0), where), finite_number(*p->get(1), where)});
        }
        return grids;
      }
      case ValueType::number_list: {
        const toml::array* a = n.as_array();
        if (!a || a->empty()) fail(file_, where, "must be a non-empty list of numbers");
        std::vector<double> out;
        for (const auto& item : *a) out.push_back(finite_number(item, where + "[" + std::to_string(out.size()) + "]"));
        return out;
      }
      case ValueType::vec3_list: {
        const toml::array* a = n.as_array();
        if (!a || a->empty()) fail(file_, where, "must be a non-empty list of [x, y, z] points");
        std::vector<Vec3d> out;
        for (const auto& item : *a) {
          const std::string at = where + "[" + std::to_string(out.size()) + "]";
          const toml::array* p = list(item, 3);
          if (!p) fail(file_, at, "must be a list of 3 numbers");
          Vec3d v;
          for (int i = 0; i < 3; ++i) v(i) = finite_number(*p->get(i), at);
          out.push_back(v);
        }
        return out;
      }
    }
    fail(file_, where, "unsupported type");
  }

  std::string file_;
};

}  // namespace

ProblemDocument ProblemDocument::parse(const std::string& text, const std::string& name,
                                       const std::vector<std::string>& overrides) {
  auto impl = std::make_shared<Impl>();
  impl->name = name;
  if (const std::string rule = structure_rule(text); !rule.empty())
    throw ProblemError(name + ": " + rule + " (not a problem file)");
  try {
    impl->root = toml::parse(text, name);
  } catch (const toml::parse_error& e) {
    std::ostringstream os;
    os << name << ":" << e.source().begin.line << ":" << e.source().begin.column
       << ": malformed TOML: " << e.description();
    throw ProblemError(os.str());
  }
  for (const auto& o : overrides) apply_override(impl->root, o, name);
  ProblemDocument d;
  d.impl_ = impl;
  return d;
}

ProblemDocument ProblemDocument::load(const std::string& path, const std::vector<std::string>& overrides) {
  std::error_code ec;
  const auto status = std::filesystem::status(path, ec);
  if (ec || !std::filesystem::exists(status)) throw MissingFileError(shorten(path) + ": cannot open the problem file (no such file)");
  if (!std::filesystem::is_regular_file(status))
    throw ProblemError(shorten(path) + ": not a regular file (a problem file is a TOML text file)");
  // read at most the limit: a huge file is refused before it is held; opened without
  // blocking, and a read error (EIO from /proc/self/mem) is an error, never an empty file
  std::string text;
  const std::string why = read_file_reason(path, text, kMaxProblemFileBytes);
  if (why.rfind("larger than", 0) == 0)
    throw ProblemError(shorten(path) + ": larger than " + std::to_string(kMaxProblemFileBytes / 1024) +
                       " KiB: not a problem file");
  if (!why.empty()) throw ProblemError(shorten(path) + ": cannot read the problem file (" + why + ")");
  return parse(text, path, overrides);
}

const std::string& ProblemDocument::name() const { return impl_->name; }

bool ProblemDocument::has(const std::string& path) const { return table_at(impl_->root, path, impl_->name) != nullptr; }

void ProblemDocument::read(Section& s) const {
  Reader(impl_->name).read_section(s, table_at(impl_->root, s.name, impl_->name));
}

void ProblemDocument::require_known_sections(const std::vector<std::string>& known) const {
  std::string list;
  for (size_t i = 0; i < known.size(); ++i) list += (i ? ", " : "") + known[i];
  for (auto&& [k, v] : impl_->root) {
    (void)v;
    const std::string key(k.str());
    bool ok = false;
    for (const auto& s : known) ok = ok || s == key;
    if (!ok) throw ProblemError(impl_->name + ": " + shorten(key) + ": unknown section (expected " + list + ")");
  }
}

}  // namespace ftstune
