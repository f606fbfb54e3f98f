// ftstune.campaign: the command line's campaign setup and store (cli/campaign_run.hpp), its
// summary as a dict and samples.csv as numpy columns.
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "cli/campaign_run.hpp"
#include "cli/command.hpp"
#include "cli/figures.hpp"
#include "cli/outputs.hpp"
#include "python/arrays.hpp"
#include "python/module.hpp"
#include "src/thread_pool.hpp"

namespace ftstune::python {

using namespace pybind11::literals;

namespace {

/// The rows of samples.csv (header `header`) as numpy column arrays: int64 for index,
/// failure_step, significant_increments, critical_point; uint64 for seed; str for status;
/// bool for the criteria and pass; float64 (the shortest text that reads back: exact) else.
py::dict samples_table(const std::string& header, const std::vector<std::string>& rows,
                       const std::vector<std::string>& criteria) {
  auto split = [](const std::string& line) {
    std::vector<std::string> f;
    std::size_t a = 0;
    while (true) {
      const std::size_t b = line.find(',', a);
      f.push_back(line.substr(a, b == std::string::npos ? std::string::npos : b - a));
      if (b == std::string::npos) return f;
      a = b + 1;
    }
  };
  const std::vector<std::string> names = split(header);
  const Py_intptr_t n = static_cast<Py_intptr_t>(rows.size());
  std::vector<std::vector<std::string>> cells(names.size());
  for (auto& c : cells) c.reserve(rows.size());
  for (const std::string& row : rows) {
    const std::vector<std::string> f = split(row);
    if (f.size() != names.size()) throw std::logic_error("campaign: a samples.csv row does not match its header");
    for (std::size_t c = 0; c < f.size(); ++c) cells[c].push_back(f[c]);
  }
  auto is = [](const std::string& x, std::initializer_list<const char*> set) {
    for (const char* s : set)
      if (x == s) return true;
    return false;
  };
  py::dict d;
  for (std::size_t c = 0; c < names.size(); ++c) {
    const std::string& name = names[c];
    const auto& col = cells[c];
    py::array a;
    if (name == "status") {
      py::list l;
      for (const std::string& x : col) l.append(py::str(x));
      a = py::module_::import("numpy").attr("array")(l, "dtype"_a = "U");
    } else if (name == "seed") {
      a = new_array<std::uint64_t>(1, &n);
      auto* o = array_data<std::uint64_t>(a);
      for (Py_intptr_t i = 0; i < n; ++i) o[i] = std::stoull(col[i]);
    } else if (is(name, {"index", "failure_step", "significant_increments", "critical_point"})) {
      a = new_array<std::int64_t>(1, &n);
      auto* o = array_data<std::int64_t>(a);
      for (Py_intptr_t i = 0; i < n; ++i) o[i] = std::stoll(col[i]);
    } else if (name == "pass" || std::find(criteria.begin(), criteria.end(), name) != criteria.end()) {
      a = new_array<bool>(1, &n);
      auto* o = array_data<bool>(a);
      for (Py_intptr_t i = 0; i < n; ++i) o[i] = col[i] == "1";
    } else {
      a = new_array<double>(1, &n);
      auto* o = array_data<double>(a);
      for (Py_intptr_t i = 0; i < n; ++i) {  // from_chars: independent of the C locale, the writer's to_chars inverse
        const std::string& c = col[i];
        if (std::from_chars(c.data(), c.data() + c.size(), o[i]).ec != std::errc())
          o[i] = c == "nan" ? std::nan("") : c == "inf" ? HUGE_VAL : c == "-inf" ? -HUGE_VAL : std::nan("");
      }
    }
    d[py::str(name)] = a;
  }
  return d;
}

/// The directory of a campaign from Python: `out` (checked as the command line does), or a
/// fresh temporary one, removed with this object.
struct CampaignDir {
  std::string path;
  bool temporary = false;
  explicit CampaignDir(const std::optional<std::string>& out) {
    if (out) {
      check_output_directory(*out);
      path = *out;
      return;
    }
    std::string tmpl = (std::filesystem::temp_directory_path() / "ftstune-campaign-XXXXXX").string();
    if (!mkdtemp(tmpl.data())) throw FileError("campaign: cannot make a temporary directory in " + tmpl);
    path = tmpl;
    temporary = true;
  }
  ~CampaignDir() {
    std::error_code ec;
    if (temporary) std::filesystem::remove_all(path, ec);
  }
};

/// ftstune campaign from Python: the same setup (cli/campaign_run.hpp) and store, into `out`
/// or a temporary directory removed afterwards.
py::object campaign_py(const PyProblem& p, const std::optional<long>& samples, const std::optional<std::int64_t>& seed,
                       int threads, const std::optional<std::string>& out, const std::string& shard, bool resume,
                       bool no_fsync, double manifest_interval, const py::object& progress, bool simd) {
  if (samples) require_integer_in("--samples", *samples, 1, 1000000000000LL);
  if (seed) require_integer_in("--seed", *seed, 0, 9223372036854775807LL);
  require_integer_in("--threads", threads, 0, max_threads());
  require_at_least("--manifest-interval", manifest_interval, 0);
  const auto snap = p.pf;
  CampaignRequest req;
  req.samples = samples;
  req.seed = seed;
  req.shard = shard;
  req.resume = resume;
  req.durable = out && !no_fsync;  // a temporary directory needs no fsync
  req.manifest_interval_s = manifest_interval;
  req.lanes = simd;
  req.figures = out.has_value();  // the CLI's images too (cli/figures.cpp), drawn before the manifest says complete
  CampaignSetup setup = prepare_campaign(*snap, req);
  const CampaignDir dir(out);
  // the records in index order, as samples.csv gets them
  std::vector<std::string> rows;
  campaign::Finisher& fin = setup.options.finisher;
  fin.record = [inner = fin.record, &rows](std::uint64_t i, const exec::Record& r) {
    rows.push_back(r.row);
    if (inner) inner(i, r);
  };
  CallbackGuard guard;
  setup.options.exec.should_stop = [&guard] {  // Ctrl-C (and a failed callback) stops the campaign
    py::gil_scoped_acquire gil;
    if (!guard.error && PyErr_CheckSignals() != 0) guard.fail(py::error_already_set());
    return static_cast<bool>(guard.error);
  };
  if (!progress.is_none())
    setup.options.on_progress = [&progress, &guard](std::uint64_t done, std::uint64_t before, std::uint64_t owned) {
      py::gil_scoped_acquire gil;
      if (guard.error) return;
      try {
        progress(done + before, owned);
      } catch (py::error_already_set& e) {
        guard.fail(std::move(e));
      }
    };
  campaign::CampaignResult r;
  {
    LongCall nogil;  // the GIL released, Ctrl-C seen by the computation
    exec::ThreadExecutor ex(thread_count(threads));
    r = run_campaign(setup.spec, setup.sample_function(), dir.path, ex, setup.options);
  }
  if (guard.error) throw *guard.error;
  using campaign::CampaignStatus;
  if (r.status == CampaignStatus::kBadInput) throw UsageError(r.message);
  if (r.status == CampaignStatus::kInterrupted) throw Interrupted(r.message);
  if (!r.ok()) throw std::runtime_error("campaign: " + r.message);
  py::dict d;
  if (r.status == CampaignStatus::kComplete) {
    d = to_py(nlohmann::json::parse(campaign::summary_json(setup.spec, r.summary))).cast<py::dict>();
    d["table"] = samples_table(setup.spec.csv_header, rows, setup.model->criteria());
  }
  d["status"] = campaign::to_string(r.status);
  d["out"] = out ? py::object(py::str(*out)) : py::object(py::none());
  d["samples_computed"] = r.samples_computed;
  return std::move(d);
}

}  // namespace

void expose_campaign(py::module_& m) {
  m.def("campaign", &campaign_py, py::arg("problem"), py::arg("samples") = py::none(), py::arg("seed") = py::none(),
        py::arg("threads") = 0, py::arg("out") = py::none(), py::arg("shard") = "0/1", py::arg("resume") = false,
        py::arg("no_fsync") = false, py::arg("manifest_interval") = 1.0, py::arg("progress") = py::none(),
        py::arg("simd") = true,
        "Monte Carlo verification over the problem's [campaign] population, as `ftstune campaign`\n"
        "(simd=False: every sample through the scalar rollout, as --no-simd; the same records)\n"
        "(samples, seed: campaign.samples / campaign.seed; threads 0: all cores): the content of\n"
        "summary.json (samples, seed, passed, failures, failure_probability with its\n"
        "Clopper-Pearson interval, criteria, quantiles, ...) plus 'table', samples.csv as a dict\n"
        "of numpy columns (index, failure_step, ... int64; seed uint64; status str; the\n"
        "criteria and pass bool; the rest float64, equal to the file's numbers), 'status',\n"
        "'out' and 'samples_computed'. out: the campaign directory, written exactly as the\n"
        "command line writes it (absent or empty unless resume); None: a temporary one,\n"
        "removed. shard 'I/N' (status 'shard complete', no summary: merge with the command\n"
        "line). progress(done, total) is called with the GIL held; an exception it raises (or\n"
        "Ctrl-C) stops the campaign and is raised here. Releases the GIL.");
}

}  // namespace ftstune::python
