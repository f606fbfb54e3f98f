// Problem files: the core's sections read from and written to a ProblemDocument.
#include "src/problem_io.hpp"

#include <sstream>
#include <stdexcept>

namespace ftstune {

const std::vector<std::string>& extension_sections() {
  static const std::vector<std::string> names = {"tune", "report", "campaign", "certify", "meta"};
  return names;
}

Problem read_problem(const ProblemDocument& doc) {
  std::vector<std::string> known;
  {
    Problem scratch;
    for (const Section& s : problem_sections(scratch)) known.push_back(s.name);
  }
  for (const auto& e : extension_sections()) known.push_back(e);
  doc.require_known_sections(known);
  Problem pb;
  pb.source = doc.name();
  for (Section& s : problem_sections(pb)) doc.read(s);
  if (pb.scenario.reference.has_yaw() && !(pb.options.heading == Vec3d(1, 0, 0)))
    throw ProblemError(doc.name() + ": options.heading: the trajectory gives the heading (trajectory.yaw, yaw_rate or "
                                    "the CSV's yaw column): give one of the two, not both");
  return pb;
}

Problem parse_problem(const std::string& text, const std::string& name, const std::vector<std::string>& overrides) {
  return read_problem(ProblemDocument::parse(text, name, overrides));
}

Problem load_problem(const std::string& path, const std::vector<std::string>& overrides) {
  return read_problem(ProblemDocument::load(path, overrides));
}

std::string problem_to_toml(const Problem& pb, const std::vector<std::string>& header) {
  std::ostringstream os;
  for (const auto& h : header) os << "# " << h << "\n";
  Problem copy = pb;
  for (const Section& s : problem_sections(copy)) os << section_toml(s);
  return os.str();
}

}  // namespace ftstune
