// The core's problem-file sections, each described once: key, type, unit, rule, default
// (the default Problem's value unless stated) and meaning. Adding a key is one entry here
// plus its use.
#include <cmath>
#include <filesystem>

#include "src/problem_io.hpp"
#include "src/trajectory_csv.hpp"

namespace ftstune {
namespace {

Section plant_section(Plant& p) {
  return {"plant",
          "the rigid body the laws are designed for",
          {number_key("m", p.m, positive(), "kg", "mass"),
           number_key("g", p.g, at_least(0), "m/s²", "gravity, along +e3 (e3 points down)"),
           mat3_key("J", p.J, "kg m²", "symmetric positive definite", "inertia (body frame)", check_spd)},
          {}};
}

Section scenario_section(Scenario& sc) {
  Key dt = number_key("dt", sc.dt, any_number(), "s", "time step");
  dt.rule = "> 0";
  Key tf = number_key("tf", sc.tf, any_number(), "s", "horizon");
  tf.rule = ">= dt, a whole number of steps, at most max_steps";
  auto R0_forms = std::make_shared<std::vector<std::string>>();
  const std::vector<Key> R0 = rotation_keys(
      "R0", [&sc](const Mat3d& M) { sc.R0 = M; }, [&sc] { return KeyValue(sc.R0); }, [] { return true; },
      "initial attitude, body to inertial", "I", R0_forms);
  Key study = custom_key("study", ValueType::grid_list, "s", "list of [dt, tf], each as dt, tf",
                         "the (dt, T) pairs of the paper's study (reproduce, verify, gap, report)");
  study.default_text = "[[dt, tf]]";
  study.get = [&sc] { return KeyValue(sc.study); };
  study.set = [&sc](const KeyValue& v) {
    const auto& grids = std::get<std::vector<TimeGrid>>(v);
    for (const TimeGrid& g : grids)
      if (auto e = check_time_grid(g.dt, g.tf, sc.max_steps))
        return "entry [" + short_number(g.dt) + ", " + short_number(g.tf) + "]: " + (e->key == "dt" ? "dt " : "") +
               e->message;
    sc.study = grids;
    return std::string();
  };
  study.absent = [&sc] { sc.study = {{sc.dt, sc.tf}}; };
  study.present = [&sc] { return !sc.study.empty(); };  // a Problem built in code may have none: read back as [[dt, tf]]
  Section s{"scenario",
            "the run: trajectory, time grid, initial state",
            {choice_key("trajectory", sc.reference.kind, "desired trajectory b_d(t) ([trajectory] holds its parameters)"),
             dt, tf,
             integer_key("max_steps", sc.max_steps, 1, "",
                         "the largest number of steps of any grid (scenario, study, tune scenarios): more is refused "
                         "before anything is allocated"),
             vec3_key("b0", sc.b0, "m", "3 finite numbers", "initial position"),
             vec3_key("v0", sc.v0, "m/s", "3 finite numbers", "initial velocity"), R0[0], R0[1], R0[2], R0[3],
             vec3_key("Omega0", sc.Omega0, "rad/s", "3 finite numbers", "initial angular velocity (body)"), study},
            {}};
  s.finish = [&sc, R0_forms]() -> std::optional<KeyError> {
    if (auto e = check_one_rotation(*R0_forms)) return e;
    return check_time_grid(sc.dt, sc.tf, sc.max_steps);
  };
  return s;
}

Section trajectory_section(Scenario& sc, const std::string& source) {
  Reference& r = sc.reference;
  auto kinds = [&r](std::initializer_list<TrajectoryKind> ks) {
    std::vector<TrajectoryKind> list(ks);
    return [&r, list] {
      for (TrajectoryKind k : list)
        if (r.kind == k) return true;
      return false;
    };
  };
  auto when = [](std::initializer_list<const char*> names) {
    std::string w;
    for (const char* n : names) w += std::string(w.empty() ? "" : " or ") + "\"" + n + "\"";
    return "with scenario.trajectory = " + w;
  };
  auto only = [&](Key& k, std::initializer_list<TrajectoryKind> ks, std::initializer_list<const char*> names) {
    k.applies = kinds(ks);
    k.applies_when = when(names);
  };
  using TK = TrajectoryKind;
  Key center = vec3_key("center", r.center, "m", "3 finite numbers", "helix, circle, lemniscate: centre");
  Key radius = custom_key("radius", ValueType::pair, "m", "[r_x, r_y], finite",
                          "helix: b_d = center + [r_x sin wt, r_y cos wt, climb t]");
  radius.shape = "[r_x, r_y]";
  radius.get = [&r] { return KeyValue(std::array<double, 2>{r.radius_x, r.radius_y}); };
  radius.set = [&r](const KeyValue& v) {
    const auto& p = std::get<std::array<double, 2>>(v);
    r.radius_x = p[0];
    r.radius_y = p[1];
    return std::string();
  };
  Key omega = number_key("omega", r.omega, any_number(), "rad/s", "helix, circle, lemniscate: angular rate w");
  Key climb = number_key("climb", r.climb, any_number(), "m/s", "helix: climb rate (along +e3, down)");
  Key point = vec3_key("point", r.point, "m", "3 finite numbers", "hover: the point");
  point.default_text = "b0";
  point.absent = [&sc] { sc.reference.point = sc.b0; };
  Key start = vec3_key("start", r.start, "m", "3 finite numbers", "line: b_d = start + velocity t");
  start.default_text = "b0";
  start.absent = [&sc] { sc.reference.start = sc.b0; };
  Key velocity = vec3_key("velocity", r.velocity, "m/s", "3 finite numbers", "line: velocity");
  Key circle_radius = number_key("radius", r.circle_radius, positive(), "m",
                                 "circle: b_d = center + radius (cos wt u + sin wt w), (u, w) a basis of the plane "
                                 "normal to `normal` (u = e1's part normal to it)");
  Key normal = vec3_key("normal", r.normal, "", "non-zero, |n| finite", "circle: the plane's normal (e3: horizontal)",
                        [](const Vec3d& n) {
                          return n.norm() > 0 && std::isfinite(n.norm()) ? std::string()
                                                                          : "must be a non-zero vector of finite length";
                        });
  Key lem_a = number_key("a", r.lemniscate_a, positive(), "m",
                         "lemniscate: b_d = center + [a sin wt, (a/2) sin 2wt, climb t]");
  Key lem_climb = number_key("climb", r.lemniscate_climb, any_number(), "m/s", "lemniscate: climb rate (along +e3)");
  Key waypoints = custom_key("waypoints", ValueType::vec3_list, "m", "at least 2 points [x, y, z]",
                             "waypoints: the points the minimum-snap spline passes through");
  waypoints.default_text = "required";
  waypoints.get = [&r] { return KeyValue(r.waypoints); };
  waypoints.set = [&r](const KeyValue& v) {
    r.waypoints = std::get<std::vector<Vec3d>>(v);
    return r.waypoints.size() >= 2 ? std::string() : "must hold at least 2 points";
  };
  Key times = custom_key("times", ValueType::number_list, "s", "t_0 = 0 < t_1 < ..., one per waypoint",
                         "waypoints: the time of each waypoint (or max_speed); past the last the last point holds");
  times.get = [&r] { return KeyValue(r.times); };
  times.set = [&r](const KeyValue& v) {
    r.times = std::get<std::vector<double>>(v);
    if (r.times.front() != 0.0) return "the first time must be 0 (got " + short_number(r.times.front()) + ")";
    for (size_t i = 1; i < r.times.size(); ++i)
      if (!(r.times[i] > r.times[i - 1]))
        return "must increase strictly (times[" + std::to_string(i) + "] = " + short_number(r.times[i]) +
               " after " + short_number(r.times[i - 1]) + ")";
    return std::string();
  };
  times.present = [&r] { return !r.max_speed; };
  times.default_text = "required (or max_speed)";
  Key max_speed = optional_number_key("max_speed", r.max_speed, positive(), "m/s", "none (times given)",
                                      "waypoints: allocate the times from the distances so the spline's peak speed "
                                      "is max_speed (instead of times)");
  Key ends = choice_key("ends", r.ends,
                         "waypoints, csv: the spline starts and ends at rest (velocity, acceleration, jerk zero) or "
                         "natural (derivatives 4-6 zero: samples of a path already in motion)");
  Key file = text_key("file", r.file, "a CSV file (relative to the problem file)",
                      "csv: rows t,x,y,z[,yaw] (header), t from 0, increasing; the same spline as waypoints");
  file.default_text = "required";
  file.get = [&r] { return KeyValue(r.file_path.empty() ? r.file : r.file_path); };  // as read: absolute
  Key hold = custom_key("hold", ValueType::boolean, "", "true or false",
                        "csv: past the last row hold its point (true), or refuse a horizon beyond it (false)");
  hold.default_text = "false";
  hold.get = [&r] { return KeyValue(r.hold); };
  hold.set = [&r](const KeyValue& v) {
    r.hold = std::get<bool>(v);
    return std::string();
  };
  Key yaw = optional_number_key("yaw", r.yaw, {"|yaw| <= 1e6", [](double x) { return std::abs(x) <= 1e6; }}, "rad", "none (options.heading)",
                                "heading psi_d: b1c = [cos psi_d, sin psi_d, 0], psi_d = yaw + yaw_rate t");
  Key yaw_rate = optional_number_key("yaw_rate", r.yaw_rate, {"|yaw_rate| <= 1e4", [](double x) { return std::abs(x) <= 1e4; }},
                                     "rad/s", "none (options.heading)",
                                     "heading rate: psi_d = yaw + yaw_rate t");
  only(center, {TK::helix, TK::circle, TK::lemniscate}, {"helix", "circle", "lemniscate"});
  only(omega, {TK::helix, TK::circle, TK::lemniscate}, {"helix", "circle", "lemniscate"});
  only(radius, {TK::helix}, {"helix"});
  only(climb, {TK::helix}, {"helix"});
  only(point, {TK::hover}, {"hover"});
  only(start, {TK::line}, {"line"});
  only(velocity, {TK::line}, {"line"});
  only(circle_radius, {TK::circle}, {"circle"});
  only(normal, {TK::circle}, {"circle"});
  only(lem_a, {TK::lemniscate}, {"lemniscate"});
  only(lem_climb, {TK::lemniscate}, {"lemniscate"});
  only(waypoints, {TK::waypoints}, {"waypoints"});
  only(times, {TK::waypoints}, {"waypoints"});
  only(max_speed, {TK::waypoints}, {"waypoints"});
  only(file, {TK::csv}, {"csv"});
  only(ends, {TK::waypoints, TK::csv}, {"waypoints", "csv"});
  only(hold, {TK::csv}, {"csv"});
  Section s{"trajectory",
            "the parameters of scenario.trajectory's kind only",
            {center, radius, circle_radius, omega, climb, lem_a, lem_climb, normal, point, start, velocity, waypoints,
             times, max_speed, ends, file, hold, yaw, yaw_rate},
            {}};
  s.finish = [&sc, &r, &source]() -> std::optional<KeyError> {
    if (r.kind == TrajectoryKind::waypoints) {
      if (r.waypoints.empty()) return KeyError{"waypoints", "is required with scenario.trajectory = \"waypoints\""};
      if (r.max_speed) {
        if (!r.times.empty()) return KeyError{"times", "give times or max_speed, not both"};
        try {
          r.times = min_snap_times_for_speed(r.waypoints, *r.max_speed);
        } catch (const std::invalid_argument& e) {
          return KeyError{"max_speed", e.what()};
        }
      } else if (r.times.empty()) {
        return KeyError{"times", "is required with scenario.trajectory = \"waypoints\" (or give max_speed)"};
      }
      if (r.times.size() != r.waypoints.size())
        return KeyError{"times", "must hold one time per waypoint (" + std::to_string(r.times.size()) + " times, " +
                                     std::to_string(r.waypoints.size()) + " waypoints)"};
    }
    if (r.kind == TrajectoryKind::csv) {
      if (r.file.empty()) return KeyError{"file", "is required with scenario.trajectory = \"csv\""};
      {  // relative to the problem file's folder; a written problem names it absolutely (it may
         // be written into another folder)
        namespace fs = std::filesystem;
        const fs::path p = fs::path(source).parent_path() / r.file;  // an absolute r.file stays as it is
        std::error_code ec;
        const fs::path abs = fs::absolute(p, ec);
        r.file_path = (ec ? p : abs).lexically_normal().string();
      }
      if (std::string e = read_trajectory_csv(r.file_path, r.file_path, r); !e.empty()) return KeyError{"file", e};
      if (!r.yaws.empty() && (r.yaw || r.yaw_rate))
        return KeyError{r.yaw ? "yaw" : "yaw_rate", "the CSV has a yaw column: give the heading there or here, not both"};
      double horizon = sc.tf;
      for (const TimeGrid& g : sc.study) horizon = std::max(horizon, g.tf);
      if (!r.hold && horizon > r.times.back())
        return KeyError{"file", r.file_path + ": the horizon " + short_number(horizon) + " s runs past the last row (t = " +
                                    short_number(r.times.back()) + " s): shorten tf or set trajectory.hold = true"};
    }
    if (r.spline())
      if (std::string e = r.build_path(); !e.empty()) return KeyError{r.kind == TrajectoryKind::csv ? "file" : "times", e};
    return std::nullopt;
  };
  return s;
}

Section options_section(Options& o) {
  return {"options",
          "the readings of the paper's ambiguities (docs/readings.md) and the divergence bounds",
          {choice_key("thrust", o.thrust, "f = |phi| (norm, the paper's words) or f = phi^T R e3 (projection)"),
           choice_key("desired_attitude", o.desired_attitude, "R_d,k+1, R_d,k+2 of the discrete scheme"),
           choice_key("coupling", o.coupling, "the plant applies f R e3 (underactuated) or phi itself (diagnostic)"),
           choice_key("continuous_torque", o.continuous_torque, "the derived (90) (docs/readings.md) or the literal one"),
           choice_key("desired_rates", o.desired_rates, "Omega_d, dOmega_d of the continuous scheme"),
           vec3_key("heading", o.heading, "", "non-zero", "b1c of the desired attitude",
                    [](const Vec3d& h) { return h.norm() > 0 ? std::string() : "must be a non-zero vector"; }),
           number_key("max_position_error", o.max_position_error, positive(), "m", "beyond it a rollout has diverged"),
           number_key("max_angular_velocity", o.max_angular_velocity, positive(), "rad/s", "likewise")},
          {}};
}

Section discrete_section(DiscreteGains& g) {
  return {"discrete",
          "gains of the discrete FTS scheme (sections 4-5)",
          {number_key("p", g.p, open_interval(1, 2, "p"), "", "FTS exponent, q = 1 - 1/p"),
           mat3_key("P", g.P, "", "symmetric positive definite", "V_pos = 1/2 b~^T P b~ (35)", check_spd),
           number_key("beta", g.beta, positive(), "", "beta of l_k (37)"),
           number_key("kappa", g.kappa, positive(), "", "kappa of L_k (50)"),
           number_key("kl", g.kl, left_open_interval(0, 1, "kl"), "", "k_l of psi (63)"),
           number_key("Gamma", g.Gamma, positive(), "", "Gamma of Phi (69)"),
           diag3_key("K", g.K, "k1 > k2 > k3 >= 1", "Morse weights (57), Lemma 5.2", check_morse_K),
           number_key("kp", g.kp, greater_than(1), "", "k_p of V_att (66), scoring only")},
          {}};
}

Section continuous_section(ContinuousGains& g, const Plant& plant) {
  Key L = mat3_key("L", g.L, "", "symmetric positive definite, L - J >= 0", "L_Psi of (90)", check_spd);
  Section s{"continuous",
          "gains of the sampled continuous FTS scheme (section 7)",
          {number_key("p", g.p, open_interval(1, 2, "p"), "", "FTS exponent"),
           mat3_key("Pr", g.Pr, "", "symmetric positive definite", "P_r of (91)", check_spd),
           number_key("kt", g.kt, positive(), "", "kappa_t of (91)"), L,
           number_key("kp", g.kp, greater_than(1), "", "k_p of (90)"),
           number_key("kr", g.kr, positive(), "", "kappa_r of (92)"),
           diag3_key("K", g.K, "k1 > k2 > k3 >= 1", "Morse weights", check_morse_K)},
          {}};
  // checked whether or not the file gives L: a file that changes only J must still keep it
  s.finish = [&g, &plant]() -> std::optional<KeyError> {
    const double e = smallest_eigenvalue(g.L - plant.J);
    if (e < -1e-12 * g.L.cwiseAbs().maxCoeff())
      return KeyError{"L", "L - J must be positive semidefinite (smallest eigenvalue " + short_number(e) + ")"};
    return std::nullopt;
  };
  return s;
}

Section disturbance_section(Disturbance& d, const std::string& name, const std::string& unit, const std::string& what) {
  return {"disturbance." + name,
          what,
          {choice_key("kind", d.kind, "none, constant (vector), sinusoidal (vector sin(omega t + phase)), random (uniform in |d| <= bound)"),
           vec3_key("vector", d.vector, unit, "3 finite numbers", "constant value / amplitude"),
           number_key("omega", d.omega, any_number(), "rad/s", "sinusoidal: angular frequency"),
           number_key("phase", d.phase, any_number(), "rad", "sinusoidal: phase"),
           number_key("bound", d.bound, at_least(0), unit, "random: radius of the ball"),
           seed_key("seed", d.seed, "random: the sequence is a function of (seed, step) alone")},
          {}};
}

Section cvode_section(CvodeSettings& c) {
  return {"cvode",
          "SUNDIALS CVODE settings of the continuous-time plant",
          {number_key("rtol", c.rtol, positive(), "", "relative tolerance"),
           number_key("atol", c.atol, positive(), "", "absolute tolerance, every component"),
           choice_key("method", c.method, "linear multistep method"),
           integer_key("max_steps", c.max_steps, 1, "", "CVODE steps per sample interval"),
           choice_key("mode", c.mode, "the default of --mode: law held over the sample, or inside the ODE"),
           number_key("v_stop", c.v_stop, at_least(0), "",
                      "continuous mode stops once the translational or attitude V is below it (0: never)"),
           choice_key("hold", c.hold,
                      "sampled mode: hold f_k and tau_k, the force along R(t) e3 (thrust), or the vector f_k R_k e3 "
                      "(force, the LGVI model's assumption)")},
          {}};
}

Section vehicle_section(VehicleSpec& v, const Plant& plant, const Scenario& sc) {
  Key m = custom_key("m", ValueType::number, "kg", "> 0", "the simulated vehicle's mass");
  m.default_text = "plant.m";
  m.get = [&v, &plant] { return KeyValue(v.m.value_or(plant.m)); };  // written resolved: a file records what flew
  m.set = [&v](const KeyValue& x) {
    const double y = std::get<double>(x);
    if (!(y > 0)) return rule_message("> 0", y);
    v.m = y;
    return std::string();
  };
  Key J = custom_key("J", ValueType::mat3, "kg m²", "symmetric positive definite", "the simulated vehicle's inertia");
  J.default_text = "plant.J";
  J.get = [&v, &plant] { return KeyValue(v.J.value_or(plant.J)); };
  J.set = [&v](const KeyValue& x) {
    const Mat3d& M = std::get<Mat3d>(x);
    if (std::string e = check_spd(M); !e.empty()) return e;
    v.J = M;
    return std::string();
  };
  ActuatorLimits& a = v.actuators;
  Section s{"vehicle",
            "the vehicle that flies, where it differs from the model [plant]; its actuators",
            {m, J,
             optional_number_key("thrust_min", a.thrust_min, any_number(), "N", "none",
                                 "thrust saturation: the commanded f is clipped (|phi| when fully actuated)"),
             optional_number_key("thrust_max", a.thrust_max, positive(), "N", "none", "thrust saturation"),
             optional_vec3_key("torque_max", a.torque_max, "N m", "3 numbers > 0", "none",
                               "per-axis torque saturation |tau_i| <= torque_max_i",
                               [](const Vec3d& t) { return (t.array() > 0).all() ? std::string() : "must be > 0 on every axis"; }),
             number_key("motor_tau", a.motor_tau, at_least(0), "s",
                        "first-order lag of thrust and torque, exact over each step (0: none)"),
             integer_key("delay_steps", a.delay_steps, 0, "", "the input computed at step k is applied at k + d")},
            {}};
  s.finish = [&a, &sc]() -> std::optional<KeyError> {
    if (a.thrust_min && a.thrust_max && !(*a.thrust_max > *a.thrust_min))
      return KeyError{"thrust_max", "must be > thrust_min (got " + short_number(*a.thrust_max) + ")"};
    if (a.delay_steps > sc.max_steps)
      return KeyError{"delay_steps", "must be <= scenario.max_steps (" + std::to_string(sc.max_steps) + ")"};
    return std::nullopt;
  };
  return s;
}

Section sensor_section(SensorNoise& n) {
  return {"sensor",
          "additive noise on what the laws read (the plant evolves, and V is scored on, the true state)",
          {number_key("position_std", n.position, at_least(0), "m", "standard deviation of the measured b"),
           number_key("velocity_std", n.velocity, at_least(0), "m/s", "of the measured v"),
           number_key("attitude_std", n.attitude, at_least(0), "rad",
                      "RMS angle of the rotation noise R exp(r^), r ~ N(0, std^2/3 I)"),
           number_key("angular_velocity_std", n.angular_velocity, at_least(0), "rad/s", "of the measured Omega"),
           seed_key("seed", n.seed, "the noise is a function of (seed, step, channel) alone")}};
}

}  // namespace

std::vector<Section> problem_sections(Problem& pb) {
  Section disturbance{"disturbance", "additive disturbances of (15)", {}, {}};
  disturbance.children = {
      disturbance_section(pb.disturbance.force, "force", "N", "force phi_D (inertial frame), entering as dt phi_D(t_k)"),
      disturbance_section(pb.disturbance.torque, "torque", "N m", "torque tau_D (body frame), entering as dt tau_D(t_k)")};
  return {plant_section(pb.plant),
          scenario_section(pb.scenario),
          trajectory_section(pb.scenario, pb.source),
          options_section(pb.options),
          discrete_section(pb.discrete),
          continuous_section(pb.continuous, pb.plant),
          disturbance,
          cvode_section(pb.cvode),
          vehicle_section(pb.vehicle, pb.plant, pb.scenario),
          sensor_section(pb.sensor)};
}

}  // namespace ftstune
