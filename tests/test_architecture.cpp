// The architecture's promises: the README's key table is the schema's (one description of
// each section), a rollout refuses a workspace prepared for another problem, Taylor2's
// derivatives are exact, and the text table pads like the printf formats it replaced.
#include <catch2/catch.hpp>
#include <sys/stat.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <type_traits>

#include "cli/parallel.hpp"
#include "cli/problem_file.hpp"
#include "cli/table.hpp"
#include "src/atomic_file.hpp"
#include "src/errors.hpp"
#include "src/problem_io.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "src/taylor2.hpp"
#include "src/thread_pool.hpp"

using namespace ftstune;

TEST_CASE("the README's key table is the one the schema produces (ftstune schema)", "[architecture]") {
  std::ifstream in(std::string(FTSTUNE_SOURCE_DIR) + "/README.md");
  REQUIRE(in);
  std::stringstream ss;
  ss << in.rdbuf();
  const std::string readme = ss.str();
  const std::string begin = "<!-- keys:begin (ftstune schema) -->\n", end = "<!-- keys:end -->";
  const size_t a = readme.find(begin), b = readme.find(end);
  REQUIRE(a != std::string::npos);
  REQUIRE(b != std::string::npos);
  const std::string table = readme.substr(a + begin.size(), b - a - begin.size());
  // a mismatch prints both: regenerate the README's table with `build/ftstune schema`
  CHECK(table == all_keys_markdown());
}

TEST_CASE("every schema key writes and reads back to the same value", "[architecture]") {
  ProblemFile pf = load_problem_file(std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix-tune-robust.toml",
                                     {"report.s_max=0.2", "disturbance.torque.kind=random", "disturbance.torque.seed=9"});
  const std::string text = problem_file_toml(pf);
  const ProblemFile back = read_problem_file(ProblemDocument::parse(text, "roundtrip.toml"));
  CHECK(problem_file_toml(back) == text);
  REQUIRE(back.report.has_value());
  CHECK(back.report->s_max == 0.2);
  REQUIRE(back.tune.has_value());
  CHECK(back.tune->scenarios.size() == 3);
  CHECK(back.problem.disturbance.torque.seed == 9);
}

TEST_CASE("a rollout refuses a workspace prepared for another time grid", "[architecture]") {
  Problem pb;
  pb.scenario.tf = 1.0;
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  CHECK(rollout(pb, Scheme::discrete, ws).ok());
  Problem other = pb;
  other.scenario.dt = 0.02;
  CHECK_THROWS_AS(rollout(other, Scheme::discrete, ws), std::logic_error);
  other = pb;
  other.scenario.reference.omega = 2.0;  // same grid, another reference
  CHECK_THROWS_AS(rollout(other, Scheme::discrete, ws), std::logic_error);
}

TEST_CASE("Taylor2: first and second derivatives of products, quotients, powers and roots are exact", "[architecture]") {
  // x(s) = 2 + 3s + 5s²/2 (x' = 3, x'' = 5 at s = 0), y(s) = 1.5 − s + 4s²/2
  const Taylor2 x(2, 3, 5), y(1.5, -1, 4);
  const Taylor2 p = x * y, q = x / y, r = pow(x, Taylor2(0.7)), s = sqrt(x);
  CHECK(p.v == Approx(3.0));
  CHECK(p.d == Approx(3 * 1.5 + 2 * -1));
  CHECK(p.dd == Approx(5 * 1.5 + 2 * 3 * -1 + 2 * 4));
  CHECK(q.v == Approx(2 / 1.5));
  CHECK(q.d == Approx((3 * 1.5 - 2 * -1) / (1.5 * 1.5)));
  // (x/y)'' = (x'' y − x y'')/y² − 2 y' (x' y − x y')/y³
  CHECK(q.dd == Approx((5 * 1.5 - 2 * 4) / (1.5 * 1.5) - 2 * -1 * (3 * 1.5 - 2 * -1) / (1.5 * 1.5 * 1.5)));
  CHECK(r.v == Approx(std::pow(2.0, 0.7)));
  CHECK(r.d == Approx(0.7 * std::pow(2.0, -0.3) * 3));
  CHECK(r.dd == Approx(0.7 * -0.3 * std::pow(2.0, -1.3) * 9 + 0.7 * std::pow(2.0, -0.3) * 5));
  CHECK(s.d == Approx(3 / (2 * std::sqrt(2.0))));
  CHECK(s.dd == Approx(5 / (2 * std::sqrt(2.0)) - 9 / (4 * std::pow(2.0, 1.5))));
  // against central differences of the composed function f(s) = sqrt(x(s)) / y(s)
  auto f = [](double h) {
    const double xs = 2 + 3 * h + 2.5 * h * h, ys = 1.5 - h + 2 * h * h;
    return std::sqrt(xs) / ys;
  };
  const Taylor2 g = sqrt(x) / y;
  const double h = 1e-4;
  CHECK(g.d == Approx((f(h) - f(-h)) / (2 * h)).epsilon(1e-7));
  CHECK(g.dd == Approx((f(h) - 2 * f(0) + f(-h)) / (h * h)).epsilon(1e-5));
}

TEST_CASE("the text table pads like printf and refuses a wrong number of cells", "[architecture]") {
  const TextTable t({Column::left_aligned("a", 5), Column::right_aligned("b", 4), Column::sep("|"),
                     Column::left_aligned("c", 0)});
  char expect[64];
  std::snprintf(expect, sizeof expect, "%-5s %4s | %s\n", "a", "b", "c");
  CHECK(t.header() == expect);
  std::snprintf(expect, sizeof expect, "%-5s %4g | %s\n", "long-cell", 2.5, "x");
  CHECK(t.row({"long-cell", "2.5", "x"}) == expect);
  CHECK_THROWS(t.row({"a", "b"}));
  CHECK_THROWS(t.row({"a", "b", "c", "d"}));
}

TEST_CASE("the thread pool carries a job's exception to its caller and refuses absurd counts", "[architecture]") {
  ThreadPool pool(2);
  std::vector<int> done(100, 0);
  CHECK_THROWS_WITH(pool.parallel_for(100,
                                      [&](int i) {
                                        if (i == 37) throw std::runtime_error("job 37 failed");
                                        done[i] = 1;
                                      }),
                    "job 37 failed");
  // the pool still works afterwards
  std::vector<int> again(10, 0);
  pool.parallel_for(10, [&](int i) { again[i] = i; });
  CHECK(again[9] == 9);
  CHECK(thread_count(0) >= 1);
  CHECK(thread_count(1) == 1);
  CHECK_THROWS_AS(thread_count(-1), UsageError);
  CHECK_THROWS_AS(thread_count(max_threads() + 1), UsageError);
}

TEST_CASE("a failure at step 0 keeps the initial state, so the summary reports the real initial error", "[architecture]") {
  Problem pb;
  pb.scenario.b0 = pb.scenario.reference.at(0.0).b + Vec3d(0.3, 0, 0);
  pb.scenario.b0 = pb.scenario.reference.at(0.0).b;  // b_err = 0 with v_err != 0: singular at step 0
  pb.scenario.v0 = Vec3d(0.3, 0.0, 0.0);
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::discrete, ws);
  REQUIRE(res.status == StatusCode::singular);
  CHECK(res.rows == 0);
  CHECK(res.state_rows == 1);
  const RunSummary s = summarize(pb, Scheme::discrete, res, ws);
  CHECK(s.final_position_error == 0.0);
  Problem far = pb;
  far.scenario.b0 = Vec3d(2e4, 0, 0);  // outside options.max_position_error = 1e4
  RolloutWorkspace<double> wf;
  wf.prepare(far);
  const RolloutResult rf = rollout(far, Scheme::discrete, wf);
  CHECK(rf.status == StatusCode::diverged);
  CHECK(rf.status.message().find("initial state") != std::string::npos);
  CHECK(summarize(far, Scheme::discrete, rf, wf).final_position_error == Approx((far.scenario.b0 - far.scenario.reference.at(0).b).norm()));
}

TEST_CASE("an overflowing Lyapunov value or reference is a non_finite status, not inf in an ok run", "[architecture]") {
  Problem pb;
  pb.scenario.tf = 0.2;
  pb.continuous.kt = 5e-324;  // σᵀσ/(2κ_t) overflows
  RolloutWorkspace<double> ws;
  ws.prepare(pb);
  const RolloutResult res = rollout(pb, Scheme::continuous, ws);
  CHECK(res.status == StatusCode::non_finite);
  CHECK(res.status.message().find("V_ct") != std::string::npos);
  Problem fast;
  fast.scenario.tf = 0.2;
  fast.scenario.reference.omega = 1e160;
  RolloutWorkspace<double> wr;
  wr.prepare(fast);
  CHECK(rollout(fast, Scheme::discrete, wr).status == StatusCode::non_finite);
}

TEST_CASE("one error convention: bad input is an InputError (not a bug's logic_error), files a FileError", "[architecture]") {
  static_assert(std::is_base_of_v<InputError, ProblemError> && std::is_base_of_v<InputError, UsageError>);
  static_assert(!std::is_base_of_v<std::logic_error, InputError>, "catch (std::logic_error) must not swallow bad input");
  static_assert(!std::is_base_of_v<InputError, FileError>);
  // a problem key out of range, an unknown SIMD kernel, a bad thread count: InputErrors naming the field
  CHECK_THROWS_AS(parse_problem("[discrete]\nkl = 2.0\n", "t.toml"), ProblemError);
  CHECK_THROWS_WITH(parse_problem("[discrete]\nkl = 2.0\n", "t.toml"), Catch::Contains("discrete.kl"));
  CHECK_THROWS_AS(thread_count(-3), UsageError);
}

TEST_CASE("the atomic file writer: all or nothing, never replaces what is not a regular file", "[architecture]") {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("ftstune-atomic-" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  const std::string file = (dir / "out.txt").string();
  write_file_atomic(file, "first\n", true);
  CHECK(read_file(file) == "first\n");
  {  // a staged file not published leaves the old one and no temporary
    AtomicFile f(file, false);
    f.write("second\n");
    f.close();
  }
  CHECK(read_file(file) == "first\n");
  long entries = 0;
  for (const auto& e : fs::directory_iterator(dir)) entries += e.is_regular_file();
  CHECK(entries == 1);
  {  // published: replaced
    AtomicFile f(file, true);
    f.write("second\n");
    f.commit();
  }
  CHECK(read_file(file) == "second\n");
  // a folder, a FIFO, a symbolic link (to a regular file, even): refused, untouched
  const std::string fifo = (dir / "fifo").string(), link = (dir / "link").string(), sub = (dir / "sub").string();
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  fs::create_symlink(file, link);
  fs::create_directory(sub);
  for (const std::string& target : {fifo, link, sub}) {
    INFO(target);
    CHECK_THROWS_AS(write_file_atomic(target, "x"), FileError);
    CHECK_THROWS_WITH(write_file_atomic(target, "x"), Catch::Contains("not a regular file"));
  }
  CHECK(fs::is_fifo(fifo));
  CHECK(fs::is_symlink(link));
  CHECK(read_file(file) == "second\n");
  // a folder that does not exist: FileError naming the path
  CHECK_THROWS_WITH(write_file_atomic((dir / "no" / "such" / "x.txt").string(), "x"), Catch::Contains("no/such/x.txt"));
  CHECK_THROWS_AS(read_file((dir / "absent").string()), FileError);
  fs::remove_all(dir);
}

TEST_CASE("collective checks raise what the writer's check threw, of the same kind", "[architecture]") {
  exec::ThreadExecutor one(1);
  CHECK_THROWS_AS(collective_check(one, [] { throw FileError("out.json: cannot write"); }), FileError);
  CHECK_THROWS_AS(collective_check(one, [] { throw ProblemError("p.toml: discrete.kl: rule"); }), ProblemError);
  CHECK_THROWS_WITH(collective_check(one, [] { throw UsageError("--out: is a directory"); }), "--out: is a directory");
  CHECK_NOTHROW(collective_check(one, [] {}));
}
