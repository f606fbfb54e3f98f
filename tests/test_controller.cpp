// The controller as a library (embed/, include/ftstune/controller.hpp): the caller's reference
// window gives the rollout's f and tau bit for bit; steps in order (out-of-order steps refused,
// k = 0 restarts, a failed step leaves the memory as it was); the horizon; bad states, windows,
// files and gains refused naming the field; a controller from gains equals one from a file; a
// successful step allocates nothing. (Replays of simulate's files: tests/embed_replay_test.sh.)
#include <catch2/catch.hpp>
#include <cmath>
#include <cstring>
#include <limits>

#include "cli/alloc_counter.hpp"
#include "cli/problem_file.hpp"
#include "embed/controller_internal.hpp"
#include "include/ftstune/controller.h"
#include "src/rollout.hpp"
#include "src/schema.hpp"
#include "tests/test_util.hpp"

using namespace ftstune;
namespace em = ftstune::embed;
using ftstune::test::problem_path;

namespace {

em::State state_of(const StepRecord<double>& r) {
  em::State x;
  for (int i = 0; i < 3; ++i) {
    x.b[i] = r.b(i);
    x.v[i] = r.v(i);
    x.Omega[i] = r.Omega(i);
    for (int j = 0; j < 3; ++j) x.R[3 * i + j] = r.R(i, j);
  }
  return x;
}

/// The window of step k from the rollout's own reference samples.
em::ReferenceWindow window_of(const RolloutWorkspace<double>& ws, const Problem& pb, long k, bool heading) {
  em::ReferenceWindow w;
  for (int i = 0; i < 5; ++i) {
    const ReferenceSample& r = ws.ref[static_cast<size_t>(k + i)];
    for (int d = 0; d < 3; ++d) {
      w.b[i][d] = r.b(d);
      if (i < 3) {
        w.v[i][d] = r.v(d);
        w.a[i][d] = r.a(d);
        w.heading[i][d] = heading_at(r, pb.options.heading)(d);
      }
    }
  }
  w.has_heading = heading;
  return w;
}

bool same_bits(const em::Command& u, const StepRecord<double>& r) {
  const double got[4] = {u.f, u.tau[0], u.tau[1], u.tau[2]};
  const double want[4] = {r.f, r.tau(0), r.tau(1), r.tau(2)};
  return std::memcmp(got, want, sizeof got) == 0;
}

struct Flight {
  Problem pb;
  RolloutWorkspace<double> ws;
  RolloutResult res;
  explicit Flight(const std::string& file, std::vector<std::string> sets = {}, Scheme scheme = Scheme::discrete)
      : Flight(load_problem_file(problem_path(file), sets).problem, scheme) {}
  Flight(Problem p, Scheme scheme) : pb(std::move(p)) {
    ws.prepare(pb);
    res = rollout(pb, scheme, ws);
  }
};

/// The paper's vehicle and default gains hovering at the origin from b0.
Problem hover(const std::string& b0, double tf) {
  const std::string text = "[plant]\nm = 4.0\nJ = [0.0820, 0.0845, 0.1377]\n[scenario]\ntrajectory = \"hover\"\ndt = 0.01\ntf = " +
                           std::to_string(tf) + "\nb0 = " + b0 + "\n";
  return read_problem_file(ProblemDocument::parse(text, "hover", {})).problem;
}

}  // namespace

TEST_CASE("controller: the caller's reference window reproduces the rollout bit for bit", "[embed]") {
  // (the paper's helix turning its heading at 0.3 rad/s: the last)
  for (const std::string name : {"paper-helix.toml", "quad-1kg-lemniscate.toml", "waypoints-survey.toml", "yawing"})
    for (const char* mode : {"predictive", "lagged"})
      for (const bool heading : {true, false}) {
        INFO(name << ", " << mode << " desired attitude, heading vectors " << heading);
        const std::string file = name == "yawing" ? "paper-helix.toml" : name;
        std::vector<std::string> sets{std::string("options.desired_attitude=") + mode};
        if (file == "paper-helix.toml") sets.push_back("scenario.tf=2");
        if (name == "yawing") sets.push_back("trajectory.yaw_rate=0.3");
        Flight fl(file, sets);
        REQUIRE(fl.res.status.ok());
        em::Controller c = em::controller_for(fl.pb, em::Scheme::discrete);
        long same = 0;
        for (long k = 0; k < fl.res.rows; ++k) {
          em::Command u;
          REQUIRE(c.step(k, state_of(fl.ws.rows[k]), window_of(fl.ws, fl.pb, k, heading), u) == em::StepStatus::ok);
          same += same_bits(u, fl.ws.rows[k]);
        }
        // without heading vectors a mission that turns its heading away from options.heading
        // loses it: then the torques differ
        bool turns = false;
        for (long k = 0; k < fl.res.rows; ++k)
          turns = turns || heading_at(fl.ws.ref[k], fl.pb.options.heading) != fl.pb.options.heading;
        const bool yawing = !heading && turns;
        if (yawing) CHECK(same < fl.res.rows);
        else CHECK(same == fl.res.rows);
      }
}

TEST_CASE("controller: steps in order, k = 0 restarts, a failed step changes nothing", "[embed]") {
  Flight fl("paper-helix.toml", {"options.desired_attitude=lagged", "scenario.tf=0.2"});
  em::Controller c = em::controller_for(fl.pb, em::Scheme::discrete);
  em::Command u;
  CHECK(c.step(3, state_of(fl.ws.rows[3]), u) == em::StepStatus::order);
  CHECK(std::string(c.error()).find("the first is k = 0") != std::string::npos);
  CHECK(c.step(-1, state_of(fl.ws.rows[0]), u) == em::StepStatus::order);
  for (long k = 0; k < 5; ++k) REQUIRE(c.step(k, state_of(fl.ws.rows[k]), u) == em::StepStatus::ok);
  CHECK(c.diagnostics().k == 4);
  CHECK(c.step(7, state_of(fl.ws.rows[7]), u) == em::StepStatus::order);
  CHECK(std::string(c.error()).find("the next is 5") != std::string::npos);
  CHECK(c.step(4, state_of(fl.ws.rows[4]), u) == em::StepStatus::order);  // no repeat either
  // a bad measurement at step 5 fails and leaves the (lagged) memory as it was: step 5 again
  // with the true state continues the rollout bit for bit
  em::State bad = state_of(fl.ws.rows[5]);
  bad.R[0] = 1.1;
  CHECK(c.step(5, bad, u) == em::StepStatus::state);
  CHECK(std::string(c.error()).find("state.R is not a rotation") != std::string::npos);
  bad = state_of(fl.ws.rows[5]);
  bad.v[1] = std::numeric_limits<double>::quiet_NaN();
  CHECK(c.step(5, bad, u) == em::StepStatus::state);
  CHECK(std::string(c.error()).find("state.v[1] is not finite") != std::string::npos);
  CHECK(c.diagnostics().k == 4);
  for (long k = 5; k < fl.res.rows; ++k) {
    REQUIRE(c.step(k, state_of(fl.ws.rows[k]), u) == em::StepStatus::ok);
    CHECK(same_bits(u, fl.ws.rows[k]));
  }
  // the horizon: N = 20 steps
  CHECK(c.steps() == 20);
  CHECK(c.step(fl.res.rows, state_of(fl.ws.rows[20]), u) == em::StepStatus::horizon);
  CHECK(std::string(c.error()).find("past the problem's horizon N = 20") != std::string::npos);
  // k = 0 restarts: the same flight again, bit for bit
  for (long k = 0; k < fl.res.rows; ++k) {
    REQUIRE(c.step(k, state_of(fl.ws.rows[k]), u) == em::StepStatus::ok);
    CHECK(same_bits(u, fl.ws.rows[k]));
  }
  c.reset();
  CHECK(c.step(1, state_of(fl.ws.rows[1]), u) == em::StepStatus::order);
}

TEST_CASE("controller: in the lagged mode a skipped step changes the command (why the order rule)", "[embed]") {
  // b skips step 1: its step "1" is step 2's state and window on step 0's memory; a ran every
  // step. Their commands for step 2 differ: the memory of step 1 enters the law (Ω_d).
  Flight fl("paper-helix.toml", {"options.desired_attitude=lagged", "scenario.tf=0.1"});
  em::Controller a = em::controller_for(fl.pb, em::Scheme::discrete);
  em::Controller b = em::controller_for(fl.pb, em::Scheme::discrete);
  em::Command u, w;
  for (long k = 0; k <= 2; ++k)
    REQUIRE(a.step(k, state_of(fl.ws.rows[k]), window_of(fl.ws, fl.pb, k, false), u) == em::StepStatus::ok);
  CHECK(same_bits(u, fl.ws.rows[2]));
  REQUIRE(b.step(0, state_of(fl.ws.rows[0]), window_of(fl.ws, fl.pb, 0, false), w) == em::StepStatus::ok);
  REQUIRE(b.step(1, state_of(fl.ws.rows[2]), window_of(fl.ws, fl.pb, 2, false), w) == em::StepStatus::ok);
  CHECK(u.f == w.f);      // the position law has no memory
  CHECK(u.tau != w.tau);  // the attitude law's Ω_d does
}

TEST_CASE("controller: the window and the law's failures are reported, never NaN", "[embed]") {
  Flight fl("paper-helix.toml", {"scenario.tf=0.1"});
  em::Controller c = em::controller_for(fl.pb, em::Scheme::discrete);
  em::Command u;
  u.f = 12345;
  em::ReferenceWindow w = window_of(fl.ws, fl.pb, 0, true);
  w.b[4][2] = std::numeric_limits<double>::infinity();
  CHECK(c.step(0, state_of(fl.ws.rows[0]), w, u) == em::StepStatus::reference);
  CHECK(std::string(c.error()).find("reference.b[4]") != std::string::npos);
  w = window_of(fl.ws, fl.pb, 0, true);
  w.heading[1] = {0, 0, 0};
  CHECK(c.step(0, state_of(fl.ws.rows[0]), w, u) == em::StepStatus::reference);
  CHECK(std::string(c.error()).find("reference.heading[1]") != std::string::npos);
  // hovering at rest on the point, the thrust axis is e3 exactly: a heading along it leaves the
  // desired attitude undefined
  Flight still(hover("[0.0, 0.0, 0.0]", 0.1), Scheme::discrete);
  REQUIRE(still.res.status.ok());
  REQUIRE(still.ws.rows[0].phi(0) == 0.0);
  REQUIRE(still.ws.rows[0].phi(1) == 0.0);
  em::Controller h = em::controller_for(still.pb, em::Scheme::discrete);
  w = window_of(still.ws, still.pb, 0, true);
  for (auto& e : w.heading) e = {0, 0, 1};
  CHECK(h.step(0, state_of(still.ws.rows[0]), w, u) == em::StepStatus::law);
  CHECK(std::string(h.error()).find("desired attitude undefined") != std::string::npos);
  // a state far outside anything the law can handle: an error, not a NaN command
  em::State x = state_of(fl.ws.rows[0]);
  x.v = {1e300, -1e300, 1e300};
  const em::StepStatus s = c.step(0, x, u);
  CHECK(s != em::StepStatus::ok);
  CHECK(u.f == 12345);  // untouched on failure
}

TEST_CASE("controller: a failed step after a window step leaves the memory as it was", "[embed]") {
  // step 0 on a caller's window, step 1 on the problem's reference fails (an overflow), the
  // retry of step 1 equals step 1 without the failed attempt (no memo entry of the window serves)
  Flight fl("paper-helix.toml", {"scenario.tf=0.1"});
  em::ReferenceWindow w;
  for (auto& b : w.b) b = {1, 0, 0};
  em::Command u, v;
  em::Controller a = em::controller_for(fl.pb, em::Scheme::discrete);
  em::Controller b = em::controller_for(fl.pb, em::Scheme::discrete);
  const em::State x0 = state_of(fl.ws.rows[0]), x1 = state_of(fl.ws.rows[1]);
  REQUIRE(a.step(0, x0, w, u) == em::StepStatus::ok);
  REQUIRE(b.step(0, x0, w, v) == em::StepStatus::ok);
  em::State wild = x1;
  wild.Omega = {1e155, 0, 0};
  const em::StepStatus s = a.step(1, wild, u);
  CHECK(s == em::StepStatus::not_finite);  // an overflow is reported as one, not as a singular law
  INFO(a.error());
  CHECK(std::string(a.error()).find("not finite") != std::string::npos);
  REQUIRE(a.step(1, x1, u) == em::StepStatus::ok);
  REQUIRE(b.step(1, x1, v) == em::StepStatus::ok);
  CHECK(u.f == v.f);
  CHECK(u.tau == v.tau);
  CHECK(a.diagnostics().bd == b.diagnostics().bd);
}

TEST_CASE("controller: a moved-from controller refuses to step", "[embed]") {
  Flight fl("paper-helix.toml", {"scenario.tf=0.1"});
  em::Controller a = em::controller_for(fl.pb, em::Scheme::discrete);
  em::Controller b(std::move(a));
  em::Command u;
  CHECK(a.step(0, state_of(fl.ws.rows[0]), u) == em::StepStatus::argument);  // NOLINT(bugprone-use-after-move)
  CHECK(std::string(a.error()).find("moved from") != std::string::npos);
  CHECK(a.steps() == 0);
  CHECK(b.step(0, state_of(fl.ws.rows[0]), u) == em::StepStatus::ok);
  CHECK(same_bits(u, fl.ws.rows[0]));
}

TEST_CASE("controller: a successful step allocates nothing", "[embed]") {
  Flight fl("paper-helix.toml", {"scenario.tf=0.5"});
  em::Controller c = em::controller_for(fl.pb, em::Scheme::discrete);
  em::Command u;
  std::vector<em::State> xs;
  std::vector<em::ReferenceWindow> ws;
  for (long k = 0; k < fl.res.rows; ++k) {
    xs.push_back(state_of(fl.ws.rows[k]));
    ws.push_back(window_of(fl.ws, fl.pb, k, false));
  }
  const std::uint64_t before = heap_allocations();
  for (long k = 0; k < fl.res.rows; ++k) REQUIRE(c.step(k, xs[k], u) == em::StepStatus::ok);
  for (long k = 0; k < fl.res.rows; ++k) REQUIRE(c.step(k, xs[k], ws[k], u) == em::StepStatus::ok);
  CHECK(heap_allocations() == before);
  // (the counter counts: a vector's growth is seen)
  std::vector<int> grow(100);
  CHECK(heap_allocations() > before);
}

TEST_CASE("controller: from a vehicle and gains, as from the same problem file", "[embed]") {
  // the paper's vehicle and gains, hovering at the origin: the file's controller and the
  // gains' (with the window of the hover) command the same bits
  Flight fl(hover("[0.3, -0.2, 0.1]", 0.3), Scheme::discrete);
  REQUIRE(fl.res.status.ok());
  em::Vehicle v;
  v.m = fl.pb.plant.m;
  v.g = fl.pb.plant.g;
  for (int i = 0; i < 9; ++i) v.J[i] = fl.pb.plant.J(i / 3, i % 3);
  em::DiscreteGains g;
  g.p = fl.pb.discrete.p;
  g.beta = fl.pb.discrete.beta;
  g.kappa = fl.pb.discrete.kappa;
  g.kl = fl.pb.discrete.kl;
  g.Gamma = fl.pb.discrete.Gamma;
  g.kp = fl.pb.discrete.kp;
  for (int i = 0; i < 9; ++i) g.P[i] = fl.pb.discrete.P(i / 3, i % 3);
  for (int i = 0; i < 3; ++i) g.K[i] = fl.pb.discrete.K(i);
  em::Controller c(v, g, fl.pb.scenario.dt);
  CHECK(c.steps() == 0);
  em::Command u;
  CHECK(c.step(0, state_of(fl.ws.rows[0]), u) == em::StepStatus::horizon);  // no reference of its own
  for (long k = 0; k < fl.res.rows; ++k) {
    REQUIRE(c.step(k, state_of(fl.ws.rows[k]), window_of(fl.ws, fl.pb, k, false), u) == em::StepStatus::ok);
    CHECK(same_bits(u, fl.ws.rows[k]));
  }
  // bad gains and vehicles are refused naming the key and the rule
  em::DiscreteGains bad = g;
  bad.kl = 2;
  CHECK_THROWS_WITH(em::Controller(v, bad, 0.01), Catch::Contains("discrete.kl"));
  bad = g;
  bad.p = 2.5;
  CHECK_THROWS_WITH(em::Controller(v, bad, 0.01), Catch::Contains("discrete.p"));
  em::Vehicle heavy = v;
  heavy.J = {1, 0, 0, 0, -1, 0, 0, 0, 1};
  CHECK_THROWS_WITH(em::Controller(heavy, g, 0.01), Catch::Contains("plant.J"));
  CHECK_THROWS_WITH(em::Controller(v, g, -0.01), Catch::Contains("scenario.dt"));
  CHECK_THROWS_WITH(em::Controller(v, g, std::nan("")), Catch::Contains("scenario.dt"));
}

TEST_CASE("controller: problem files refused as the CLI refuses them, the C ABI's errors", "[embed]") {
  CHECK_THROWS_WITH(em::Controller("no/such/problem.toml"), Catch::Contains("cannot open the problem file"));
  CHECK_THROWS_WITH(em::Controller(problem_path("paper-helix.toml"), {"discrete.kl=3"}), Catch::Contains("discrete.kl"));
  char err[256] = "unchanged";
  CHECK(ftstune_controller_open("no/such/problem.toml", err, sizeof err) == nullptr);
  CHECK(std::string(err).find("cannot open the problem file") != std::string::npos);
  CHECK(ftstune_controller_open(nullptr, err, sizeof err) == nullptr);
  CHECK(std::string(err) == "problem_path is NULL");
  CHECK(ftstune_controller_open("no/such/problem.toml", nullptr, 0) == nullptr);  // no buffer: no crash
  char tiny[8];
  CHECK(ftstune_controller_open("no/such/problem.toml", tiny, sizeof tiny) == nullptr);
  CHECK(std::strlen(tiny) == 7);  // truncated, terminated
  ftstune_controller* c = ftstune_controller_open(problem_path("paper-helix.toml").c_str(), err, sizeof err);
  REQUIRE(c != nullptr);
  CHECK(ftstune_controller_steps(c) == 500);
  CHECK(ftstune_controller_dt(c) == 0.01);
  ftstune_diagnostics d;
  CHECK(ftstune_controller_diagnostics(c, &d) == FTSTUNE_ERROR_ARGUMENT);  // no step yet
  double state[18] = {1, 0, 0, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0}, f = -1, tau[3];
  CHECK(ftstune_controller_step(c, 0, nullptr, &f, tau) == FTSTUNE_ERROR_ARGUMENT);
  CHECK(std::string(ftstune_controller_error(c)) == "state is NULL");
  CHECK(ftstune_controller_step(c, 1, state, &f, tau) == FTSTUNE_ERROR_ORDER);
  CHECK(ftstune_controller_step(c, 0, state, &f, tau) == FTSTUNE_OK);
  CHECK(std::string(ftstune_controller_error(c)).empty());
  CHECK(f > 0);
  REQUIRE(ftstune_controller_diagnostics(c, &d) == FTSTUNE_OK);
  CHECK(d.k == 0);
  CHECK(d.V_pos > 0);
  state[6] = 2;  // R_11
  CHECK(ftstune_controller_step(c, 1, state, &f, tau) == FTSTUNE_ERROR_STATE);
  CHECK(ftstune_controller_step_reference(c, 1, state, nullptr, &f, tau) == FTSTUNE_ERROR_ARGUMENT);
  CHECK(ftstune_controller_step(nullptr, 0, state, &f, tau) == FTSTUNE_ERROR_ARGUMENT);
  CHECK(std::string(ftstune_controller_error(nullptr)) == "the controller is NULL");
  ftstune_controller_close(c);
  ftstune_controller_close(nullptr);
  // open_with: overrides and the scheme
  const char* sets[] = {"scenario.tf=0.5", "discrete.kl=0.5"};
  c = ftstune_controller_open_with(problem_path("paper-helix.toml").c_str(), sets, 2, FTSTUNE_SCHEME_CONTINUOUS, err,
                                   sizeof err);
  REQUIRE(c != nullptr);
  CHECK(ftstune_controller_steps(c) == 50);
  {
    Flight ct("paper-helix.toml", {"scenario.tf=0.5", "discrete.kl=0.5"}, Scheme::continuous);
    double x[18], f2, t2[3];
    const StepRecord<double>& r = ct.ws.rows[0];
    for (int i = 0; i < 3; ++i) {
      x[i] = r.b(i);
      x[3 + i] = r.v(i);
      x[15 + i] = r.Omega(i);
      for (int j = 0; j < 3; ++j) x[6 + 3 * i + j] = r.R(i, j);
    }
    REQUIRE(ftstune_controller_step(c, 0, x, &f2, t2) == FTSTUNE_OK);
    CHECK(f2 == r.f);
    CHECK(t2[0] == r.tau(0));
  }
  ftstune_controller_close(c);
  CHECK(ftstune_controller_open_with(problem_path("paper-helix.toml").c_str(), sets, 2, 7, err, sizeof err) == nullptr);
  CHECK(std::string(err).find("scheme: must be FTSTUNE_SCHEME_DISCRETE (0)") != std::string::npos);
  CHECK(ftstune_controller_open_with(problem_path("paper-helix.toml").c_str(), nullptr, 1, 0, err, sizeof err) == nullptr);
  const char* bad_sets[] = {"discrete.kl=7"};
  CHECK(ftstune_controller_open_with(problem_path("paper-helix.toml").c_str(), bad_sets, 1, 0, err, sizeof err) == nullptr);
  CHECK(std::string(err).find("discrete.kl") != std::string::npos);
  CHECK(std::string(ftstune_version()) == em::version());
}
