#pragma once
// Text tables for the command line: one column spec gives both the header and the rows
// (no hand-paired printf formats), and markdown tables for reports.

#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

namespace ftstune {

/// A column: its title, the width it is padded to (0: not padded) and its alignment; a
/// separator column prints its title on every line and takes no cell.
struct Column {
  std::string title;
  int width = 0;
  bool left = false;
  bool separator = false;

  static Column left_aligned(std::string t, int w) { return {std::move(t), w, true, false}; }
  static Column right_aligned(std::string t, int w) { return {std::move(t), w, false, false}; }
  static Column sep(std::string t) { return {std::move(t), 0, false, true}; }
};

class TextTable {
 public:
  explicit TextTable(std::vector<Column> columns) : cols_(std::move(columns)) {}

  std::string header() const {
    std::vector<std::string> titles;
    for (const Column& c : cols_)
      if (!c.separator) titles.push_back(c.title);
    return row(titles);
  }

  /// Cells of the data columns, in order; cells columns joined by one space.
  std::string row(const std::vector<std::string>& cells) const {
    std::string out;
    size_t next = 0;
    for (size_t i = 0; i < cols_.size(); ++i) {
      const Column& c = cols_[i];
      if (i) out += ' ';
      if (c.separator) {
        out += c.title;
        continue;
      }
      if (next >= cells.size()) throw std::logic_error("TextTable: fewer cells than columns");
      out += pad(cells[next++], c);
    }
    if (next != cells.size()) throw std::logic_error("TextTable: more cells than columns");
    return out + "\n";
  }

 private:
  static std::string pad(const std::string& s, const Column& c) {
    const int fill = c.width - static_cast<int>(s.size());
    if (fill <= 0) return s;
    return c.left ? s + std::string(fill, ' ') : std::string(fill, ' ') + s;
  }
  std::vector<Column> cols_;
};

/// A markdown table: a header row, the alignment row, then rows (cells escaped: a literal
/// '|' would end the cell).
class MarkdownTable {
 public:
  explicit MarkdownTable(std::vector<std::string> titles) : n_(titles.size()) {
    out_ = line(titles, false);
    out_ += "|";
    for (size_t i = 0; i < n_; ++i) out_ += "---|";
    out_ += "\n";
  }
  void add(const std::vector<std::string>& cells) {
    if (cells.size() != n_) throw std::logic_error("MarkdownTable: wrong number of cells");
    out_ += line(cells, true);
  }
  const std::string& str() const { return out_; }

  static std::string cell(const std::string& x) {
    std::string out;
    for (char c : x) out += c == '|' ? std::string("\\|") : std::string(1, c);
    return out;
  }

 private:
  static std::string line(const std::vector<std::string>& cells, bool escape) {
    std::string s = "|";
    for (const auto& c : cells) s += " " + (escape ? cell(c) : c) + " |";
    return s + "\n";
  }
  size_t n_;
  std::string out_;
};

}  // namespace ftstune
