#include "cli/problem_file.hpp"

#include "src/problem_io.hpp"

namespace ftstune {

Section report_section(ReportSettings& r) {
  Key optimizer = text_key("tune_optimizer", r.tune_optimizer, "nlopt:NAME, ceres or ceres:numeric",
                           "optimizer of the report's tuning (the problem's [tune], else the default discrete tuning)");
  return {"report",
          "what report computes beyond the study",
          {optimizer, integer_key("tune_max_evals", r.tune_max_evals, 1, "", "evaluation budget of that tuning"),
           number_key("tune_time_limit", r.tune_time_limit, positive(), "s", "its wall-time limit"),
           number_key("s_max", r.s_max, positive(), "", "s_max of N (81) for the tolerance of eq (82)"),
           number_key("psi_max", r.psi_max, open_interval(0, 1, "psi_max"), "", "Psi_max of N (81)"),
           integer_key("tolerance_random_runs", r.tolerance_random_runs, 1, "",
                       "random disturbances of the tolerance measurement")}};
}

ProblemFile read_problem_file(const ProblemDocument& doc) {
  ProblemFile pf;
  pf.problem = read_problem(doc);
  pf.tune = read_tune(doc, pf.problem);
  if (doc.has("report")) {
    pf.report = ReportSettings{};
    Section s = report_section(*pf.report);
    doc.read(s);
  }
  pf.campaign = campaign::read_campaign(doc, pf.problem);
  pf.certify = certify::read_certify(doc);
  return pf;
}

ProblemFile load_problem_file(const std::string& path, const std::vector<std::string>& overrides) {
  return read_problem_file(ProblemDocument::load(path, overrides));
}

std::vector<Section> problem_file_sections(ProblemFile& pf) {
  std::vector<Section> s = problem_sections(pf.problem);
  if (pf.tune) s.push_back(tune_section(*pf.tune, pf.problem));
  if (pf.report) s.push_back(report_section(*pf.report));
  if (pf.campaign) s.push_back(campaign::campaign_section(*pf.campaign, pf.problem));
  if (pf.certify) s.push_back(certify::certify_section(*pf.certify));
  return s;
}

std::string problem_file_toml(const ProblemFile& pf, const std::vector<std::string>& header) {
  std::string out;
  for (const auto& h : header) out += "# " + h + "\n";
  ProblemFile copy = pf;
  for (const Section& s : problem_file_sections(copy)) out += section_toml(s);
  return out;
}

namespace {

nlohmann::json value_json(const KeyValue& v, ValueType type) {
  switch (type) {
    case ValueType::number: return std::get<double>(v);
    case ValueType::integer: return std::get<std::int64_t>(v);
    case ValueType::seed: return std::get<std::uint64_t>(v);
    case ValueType::boolean: return std::get<bool>(v);
    case ValueType::choice:
    case ValueType::text: return std::get<std::string>(v);
    case ValueType::vec3:
    case ValueType::diag3: {
      const Vec3d& x = std::get<Vec3d>(v);
      return {x(0), x(1), x(2)};
    }
    case ValueType::mat3: {
      const Mat3d& M = std::get<Mat3d>(v);
      nlohmann::json rows = nlohmann::json::array();
      for (int i = 0; i < 3; ++i) rows.push_back({M(i, 0), M(i, 1), M(i, 2)});
      return rows;
    }
    case ValueType::pair: {
      const auto& p = std::get<std::array<double, 2>>(v);
      return {p[0], p[1]};
    }
    case ValueType::grid_list: {
      nlohmann::json out = nlohmann::json::array();
      for (const TimeGrid& g : std::get<std::vector<TimeGrid>>(v)) out.push_back({g.dt, g.tf});
      return out;
    }
    case ValueType::number_list: return std::get<std::vector<double>>(v);
    case ValueType::vec3_list: {
      nlohmann::json out = nlohmann::json::array();
      for (const Vec3d& x : std::get<std::vector<Vec3d>>(v)) out.push_back({x(0), x(1), x(2)});
      return out;
    }
  }
  return nullptr;
}

nlohmann::json section_json(const Section& s) {
  if (s.array) {
    nlohmann::json out = nlohmann::json::array();
    for (size_t i = 0; i < s.count(); ++i) out.push_back(section_json(s.element(i)));
    return out;
  }
  nlohmann::json out = nlohmann::json::object();
  for (const Key& k : s.keys)
    if ((!k.applies || k.applies()) && (!k.present || k.present())) out[k.name] = value_json(k.get(), k.type);
  for (const Section& c : s.children) out[c.name.substr(c.name.rfind('.') + 1)] = section_json(c);
  return out;
}

}  // namespace

nlohmann::json problem_file_json(const ProblemFile& pf_in) {
  ProblemFile pf = pf_in;
  nlohmann::json j = nlohmann::json::object();
  for (const Section& s : problem_file_sections(pf)) j[s.name] = section_json(s);
  return j;
}

nlohmann::json problem_json(const Problem& pb, const TuneSpec* tune) {
  nlohmann::json j = problem_file_json({pb, tune ? std::optional<TuneSpec>(*tune) : std::nullopt, std::nullopt, std::nullopt, std::nullopt});
  j["source"] = pb.source;
  return j;
}

std::string all_keys_markdown() {
  ProblemFile pf;
  pf.tune = TuneSpec{};
  pf.report = ReportSettings{};
  pf.campaign = campaign::CampaignSettings{};
  pf.certify = certify::CertifySpec{};
  return key_table_markdown(problem_file_sections(pf));
}

}  // namespace ftstune
