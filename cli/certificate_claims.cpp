// certify --check: a certificate's claims compared with what its problem gives.
#include <nlohmann/json.hpp>
#include <sstream>

#include "cli/certificate_file.hpp"
#include "cli/output.hpp"
#include "cli/results.hpp"
#include "src/errors.hpp"
#include "src/schema.hpp"

namespace ftstune {

using nlohmann::json;

namespace {

std::string value_text(const json& v) {
  const std::string s = v.dump();
  return s.size() > 60 ? s.substr(0, 57) + "..." : s;
}

/// Every difference of `got` from `want` under `at`, one message per field.
void differences(const json& got, const json& want, const std::string& at, std::vector<std::string>& out) {
  if (got.is_object() && want.is_object()) {
    for (auto it = want.begin(); it != want.end(); ++it) {
      const std::string name = at.empty() ? it.key() : at + "." + it.key();
      if (!got.contains(it.key())) out.push_back(name + ": missing (the problem gives " + value_text(it.value()) + ")");
      else differences(got.at(it.key()), it.value(), name, out);
    }
    for (auto it = got.begin(); it != got.end(); ++it)
      if (!want.contains(it.key()))
        out.push_back((at.empty() ? it.key() : at + "." + it.key()) + ": not a field of this problem's certificate");
    return;
  }
  if (got.is_array() && want.is_array() && got.size() == want.size()) {
    for (size_t i = 0; i < got.size(); ++i) differences(got[i], want[i], at + "[" + std::to_string(i) + "]", out);
    return;
  }
  const bool same = (got.is_number() && want.is_number()) ? got.get<double>() == want.get<double>() : got == want;
  if (!same) out.push_back(at + ": the certificate says " + value_text(got) + ", the problem gives " + value_text(want));
}

}  // namespace

std::vector<std::string> claim_mismatches(const json& j, const ProblemFile& pf, const std::string& path) {
  std::vector<std::string> out;
  if (!pf.certify) return {"certify: the problem has no [certify] section"};
  const certify::CertifyResult R = certify::describe_certification(pf.problem, *pf.certify);
  const json want = certificate_claims_json(R);
  // the claims about the map: every field of certificate_claims_json, and no other of its kind
  json got = json::object();
  for (auto it = want.begin(); it != want.end(); ++it)
    if (j.contains(it.key())) got[it.key()] = j.at(it.key());
  for (const char* k : {"position_V", "rate"})
    if (j.contains(k) && !want.contains(k)) got[k] = j.at(k);
  differences(got, want, "", out);
  // the limits the problem sets, and the sampling's seed
  const json lim = j.value("limits", json::object());
  differences(json{{"max_depth", lim.value("max_depth", json())},
                   {"max_boxes", lim.value("max_boxes", json())},
                   {"max_seconds", lim.value("max_seconds", json())}},
              json{{"max_depth", R.spec.max_depth}, {"max_boxes", R.spec.max_boxes}, {"max_seconds", R.spec.max_seconds}},
              "limits", out);
  differences(j.value("samples", json::object()).value("seed", json()), json(R.spec.seed), "samples.seed", out);
  // the message, as the run writes it from the leaves, the boxes evaluated and the limits hit
  {
    const json lim2 = j.value("limits", json::object());
    std::ostringstream m;
    m << j.value("boxes", json::array()).size() << " leaves, " << j.value("boxes_evaluated", json(0)).dump()
      << " boxes evaluated";
    if (lim2.value("hit_depth", false)) m << "; max depth reached";
    if (lim2.value("hit_boxes", false)) m << "; box limit reached";
    if (lim2.value("hit_time", false)) m << "; time limit reached (result depends on timing)";
    if (j.value("inconsistent_enclosures", 0L) > 0)
      m << "; INCONSISTENT ENCLOSURES: " << j.value("inconsistent_enclosures", 0L);
    if (j.value("message", json()) != json(m.str()))
      out.push_back("message, boxes_evaluated, limits.hit_depth, limits.hit_boxes, limits.hit_time, "
                    "inconsistent_enclosures: the message " + value_text(j.value("message", json())) +
                    " is not the one the run writes from these, " + value_text(json(m.str())));
  }
  // the problem record, its source aside (a path, not a claim)
  json want_problem = problem_json(pf.problem, pf.tune ? &*pf.tune : nullptr);
  want_problem.erase("source");
  json got_problem = j.value("problem", json());
  if (got_problem.is_object()) got_problem.erase("source");
  differences(got_problem, want_problem, "problem", out);
  // the problem's plausibility warnings, as this build finds them
  if (j.contains("warnings")) differences(j.at("warnings"), warnings_json(pf.problem), "warnings", out);
  // the problem its problem_toml makes (the problem a reader re-runs) is the same problem
  if (j.contains("problem_toml")) {
    if (!j.at("problem_toml").is_string()) {
      out.push_back("problem_toml: must be the text of a problem file");
    } else {
      try {
        const ProblemFile from_text =
            read_problem_file(ProblemDocument::parse(j.at("problem_toml").get<std::string>(), shorten(path) + " (problem_toml)"));
        json p = problem_json(from_text.problem, from_text.tune ? &*from_text.tune : nullptr);
        p.erase("source");
        std::vector<std::string> d;
        differences(p, want_problem, "problem_toml", d);
        if (!d.empty()) out.push_back(d.front() + (d.size() > 1 ? " (and " + std::to_string(d.size() - 1) + " more)" : ""));
        if (!from_text.certify) out.push_back("problem_toml: has no [certify] section");
        else {
          const json t = certificate_claims_json(certify::describe_certification(from_text.problem, *from_text.certify));
          std::vector<std::string> e;
          differences(t, want, "problem_toml [certify]", e);
          if (!e.empty()) out.push_back(e.front());
        }
      } catch (const InputError& e) {
        out.push_back(std::string("problem_toml: ") + e.what());
      }
    }
  }
  return out;
}

}  // namespace ftstune
