// The problem loader: the paper problem loads with its values, every validation rule
// has a failing example whose message names the key and the rule, --set overrides
// pass through the same validation, and a written problem reads back identically.
#include <catch2/catch.hpp>
#include <fstream>
#include <sstream>

#include "src/problem_io.hpp"

using namespace ftstune;

namespace {
const std::string kPaper = std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix.toml";

/// Loads the paper problem with one override and returns the error message ("" if none).
std::string error_of(const std::string& set) {
  try {
    load_problem(kPaper, {set});
  } catch (const ProblemError& e) {
    return e.what();
  }
  return "";
}
std::string error_of_text(const std::string& text) {
  try {
    parse_problem(text, "test.toml");
  } catch (const ProblemError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST_CASE("the paper problem loads with section 8's values", "[problem]") {
  const Problem pb = load_problem(kPaper);
  CHECK(pb.plant.m == 4.0);
  CHECK(pb.plant.g == 9.81);
  CHECK(pb.plant.J(2, 2) == 0.1377);
  CHECK(pb.scenario.dt == 0.01);
  CHECK(pb.scenario.tf == 5.0);
  CHECK(pb.steps() == 500);
  CHECK(pb.scenario.b0 == Vec3d(1, 0, 0));
  CHECK(pb.scenario.study.size() == 3);
  CHECK(pb.scenario.study[2].dt == 0.1);
  CHECK(pb.scenario.study[2].tf == 50.0);
  CHECK(pb.discrete.P == 4.0 * Mat3d::Identity());
  CHECK(pb.discrete.beta == 0.01);
  CHECK(pb.discrete.kappa == 0.009);
  CHECK(pb.discrete.kl == 0.01);
  CHECK(pb.discrete.Gamma == 0.1);
  CHECK(pb.discrete.p == 1.2);
  CHECK(pb.discrete.K == Vec3d(1.5, 1.25, 1.0));
  CHECK(pb.discrete.kp == 1.5);
  CHECK(pb.continuous.Pr == 5.0 * Mat3d::Identity());
  CHECK(pb.continuous.kt == 0.8);
  CHECK(pb.continuous.L == 3.5 * Mat3d::Identity());
  CHECK(pb.continuous.kp == 4.5);
  CHECK(pb.continuous.kr == 0.04);
  CHECK(pb.scenario.reference.kind == TrajectoryKind::helix);
  const auto r = pb.scenario.reference.at(0.5);
  CHECK(r.b(0) == Approx(0.4 * std::sin(M_PI * 0.5)));
  CHECK(r.b(1) == Approx(0.6 * std::cos(M_PI * 0.5)).margin(1e-15));
  CHECK(r.b(2) == Approx(0.2));
  CHECK(pb.options.thrust == ThrustMode::norm);
  CHECK(pb.options.desired_attitude == DesiredAttitudeMode::predictive);
  CHECK(pb.options.coupling == Coupling::underactuated);
}

TEST_CASE("overrides (--set): numbers, bare strings, matrices, new tables", "[problem]") {
  const Problem pb = load_problem(kPaper, {"discrete.kl=1.0", "options.coupling=fully_actuated",
                                           "discrete.P=[1, 2, 3]", "continuous.L=[[4,0,0],[0,4,0],[0,0,4]]",
                                           "disturbance.torque.kind=constant",
                                           "disturbance.torque.vector=[0.1,0,0]", "scenario.dt=0.02"});
  CHECK(pb.discrete.kl == 1.0);
  CHECK(pb.options.coupling == Coupling::fully_actuated);
  CHECK(pb.discrete.P == Mat3d(Vec3d(1, 2, 3).asDiagonal()));
  CHECK(pb.continuous.L == 4.0 * Mat3d::Identity());
  CHECK(pb.disturbance.torque.kind == DisturbanceKind::constant);
  CHECK(pb.disturbance.torque.vector == Vec3d(0.1, 0, 0));
  CHECK(pb.steps() == 250);
}

TEST_CASE("every validation rule has a failing example naming the key and the rule", "[problem]") {
  struct Case {
    std::string set, key, rule;
  };
  const std::vector<Case> cases = {
      {"plant.m=0", "plant.m", "> 0"},
      {"plant.m=-4", "plant.m", "> 0"},
      {"plant.g=-9.81", "plant.g", ">= 0"},
      {"plant.J=[0.1, -0.2, 0.3]", "plant.J", "positive definite"},
      {"plant.J=[[0.1,0.01,0],[0,0.1,0],[0,0,0.1]]", "plant.J", "symmetric"},
      {"plant.J=[1,2]", "plant.J", "3 rows"},
      {"scenario.dt=0", "scenario.dt", "must be > 0"},
      {"scenario.dt=-0.01", "scenario.dt", "must be > 0"},
      {"scenario.dt=1e-300", "scenario.tf", "exceeds scenario.max_steps"},
      {"scenario.max_steps=0", "scenario.max_steps", "integer >= 1"},
      {"scenario.study=[[1e-9, 1e6]]", "scenario.study", "exceeds scenario.max_steps"},
      {"scenario.b0=[1, nan, 0]", "scenario.b0", "must be finite"},
      {"trajectory.radius=[0.4, nan]", "trajectory.radius", "must be finite (got nan)"},
      {"options.max_position_error=inf", "options.max_position_error", "must be finite"},
      {"scenario.tf=0.001", "scenario.tf", "tf must be >= dt"},
      {"scenario.tf=5.005", "scenario.tf", "whole number of steps"},
      {"scenario.R0=[[1,0,0],[0,1,0],[0,0.5,1]]", "scenario.R0", "rotation matrix"},
      {"scenario.R0=[1,1,-1]", "scenario.R0", "rotation matrix"},
      {"scenario.b0=[1,0]", "scenario.b0", "list of 3 numbers"},
      {"scenario.v0=\"fast\"", "scenario.v0", "list of 3 numbers"},
      {"scenario.trajectory=spiral", "scenario.trajectory", "one of"},
      {"trajectory.normal=[0,0,0]", "trajectory.normal", "applies only with scenario.trajectory = \"circle\""},
      {"scenario.study=[[0.01]]", "scenario.study", "pair"},
      {"scenario.study=[[0.01, 0.001]]", "scenario.study", "tf must be >= dt"},
      {"scenario.study=[]", "scenario.study", "non-empty"},
      {"trajectory.radius=[1,2,3]", "trajectory.radius", "[r_x, r_y]"},
      {"trajectory.point=[0,0,0]", "trajectory.point", "unknown key"},
      {"options.thrust=full", "options.thrust", "one of"},
      {"options.desired_attitude=magic", "options.desired_attitude", "one of"},
      {"options.coupling=over", "options.coupling", "one of"},
      {"options.continuous_torque=other", "options.continuous_torque", "one of"},
      {"options.desired_rates=forward", "options.desired_rates", "one of"},
      {"options.heading=[0,0,0]", "options.heading", "non-zero"},
      {"options.max_position_error=0", "options.max_position_error", "> 0"},
      {"options.max_angular_velocity=-1", "options.max_angular_velocity", "> 0"},
      {"discrete.p=1", "discrete.p", "1 < p < 2"},
      {"discrete.p=2", "discrete.p", "1 < p < 2"},
      {"discrete.p=2.5", "discrete.p", "1 < p < 2"},
      {"discrete.P=[1,-1,1]", "discrete.P", "positive definite"},
      {"discrete.beta=0", "discrete.beta", "> 0"},
      {"discrete.kappa=-0.1", "discrete.kappa", "> 0"},
      {"discrete.kl=0", "discrete.kl", "0 < kl <= 1"},
      {"discrete.kl=1.5", "discrete.kl", "0 < kl <= 1"},
      {"discrete.Gamma=0", "discrete.Gamma", "> 0"},
      {"discrete.K=[1.0, 1.25, 1.5]", "discrete.K", "k1 > k2 > k3 >= 1"},
      {"discrete.K=[1.5, 1.5, 1.0]", "discrete.K", "k1 > k2 > k3 >= 1"},
      {"discrete.K=[1.5, 1.25, 0.5]", "discrete.K", "k1 > k2 > k3 >= 1"},
      {"discrete.K=[[1.5,0.1,0],[0.1,1.25,0],[0,0,1]]", "discrete.K", "diagonal"},
      {"discrete.kp=1", "discrete.kp", "> 1"},
      {"discrete.kl=\"big\"", "discrete.kl", "must be a number"},
      {"continuous.p=0.5", "continuous.p", "1 < p < 2"},
      {"continuous.Pr=[[1,2,0],[2,1,0],[0,0,1]]", "continuous.Pr", "positive definite"},
      {"continuous.kt=0", "continuous.kt", "> 0"},
      {"continuous.L=[1,1,0]", "continuous.L", "positive definite"},
      {"continuous.L=0.05", "continuous.L", "L - J must be positive semidefinite"},
      {"continuous.kp=0.5", "continuous.kp", "> 1"},
      {"continuous.kr=0", "continuous.kr", "> 0"},
      {"continuous.K=[1, 2, 3]", "continuous.K", "k1 > k2 > k3 >= 1"},
      {"continuous.gain=3", "continuous.gain", "unknown key"},
      {"disturbance.torque.kind=storm", "disturbance.torque.kind", "one of"},
      {"disturbance.torque.bound=-1", "disturbance.torque.bound", ">= 0"},
      {"disturbance.force.seed=-3", "disturbance.force.seed", "non-negative integer"},
      {"disturbance.force.seed=1.5", "disturbance.force.seed", "non-negative integer"},
      {"disturbance.force.amplitude=1", "disturbance.force.amplitude", "unknown key"},
      {"disturbance.wind=1", "disturbance.wind", "unknown key"},
      {"plant.mass=4", "plant.mass", "unknown key"},
      {"solver.rtol=1e-10", "solver", "unknown section"},
      {"noequals", "noequals", "section.key=value"},
      {"kl=1", "kl", "section.key"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of(c.set);
    INFO("--set " << c.set << " -> \"" << msg << "\"");
    CHECK_FALSE(msg.empty());
    CHECK(msg.find(c.key) != std::string::npos);
    CHECK(msg.find(c.rule) != std::string::npos);
    CHECK(msg.find("paper-helix.toml") != std::string::npos);
  }
}

TEST_CASE("malformed files give a located error", "[problem]") {
  const std::string msg = error_of_text("[plant]\nm = = 4\n");
  CHECK(msg.find("test.toml:2") != std::string::npos);
  CHECK(msg.find("malformed TOML") != std::string::npos);
  CHECK(error_of_text("plant = 3\n").find("must be a table") != std::string::npos);
  CHECK(error_of_text("[options]\nthrust = 3\n").find("options.thrust") != std::string::npos);
  try {
    load_problem("/nonexistent/problem.toml");
    FAIL("no error for a missing file");
  } catch (const ProblemError& e) {
    CHECK(std::string(e.what()).find("cannot open") != std::string::npos);
  }
}

TEST_CASE("a written problem reads back to the same values", "[problem]") {
  const Problem a = load_problem(kPaper, {"disturbance.torque.kind=random", "disturbance.torque.bound=0.2",
                                          "disturbance.torque.seed=77", "discrete.P=[[2,0.1,0],[0.1,3,0],[0,0,4]]",
                                          "options.thrust=projection"});
  const std::string text = problem_to_toml(a, {"written by a test"});
  const Problem b = parse_problem(text, "roundtrip.toml");
  CHECK(b.plant.J == a.plant.J);
  CHECK(b.discrete.P == a.discrete.P);
  CHECK(b.discrete.K == a.discrete.K);
  CHECK(b.discrete.p == a.discrete.p);
  CHECK(b.continuous.L == a.continuous.L);
  CHECK(b.scenario.reference.omega == a.scenario.reference.omega);
  CHECK(b.scenario.study.size() == a.scenario.study.size());
  CHECK(b.options.thrust == ThrustMode::projection);
  CHECK(b.disturbance.torque.kind == DisturbanceKind::random);
  CHECK(b.disturbance.torque.seed == 77);
  CHECK(b.disturbance.torque.bound == 0.2);
  CHECK(problem_to_toml(b) == problem_to_toml(a));
}
