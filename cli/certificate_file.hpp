#pragma once
// A certificate file (certify --json) read back for certify --check, trusting nothing: the
// text is bounded (size, nesting) before it is parsed, every field is checked for its shape
// and size before any is used (exit 2 naming the field), and every claim a reader relies on
// is compared with what the problem gives (the parameters, function, condition, region,
// fixed values, limits and the problem record); what the leaves imply (fractions, status,
// counterexamples, samples) is re-derived by certify::check_certificate.

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "certify/certify.hpp"
#include "cli/problem_file.hpp"

namespace ftstune {

/// The parsed JSON of the certificate at `path`. Throws ProblemError naming the file when
/// it cannot be read (missing, a FIFO or device: never waited on, over 1 GiB), is nested
/// more than 64 deep, is not JSON or is not a JSON object.
nlohmann::json load_certificate_json(const std::string& path);
/// The same from the file's text (`path` names it in errors).
nlohmann::json parse_certificate_text(const std::string& text, const std::string& path);

/// The certificate's boxes, tree, counterexamples and leaf-derived claims, every shape
/// checked first: ProblemError naming the field and the rule (a box with 5 bounds where the
/// region has 6, a non-finite bound, a tree index out of range, an unknown field, ...).
certify::Certificate read_certificate(const nlohmann::json& j, const std::string& path);

/// (cli/certificate_claims.cpp) The claims of `j` that differ from what `pf` gives, one message per field ("parameters.kl:
/// the certificate says 0.5, the problem gives 1"): the fields of certificate_claims_json,
/// the limits, the problem record (its source aside) and, when present, the problem the
/// certificate's problem_toml makes. Empty when every claim is the problem's.
std::vector<std::string> claim_mismatches(const nlohmann::json& j, const ProblemFile& pf, const std::string& path);

}  // namespace ftstune
