#pragma once
// ftstune report: the paper's study as figures and a report a researcher can open.
// Writes into DIR: data/*.csv (the data behind every figure), figures/*.gp (one gnuplot
// script per figure, kept so a user can restyle it), figures/*.png and *.svg (when gnuplot
// is installed), and report.md (settings, Table 1 beside the paper, tuned vs paper gains,
// the verify verdicts, the tolerance of eq (82) and the CVODE gap, figures linked).

#include <string>
#include <vector>

#include "study.hpp"

namespace ftstune {

/// Writes the report; `study_text` is what reproduce printed (embedded in report.md).
void write_report(const Problem& base, const std::vector<StudyRun>& study, const std::string& study_text,
                  const std::string& dir, bool quiet);

}  // namespace ftstune
