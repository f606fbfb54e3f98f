// References (src/reference.hpp, src/min_snap.hpp, src/trajectory_csv.hpp): every kind's
// derivatives against central differences; the min-snap spline through its waypoints, at rest at
// both ends, C⁶ inside and equal to an independent dense solve of the same conditions; a CSV
// twin of waypoints equal bit for bit; bad CSVs refused naming file, line and rule; headings.
#include <catch2/catch.hpp>
#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>

#include <Eigen/Dense>

#include "cli/problem_file.hpp"
#include "src/atomic_file.hpp"
#include "src/plausibility.hpp"
#include "src/problem_io.hpp"
#include "src/rollout.hpp"
#include "src/run_summary.hpp"
#include "src/trajectory_csv.hpp"

using namespace ftstune;

namespace {

std::string temp_path(const std::string& name) {
  return std::string(FTSTUNE_BINARY_DIR) + "/test_reference_" + name;
}
void write(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
}
std::string error_of_text(const std::string& text, const std::string& name = "test.toml") {
  try {
    parse_problem(text, name);
  } catch (const ProblemError& e) {
    return e.what();
  }
  return "";
}

/// d^k/dt^k of a sample as a vector: k = 0..4.
Vec3d derivative(const ReferenceSample& r, int k) {
  switch (k) {
    case 0: return r.b;
    case 1: return r.v;
    case 2: return r.a;
    case 3: return r.j;
    default: return r.s;
  }
}

/// Each derivative of `ref` matches the central difference of the one before, at `ts`.
void check_derivatives(const Reference& ref, const std::vector<double>& ts, double scale) {
  const double h = 1e-5;
  for (double t : ts)
    for (int k = 0; k < 4; ++k) {
      const Vec3d fd = (derivative(ref.at(t + h), k) - derivative(ref.at(t - h), k)) / (2 * h);
      const Vec3d exact = derivative(ref.at(t), k + 1);
      INFO("kind " << to_string(ref.kind) << ", t = " << t << ", derivative " << k + 1);
      CHECK((fd - exact).norm() <= 1e-6 * scale * (1 + exact.norm()));
    }
}

const char* kWaypoints =
    "[scenario]\ntrajectory = \"waypoints\"\ndt = 0.01\ntf = 12\nb0 = [0.1, -0.1, 0.05]\n"
    "[trajectory]\nwaypoints = [[0, 0, 0], [2, 0, -1], [2, 2, -1.5], [0, 2, -1], [-1, 1, -0.5], [0, 0, 0]]\n"
    "times = [0, 2.5, 4.5, 6.25, 8, 10.5]\n";

/// An independent solve of the spline's conditions: global-time monomials (t − t_i)^m on each
/// piece, a dense matrix, Householder QR.
Eigen::MatrixXd dense_coefficients(const std::vector<double>& t, const std::vector<double>& x) {
  const int n = static_cast<int>(t.size()) - 1, N = 8 * n;
  Eigen::MatrixXd A = Eigen::MatrixXd::Zero(N, N);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(N);
  auto d = [](int m, int k, double s) {  // d^k/ds^k s^m
    if (m < k) return 0.0;
    double f = 1;
    for (int j = 0; j < k; ++j) f *= m - j;
    return f * std::pow(s, m - k);
  };
  int row = 0;
  for (int i = 0; i < n; ++i) {
    const double h = t[i + 1] - t[i];
    for (int m = 0; m < 8; ++m) A(row, 8 * i + m) = d(m, 0, 0.0);
    b(row++) = x[i];
    for (int m = 0; m < 8; ++m) A(row, 8 * i + m) = d(m, 0, h);
    b(row++) = x[i + 1];
  }
  for (int k = 1; k <= 3; ++k) {
    for (int m = 0; m < 8; ++m) A(row, m) = d(m, k, 0.0);
    ++row;
    for (int m = 0; m < 8; ++m) A(row, 8 * (n - 1) + m) = d(m, k, t[n] - t[n - 1]);
    ++row;
  }
  for (int i = 0; i + 1 < n; ++i)
    for (int k = 1; k <= 6; ++k) {
      for (int m = 0; m < 8; ++m) {
        A(row, 8 * i + m) = d(m, k, t[i + 1] - t[i]);
        A(row, 8 * (i + 1) + m) = -d(m, k, 0.0);
      }
      ++row;
    }
  REQUIRE(row == N);
  return A.colPivHouseholderQr().solve(b);
}

/// d^k/dt^k of piece i of coordinate d at local τ, from the spline's coefficients (any k ≤ 7).
double piece_derivative(const MinSnapSpline& s, long i, int d, int k, double tau) {
  const double h = s.times()[i + 1] - s.times()[i];
  double v = 0;
  for (int m = k; m <= 7; ++m) {
    double f = 1;
    for (int j = 0; j < k; ++j) f *= m - j;
    v += s.coefficient(i, d, m) * f * std::pow(tau, m - k);
  }
  return v / std::pow(h, k);
}

}  // namespace

TEST_CASE("every reference kind's derivatives are the central differences of the one before", "[reference]") {
  const std::vector<double> ts = {0.13, 0.9, 1.7, 3.3};
  Reference helix;
  helix.center = Vec3d(0.1, -0.2, 0.3);
  check_derivatives(helix, ts, 10);
  Reference circle;
  circle.kind = TrajectoryKind::circle;
  circle.center = Vec3d(1, 2, -3);
  circle.circle_radius = 1.5;
  circle.omega = 1.3;
  circle.normal = Vec3d(0.3, -0.4, 1.0);
  check_derivatives(circle, ts, 10);
  // the circle lies in its plane at its radius
  const auto [u, w] = circle.circle_basis();
  for (double t : ts) {
    const Vec3d rel = circle.at(t).b - circle.center;
    CHECK(std::abs(rel.dot(circle.normal.normalized())) < 1e-14);
    CHECK(rel.norm() == Approx(1.5).epsilon(1e-14));
  }
  CHECK(std::abs(u.dot(w)) < 1e-15);
  Reference lem;
  lem.kind = TrajectoryKind::lemniscate;
  lem.center = Vec3d(0, 0, -2);
  lem.lemniscate_a = 2;
  lem.omega = 0.8;
  lem.lemniscate_climb = -0.1;
  check_derivatives(lem, ts, 10);
  // the figure-eight: b_d = center + [a sin wt, (a/2) sin 2wt, climb t]
  CHECK((lem.at(1.0).b - Vec3d(2 * std::sin(0.8), std::sin(1.6), -2 - 0.1)).norm() < 1e-15);
  const Problem pb = parse_problem(kWaypoints, "waypoints.toml");
  check_derivatives(pb.scenario.reference, {0.4, 2.2, 3.0, 5.1, 7.7, 9.9}, 10);
}

TEST_CASE("the min-snap spline passes its waypoints at their times, rests at both ends and is C6 inside",
          "[reference]") {
  const Problem pb = parse_problem(kWaypoints, "waypoints.toml");
  const Reference& r = pb.scenario.reference;
  REQUIRE(r.path);
  const MinSnapSpline& s = *r.path;
  REQUIRE(s.pieces() == 5);
  for (size_t i = 0; i < r.waypoints.size(); ++i) CHECK((r.at(r.times[i]).b - r.waypoints[i]).norm() < 1e-12);
  for (int d = 0; d < 3; ++d) {
    for (int k = 1; k <= 3; ++k) {
      CHECK(std::abs(piece_derivative(s, 0, d, k, 0.0)) < 1e-12);
      CHECK(std::abs(piece_derivative(s, s.pieces() - 1, d, k, 1.0)) < 1e-10);
    }
    for (long i = 0; i + 1 < s.pieces(); ++i)
      for (int k = 1; k <= 6; ++k) {
        const double left = piece_derivative(s, i, d, k, 1.0), right = piece_derivative(s, i + 1, d, k, 0.0);
        INFO("interior waypoint " << i + 1 << ", coordinate " << d << ", derivative " << k);
        CHECK(std::abs(left - right) <= 1e-9 * (1 + std::abs(left)));
      }
    // the 7th derivative jumps (a spline of degree 7 that were C⁷ would be one polynomial)
    CHECK(std::abs(piece_derivative(s, 0, d, 7, 1.0) - piece_derivative(s, 1, d, 7, 0.0)) > 1e-6);
  }
  // past the last waypoint it holds, at rest
  const ReferenceSample late = r.at(11.7);
  CHECK((late.b - r.waypoints.back()).norm() == 0.0);
  CHECK(late.v.norm() + late.a.norm() + late.j.norm() + late.s.norm() == 0.0);
  // an independent dense solve of the same conditions in unscaled global monomials
  for (int d = 0; d < 3; ++d) {
    std::vector<double> x;
    for (const Vec3d& p : r.waypoints) x.push_back(p(d));
    const Eigen::MatrixXd c = dense_coefficients(r.times, x);
    for (long i = 0; i < s.pieces(); ++i)
      for (double tau : {0.1, 0.5, 0.77}) {
        const double dt = tau * (r.times[i + 1] - r.times[i]);
        double v = 0;
        for (int m = 7; m >= 0; --m) v = v * dt + c(8 * i + m);
        CHECK(r.at(r.times[i] + dt).b(d) == Approx(v).margin(1e-10));
      }
  }
}

TEST_CASE("waypoints with max_speed: the spline's peak speed is max_speed", "[reference]") {
  std::string text = kWaypoints;
  text.replace(text.find("times = "), text.size() - text.find("times = "), "max_speed = 1.5\n");
  const Problem pb = parse_problem(text + "", "speed.toml");
  const Reference& r = pb.scenario.reference;
  double peak = 0;
  for (double t = 0; t < r.times.back(); t += 1e-3) peak = std::max(peak, r.at(t).v.norm());
  CHECK(peak == Approx(1.5).epsilon(1e-4));
  CHECK(r.times.front() == 0.0);
  // written back with max_speed (not the allocated times), it reads back to the same spline
  const Problem again = parse_problem(problem_to_toml(pb), "again.toml");
  CHECK(again.scenario.reference == r);
}

TEST_CASE("a CSV holding the waypoints and their times gives the same trajectory bit for bit", "[reference]") {
  const Problem wp = parse_problem(kWaypoints, "waypoints.toml");
  const Reference& r = wp.scenario.reference;
  std::string csv = "t,x,y,z\n";
  char line[256];
  for (size_t i = 0; i < r.times.size(); ++i) {
    std::snprintf(line, sizeof line, "%.17g,%.17g,%.17g,%.17g\n", r.times[i], r.waypoints[i](0), r.waypoints[i](1),
                  r.waypoints[i](2));
    csv += line;
  }
  write(temp_path("twin.csv"), csv);
  std::string text = kWaypoints;
  text.replace(text.find("trajectory = \"waypoints\""), 24, "trajectory = \"csv\"");
  text = text.substr(0, text.find("[trajectory]")) + "[trajectory]\nfile = \"test_reference_twin.csv\"\nhold = true\n";
  const Problem pc = parse_problem(text, std::string(FTSTUNE_BINARY_DIR) + "/twin.toml");
  const Reference& c = pc.scenario.reference;
  REQUIRE(c.path);
  CHECK(*c.path == *r.path);
  for (double t = 0; t < 12; t += 0.37) {
    const ReferenceSample a = r.at(t), b = c.at(t);
    CHECK((same_bits(a.b, b.b) && same_bits(a.v, b.v) && same_bits(a.a, b.a) && same_bits(a.j, b.j) &&
           same_bits(a.s, b.s)));
  }
  // and the closed loop on either is the same to the bit
  RolloutWorkspace<double> w1, w2;
  w1.prepare(wp);
  w2.prepare(pc);
  const RolloutResult o1 = rollout(wp, Scheme::discrete, w1), o2 = rollout(pc, Scheme::discrete, w2);
  REQUIRE(o1.rows == o2.rows);
  CHECK(same_bits(w1.rows[o1.rows - 1].b, w2.rows[o2.rows - 1].b));
  CHECK(same_bits(w1.rows[o1.rows - 1].tau, w2.rows[o2.rows - 1].tau));
}

TEST_CASE("bad CSV trajectories are refused naming the file, the line and the rule", "[reference]") {
  struct Case {
    std::string name, text, rule;
  };
  const std::vector<Case> cases = {
      {"decreasing", "t,x,y,z\n0,0,0,0\n1,1,0,0\n0.5,2,0,0\n", ":4: t must increase strictly (0.5 after 1)"},
      {"equal", "t,x,y,z\n0,0,0,0\n1,1,0,0\n1,2,0,0\n", ":4: t must increase strictly"},
      {"nan", "t,x,y,z\n0,0,0,0\n1,nan,0,0\n", ":3: x must be finite"},
      {"text", "t,x,y,z\n0,0,0,0\n1,one,0,0\n", ":3: x is not a number (got \"one\")"},
      {"one_row", "t,x,y,z\n0,0,0,0\n", "needs at least 2 rows (got 1)"},
      {"empty", "", ":0: is empty"},
      {"header", "time,x,y,z\n0,0,0,0\n1,1,0,0\n", ":1: the header must be t,x,y,z or t,x,y,z,yaw"},
      {"fields", "t,x,y,z\n0,0,0,0\n1,1,0\n", ":3: 3 fields, the header has 4"},
      {"start", "t,x,y,z\n0.5,0,0,0\n1,1,0,0\n", ":2: the first t must be 0 (got 0.5)"},
      {"short", "t,x,y,z\n0,0,0,0\n1,1,0,0\n", "the horizon 5 s runs past the last row (t = 1 s)"},
  };
  for (const Case& c : cases) {
    const std::string csv = temp_path(c.name + ".csv");
    write(csv, c.text);
    const std::string msg = error_of_text("[scenario]\ntrajectory = \"csv\"\n[trajectory]\nfile = \"" + csv + "\"\n");
    INFO(c.name << ": " << msg);
    CHECK(msg.find("trajectory.file") != std::string::npos);
    CHECK(msg.find(csv) != std::string::npos);
    CHECK(msg.find(c.rule) != std::string::npos);
  }
  // the short file is accepted once it holds its last row
  const std::string csv = temp_path("short.csv");
  CHECK(error_of_text("[scenario]\ntrajectory = \"csv\"\n[trajectory]\nfile = \"" + csv + "\"\nhold = true\n").empty());
  // a missing file and one over the size limit
  CHECK(error_of_text("[scenario]\ntrajectory = \"csv\"\n[trajectory]\nfile = \"" + temp_path("none.csv") + "\"\n")
            .find("trajectory.file") != std::string::npos);
  {
    std::ofstream big(temp_path("big.csv"));
    big << "t,x,y,z\n";
    const std::string row(1 << 16, ' ');
    for (size_t n = 0; n * row.size() <= kMaxTrajectoryCsvBytes; ++n) big << row << "\n";
  }
  const std::string msg =
      error_of_text("[scenario]\ntrajectory = \"csv\"\n[trajectory]\nfile = \"" + temp_path("big.csv") + "\"\n");
  CHECK(msg.find("trajectory.file") != std::string::npos);
  CHECK(msg.find("larger than") != std::string::npos);
  std::remove(temp_path("big.csv").c_str());
  // a relative path is taken from the problem file's folder, not the working directory
  write(temp_path("rel.csv"), "t,x,y,z\n0,0,0,0\n10,1,0,0\n");
  CHECK(error_of_text("[scenario]\ntrajectory = \"csv\"\n[trajectory]\nfile = \"test_reference_rel.csv\"\n",
                      std::string(FTSTUNE_BINARY_DIR) + "/p.toml")
            .empty());
}

TEST_CASE("bad waypoints are refused naming the key and the rule", "[reference]") {
  const std::string head = "[scenario]\ntrajectory = \"waypoints\"\n[trajectory]\n";
  struct Case {
    std::string body, key, rule;
  };
  const std::vector<Case> cases = {
      {"waypoints = [[0,0,0],[1,0,0]]\ntimes = [0, 2, 1]\n", "trajectory.times", "must increase strictly"},
      {"waypoints = [[0,0,0],[1,0,0]]\ntimes = [1, 2]\n", "trajectory.times", "the first time must be 0"},
      {"waypoints = [[0,0,0],[1,0,0]]\ntimes = [0, 1, 2]\n", "trajectory.times", "one time per waypoint"},
      {"waypoints = [[0,0,0],[1,0,0]]\n", "trajectory.times", "is required"},
      {"waypoints = [[0,0,0],[1,0,0]]\ntimes = [0, 1]\nmax_speed = 2\n", "trajectory.times", "not both"},
      {"waypoints = [[0,0,0],[0,0,0]]\nmax_speed = 2\n", "trajectory.max_speed", "are equal"},
      {"waypoints = [[0,0,0]]\ntimes = [0]\n", "trajectory.waypoints", "at least 2 points"},
      {"waypoints = [[0,0,0],[1,0]]\ntimes = [0, 1]\n", "trajectory.waypoints[1]", "list of 3 numbers"},
      {"times = [0, 1]\n", "trajectory.waypoints", "is required"},
      {"waypoints = [[0,0,0],[1,0,0]]\ntimes = [0, 1]\nfile = \"x.csv\"\n", "trajectory.file", "applies only"},
      {"waypoints = [[0,0,0],[1,0,0]]\ntimes = [0, 1]\nyaw = 1\n[options]\nheading = [0, 1, 0]\n",
       "options.heading", "not both"},
  };
  for (const Case& c : cases) {
    const std::string msg = error_of_text(head + c.body);
    INFO(c.body << " -> " << msg);
    CHECK(msg.find(c.key + ":") != std::string::npos);
    CHECK(msg.find(c.rule) != std::string::npos);
  }
}

TEST_CASE("a heading from trajectory.yaw turns the desired attitude and the vehicle follows it", "[reference]") {
  for (Scheme scheme : {Scheme::discrete, Scheme::continuous}) {
    Problem pb = parse_problem(
        "[scenario]\ntrajectory = \"hover\"\ntf = 10\nb0 = [0, 0, 0]\n[trajectory]\nyaw = 0.6\nyaw_rate = 0.05\n",
        "yaw.toml");
    RolloutWorkspace<double> ws;
    ws.prepare(pb);
    const RolloutResult res = rollout(pb, scheme, ws);
    REQUIRE(res.ok());
    // the heading error |wrap(ψ − ψ_d)| at each second: the continuous law closes it within
    // 10 s; the discrete one (the paper's gains are slow in yaw) closes it at every second
    // while ψ_d keeps turning, which a fixed heading (options.heading) could not do
    auto error_at = [&](long k) {
      const Mat3d& R = ws.rows[k].R;
      return std::abs(std::remainder(std::atan2(R(1, 0), R(0, 0)) - (0.6 + 0.05 * k * pb.scenario.dt), 2 * M_PI));
    };
    INFO(to_string(scheme) << ": heading error at 10 s " << error_at(res.rows - 1));
    for (long k = 100; k < res.rows; k += 100) CHECK(error_at(k) < error_at(k - 100));
    if (scheme == Scheme::continuous) CHECK(error_at(res.rows - 1) < 0.02);
    const RunSummary s = summarize(pb, scheme, res, ws);
    // the summary's heading error is taken in the body's tilted plane: the yaw difference up to the tilt
    CHECK(s.heading_error_final == Approx(error_at(res.rows - 1)).margin(1e-4));
    CHECK(s.heading_error_max >= 0.6);  // R0 = I: ψ = 0 at t = 0, ψ_d = 0.6
    CHECK(s.heading_error_max < 0.61);
  }
}

TEST_CASE("R0 in its four forms gives the same matrix, and two forms at once are refused", "[reference]") {
  auto R0_of = [](const std::string& line) {
    return parse_problem("[scenario]\n" + line + "\n", "r0.toml").scenario.R0;
  };
  // ZYX Euler angles against the matrix written out: R = Rz(yaw) Ry(pitch) Rx(roll)
  const double r = 10 * M_PI / 180, p = -20 * M_PI / 180, y = 135 * M_PI / 180;
  const double cr = std::cos(r), sr = std::sin(r), cp = std::cos(p), sp = std::sin(p), cy = std::cos(y), sy = std::sin(y);
  Mat3d zyx;
  zyx << cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr, sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr,
      -sp, cp * sr, cp * cr;
  CHECK((R0_of("R0_euler_deg = [10, -20, 135]") - zyx).norm() < 1e-15);
  // a rotation by θ about n: rotation vector θ n, quaternion [cos θ/2, n sin θ/2], and Rodrigues
  const Vec3d n = Vec3d(1, -2, 0.5).normalized();
  const double th = 2.1;
  Mat3d K;
  K << 0, -n(2), n(1), n(2), 0, -n(0), -n(1), n(0), 0;
  const Mat3d rodrigues = Mat3d::Identity() + std::sin(th) * K + (1 - std::cos(th)) * K * K;
  char line[256];
  std::snprintf(line, sizeof line, "R0_rotvec = [%.17g, %.17g, %.17g]", th * n(0), th * n(1), th * n(2));
  CHECK((R0_of(line) - rodrigues).norm() < 1e-14);
  const double c = std::cos(th / 2), s = std::sin(th / 2);
  std::snprintf(line, sizeof line, "R0_quaternion = [%.17g, %.17g, %.17g, %.17g]", c, s * n(0), s * n(1), s * n(2));
  CHECK((R0_of(line) - rodrigues).norm() < 1e-14);
  // and the matrix form of the same
  std::ostringstream m;
  m.precision(17);
  m << "R0 = [";
  for (int i = 0; i < 3; ++i) m << (i ? ", " : "") << "[" << rodrigues(i, 0) << ", " << rodrigues(i, 1) << ", " << rodrigues(i, 2) << "]";
  m << "]";
  CHECK((R0_of(m.str()) - rodrigues).norm() < 1e-15);
  // a problem written back holds the matrix, which reads back to the same bits
  const Problem pe = parse_problem("[scenario]\nR0_euler_deg = [10, -20, 135]\n", "e.toml");
  CHECK(same_bits(parse_problem(problem_to_toml(pe), "back.toml").scenario.R0, pe.scenario.R0));
  // refusals
  const std::string two = error_of_text("[scenario]\nR0 = 1\nR0_rotvec = [0, 0, 1]\n");
  CHECK(two.find("scenario.R0_rotvec: gives the attitude R0 already gives") != std::string::npos);
  CHECK(error_of_text("[scenario]\nR0_quaternion = [1, 0, 0, 0.01]\n").find("scenario.R0_quaternion: must be a unit quaternion") !=
        std::string::npos);
  CHECK(error_of_text("[scenario]\nR0_quaternion = [1, 0, 0]\n").find("list [w, x, y, z] of 4 numbers") !=
        std::string::npos);
  CHECK(error_of_text("[scenario]\nR0_euler_deg = [0, 0]\n").find("scenario.R0_euler_deg: must be a list of 3") !=
        std::string::npos);
}

TEST_CASE("a tune scenario sets its own R0 in any form, applied to its runs", "[reference]") {
  const std::string base = std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix-tune-robust.toml";
  const ProblemFile pf = read_problem_file(ProblemDocument::parse(
      read_file(base) + "\n[[tune.scenario]]\nR0_euler_deg = [0, 0, 90]\n", base));
  REQUIRE(pf.tune);
  const ScenarioOverride& last = pf.tune->scenarios.back();
  REQUIRE(last.R0);
  CHECK((*last.R0 - Mat3d(Eigen::AngleAxisd(M_PI / 2, Vec3d::UnitZ()))).norm() < 1e-15);
  CHECK_FALSE(pf.tune->scenarios.front().R0);
  // written back as a matrix, read back the same
  const ProblemFile again = read_problem_file(ProblemDocument::parse(problem_file_toml(pf), base));
  CHECK(same_bits(*again.tune->scenarios.back().R0, *last.R0));
  bool refused = false;
  try {
    read_problem_file(ProblemDocument::parse(read_file(base) + "\n[[tune.scenario]]\nR0 = 1\nR0_euler_deg = [0, 0, 9]\n", base));
  } catch (const ProblemError& e) {
    refused = std::string(e.what()).find("R0_euler_deg: gives the attitude R0 already gives") != std::string::npos;
  }
  CHECK(refused);
}

TEST_CASE("plausibility warnings fire on unit slips, naming the key, and not on the shipped problems", "[reference]") {
  auto keys = [](const std::vector<std::string>& sets) {
    std::vector<std::string> out;
    for (const PlausibilityWarning& w :
         plausibility_warnings(load_problem(std::string(FTSTUNE_SOURCE_DIR) + "/problems/paper-helix.toml", sets)))
      out.push_back(w.key);
    return out;
  };
  CHECK(keys({}).empty());
  CHECK(keys({"scenario.Omega0=[0, 0, 21]"}) == std::vector<std::string>{"scenario.Omega0"});
  CHECK(keys({"scenario.Omega0=[0, 0, 19]"}).empty());
  CHECK(keys({"plant.m=1200"}) == std::vector<std::string>{"plant.J"});
  CHECK(keys({"plant.J=[1e-7, 1e-7, 1e-7]"}) == std::vector<std::string>{"plant.J"});
  CHECK(keys({"scenario.dt=0.1"}) == std::vector<std::string>{"scenario.dt"});
  auto hover_keys = [](const std::string& scenario) {
    std::vector<std::string> out;
    for (const PlausibilityWarning& w :
         plausibility_warnings(parse_problem("[scenario]\ntrajectory = \"hover\"\n" + scenario, "hover.toml")))
      out.push_back(w.key);
    return out;
  };
  CHECK(hover_keys("dt = 0.1\n").empty());  // slow steps, but nothing to follow
  CHECK(hover_keys("dt = 1\ntf = 10\n") == std::vector<std::string>{"scenario.dt"});
  const auto thrust = keys({"vehicle.thrust_max=30"});  // m g = 39.24 N
  CHECK(thrust.front() == "vehicle.thrust_max");
  // a commanded acceleration over 5 g at t = 0: 100 m off the reference
  const auto far = keys({"scenario.b0=[100, 0, 0]"});
  CHECK(std::find(far.begin(), far.end(), "discrete") != far.end());
  for (const char* f : {"paper-helix-campaign.toml", "paper-helix-requirements.toml", "paper-helix-tune-robust.toml",
                        "paper-helix-tune.toml", "paper-helix-tuned.toml", "hover-attitude-certify.toml"}) {
    INFO(f);
    CHECK(plausibility_warnings(load_problem_file(std::string(FTSTUNE_SOURCE_DIR) + "/problems/" + f).problem).empty());
  }
}

TEST_CASE("the example missions track on the underactuated plant, and the survey's CSV twin flies the same bits",
          "[reference]") {
  for (const char* f : {"quad-1kg-lemniscate.toml", "waypoints-survey.toml"}) {
    const ProblemFile pf = load_problem_file(std::string(FTSTUNE_SOURCE_DIR) + "/problems/" + f);
    const Problem& pb = pf.problem;
    INFO(f);
    CHECK(pb.options.coupling == Coupling::underactuated);
    CHECK(plausibility_warnings(pb).empty());
    RolloutWorkspace<double> ws;
    ws.prepare(pb);
    const RolloutResult res = rollout(pb, Scheme::discrete, ws);
    REQUIRE(res.ok());
    const RunSummary s = summarize(pb, Scheme::discrete, res, ws);
    CHECK(s.final_position_error < 1e-3);
    REQUIRE(s.settling_time);
    CHECK(*s.settling_time < 3.0);
    CHECK(s.heading_error_final < 1e-3);
    CHECK(s.clipped_steps < 50);  // the tuned gains saturate at most for a moment at the start
  }
  const std::string survey = std::string(FTSTUNE_SOURCE_DIR) + "/problems/waypoints-survey.toml";
  std::string text = read_file(survey);
  const size_t a = text.find("\n[trajectory]\n"), b = text.find("\n[", a + 1);
  text = text.substr(0, a) + "\n[trajectory]\nfile = \"../data/waypoints-survey.csv\"\nhold = true\nyaw = 0.0\n" +
         text.substr(b);
  text.replace(text.find("\ntrajectory = \"waypoints\""), 25, "\ntrajectory = \"csv\"");
  const Problem wp = load_problem(survey), csv = parse_problem(text, survey);
  REQUIRE(csv.scenario.reference.kind == TrajectoryKind::csv);
  CHECK(*csv.scenario.reference.path == *wp.scenario.reference.path);
  RolloutWorkspace<double> w1, w2;
  w1.prepare(wp);
  w2.prepare(csv);
  const RolloutResult r1 = rollout(wp, Scheme::discrete, w1), r2 = rollout(csv, Scheme::discrete, w2);
  REQUIRE(r1.rows == r2.rows);
  for (long k = 0; k < r1.rows; k += 97) {
    CHECK(same_bits(w1.rows[k].b, w2.rows[k].b));
    CHECK(same_bits(w1.rows[k].tau, w2.rows[k].tau));
  }
}

TEST_CASE("natural ends follow a path in motion, rest ends start exactly at rest", "[reference]") {
  // samples of a circle in motion: rest ends force v_d = 0 at the ends and ring in between,
  // natural ends keep the path's velocity
  std::vector<double> t;
  std::vector<std::vector<double>> x;
  for (int k = 0; k <= 200; ++k) {
    t.push_back(0.01 * k);
    x.push_back({std::cos(0.5 * t.back()), std::sin(0.5 * t.back()), -2.0});
  }
  const MinSnapSpline natural(t, x, 3, MinSnapSpline::Ends::natural), rest(t, x, 3, MinSnapSpline::Ends::rest);
  double err_natural = 0, err_rest = 0;
  for (double s = 0.0; s < 2.0; s += 0.0037) {
    const double v_true = -0.5 * std::sin(0.5 * s);
    err_natural = std::max(err_natural, std::abs(natural.eval(s, 0)[1] - v_true));
    err_rest = std::max(err_rest, std::abs(rest.eval(s, 0)[1] - v_true));
  }
  CHECK(err_natural < 1e-6);
  CHECK(err_rest > 0.1);  // the rest conditions do not fit these samples
  // a rest start holds exactly: v_d(0) = a_d(0) = jerk(0) = 0 to the bit
  const Problem pb = parse_problem(kWaypoints, "waypoints.toml");
  const ReferenceSample r0 = pb.scenario.reference.at(0.0);
  CHECK((r0.v.isZero(0) && r0.a.isZero(0) && r0.j.isZero(0)));
  // trajectory.ends = "natural" in a file
  std::string text = kWaypoints;
  text += "ends = \"natural\"\n";
  const Problem pn = parse_problem(text, "natural.toml");
  CHECK(pn.scenario.reference.ends == MinSnapSpline::Ends::natural);
  CHECK(pn.scenario.reference != pb.scenario.reference);
  CHECK(parse_problem(problem_to_toml(pn), "back.toml").scenario.reference == pn.scenario.reference);
}

TEST_CASE("hostile mission inputs: overflowing angles and normals, a CSV path written elsewhere, new warnings",
          "[reference]") {
  CHECK(error_of_text("[scenario]\nR0_rotvec = [1e308, 1e308, 0]\n").find("scenario.R0_rotvec: |r| must be <= 1e6") !=
        std::string::npos);
  CHECK(error_of_text("[scenario]\nR0_euler_deg = [1e300, 0, 0]\n").find("scenario.R0_euler_deg: each angle") !=
        std::string::npos);
  CHECK(error_of_text("[scenario]\ntrajectory = \"hover\"\n[trajectory]\nyaw = 1e300\n").find("trajectory.yaw:") !=
        std::string::npos);
  CHECK(error_of_text("[scenario]\ntrajectory = \"circle\"\n[trajectory]\nnormal = [1e308, 1e308, 0]\n")
            .find("trajectory.normal: must be a non-zero vector of finite length") != std::string::npos);
  CHECK(error_of_text("[scenario]\ntrajectory = \"waypoints\"\n[trajectory]\nwaypoints = [[0,0,0],[1,0,0]]\n"
                      "max_speed = 1e-300\n")
            .find("trajectory.max_speed: gives times that are not finite") != std::string::npos);
  // a csv problem written back names its file absolutely: it loads from any folder
  write(temp_path("moved.csv"), "t,x,y,z\n0,0,0,0\n10,1,0,0\n");
  const Problem pc = parse_problem("[scenario]\ntrajectory = \"csv\"\n[trajectory]\nfile = \"test_reference_moved.csv\"\n",
                                   std::string(FTSTUNE_BINARY_DIR) + "/p.toml");
  const std::string written = problem_to_toml(pc);
  CHECK(written.find("file = \"" + temp_path("moved.csv") + "\"") != std::string::npos);
  CHECK(parse_problem(written, "/elsewhere/out/tuned.toml").scenario.reference == pc.scenario.reference);
  // warnings: a start exactly on a moving reference (law (37) singular), a reference no vehicle follows
  auto keys_of = [](const std::string& text) {
    std::vector<std::string> k;
    for (const PlausibilityWarning& w : plausibility_warnings(parse_problem(text, "w.toml"))) k.push_back(w.key);
    return k;
  };
  const auto on_ref = keys_of("[scenario]\ntrajectory = \"line\"\nb0 = [0, 0, 0]\n[trajectory]\nvelocity = [1, 0, 0]\n");
  CHECK(std::find(on_ref.begin(), on_ref.end(), "scenario.b0") != on_ref.end());
  const auto swing = keys_of("[scenario]\ntrajectory = \"waypoints\"\ntf = 9\nb0 = [0.1, 0, 0]\n[trajectory]\n"
                             "waypoints = [[0,0,0],[1,0,0],[2,0,0],[3,0,0],[4,0,0]]\ntimes = [0, 1, 1.001, 8, 8.001]\n");
  CHECK(std::find(swing.begin(), swing.end(), "trajectory.times") != swing.end());
}
