#include "cli/output.hpp"

#include "src/plausibility.hpp"

#include <CLI/Version.hpp>
#include <Eigen/Core>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <toml++/toml.h>

#include "cli/problem_file.hpp"
#include "ftstune_version.hpp"
#include "src/atomic_file.hpp"
#include "src/problem_io.hpp"

namespace ftstune {
namespace {

void put(std::string& s, double x) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", x);
  s += buf;
}
void put(std::string& s, const Vec3d& v) {
  for (int i = 0; i < 3; ++i) {
    s += ',';
    put(s, v(i));
  }
}
void put_rowmajor(std::string& s, const Mat3d& M) {
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      s += ',';
      put(s, M(i, j));
    }
}

nlohmann::json increments_json(const IncrementStats& s) {
  return {{"dV_max", s.dV_max},
          {"argmax_step", s.argmax_step},
          {"positive", s.positive},
          {"significant", s.significant},
          {"noise_floor_max", s.noise_floor_max},
          {"V_max", s.V_max},
          {"undetermined_steps", s.undetermined},
          {"first_undetermined_step", s.first_undetermined_step},
          // a verdict read from a non-finite V or floor is "undetermined", never true or false
          {"rounding_level_of_run", s.determined() ? nlohmann::json(s.rounding_level_of_run()) : nlohmann::json("undetermined")}};
}
}  // namespace

std::string trajectory_csv(const RolloutWorkspace<double>& ws, long rows) {
  std::string s =
      "k,t,b_x,b_y,b_z,v_x,v_y,v_z,bd_x,bd_y,bd_z,"
      "R_11,R_12,R_13,R_21,R_22,R_23,R_31,R_32,R_33,Omega_x,Omega_y,Omega_z,"
      "f,tau_x,tau_y,tau_z,V_pos,V_att,V_l,att_err,"
      "vd_x,vd_y,vd_z,phi_x,phi_y,phi_z,"
      "Rd_11,Rd_12,Rd_13,Rd_21,Rd_22,Rd_23,Rd_31,Rd_32,Rd_33,Omegad_x,Omegad_y,Omegad_z,"
      "omega_x,omega_y,omega_z,psi_x,psi_y,psi_z,l_x,l_y,l_z,Phi,V_psi,V_morse,V_ct,V,"
      "f_applied,tau_applied_x,tau_applied_y,tau_applied_z,clipped\n";
  s.reserve(s.size() + static_cast<size_t>(rows) * 1500);
  for (long k = 0; k < rows; ++k) {
    const StepRecord<double>& r = ws.rows[k];
    s += std::to_string(r.k);
    s += ',';
    put(s, r.t);
    put(s, r.b);
    put(s, r.v);
    put(s, r.bd);
    put_rowmajor(s, r.R);
    put(s, r.Omega);
    for (double x : {r.f, r.tau(0), r.tau(1), r.tau(2), r.V_pos, r.V_att(), r.V_l, r.att_err}) {
      s += ',';
      put(s, x);
    }
    put(s, r.vd);
    put(s, r.phi);
    put_rowmajor(s, r.Rd);
    put(s, r.Omegad);
    put(s, r.omega);
    put(s, r.psi);
    put(s, r.l);
    for (double x : {r.Phi, r.V_psi, r.V_morse, r.V_ct, r.V(), r.f_applied}) {
      s += ',';
      put(s, x);
    }
    put(s, r.tau_applied);
    s += r.clipped ? ",1" : ",0";
    s += '\n';
  }
  return s;
}

nlohmann::json versions_json() {
  return {{"ftstune", FTSTUNE_VERSION},
          {"eigen", std::to_string(EIGEN_WORLD_VERSION) + "." + std::to_string(EIGEN_MAJOR_VERSION) +
                        "." + std::to_string(EIGEN_MINOR_VERSION)},
          {"tomlplusplus", std::to_string(TOML_LIB_MAJOR) + "." + std::to_string(TOML_LIB_MINOR) +
                               "." + std::to_string(TOML_LIB_PATCH)},
          {"nlohmann_json", std::to_string(NLOHMANN_JSON_VERSION_MAJOR) + "." +
                                std::to_string(NLOHMANN_JSON_VERSION_MINOR) + "." +
                                std::to_string(NLOHMANN_JSON_VERSION_PATCH)},
          {"cli11", CLI11_VERSION},
          {"compiler", __VERSION__}};
}

nlohmann::json run_json(const RunSummary& s) {
  nlohmann::json j = {
      {"scheme", to_string(s.scheme)},
      {"coupling", to_string(s.coupling)},
      {"dt", s.dt},
      {"tf", s.tf},
      {"steps", s.steps},
      {"status", to_string(s.result.status)},
      {"failure_step", s.result.step},
      {"message", s.result.status.message()},
      {"dV_max", s.total.dV_max},
      {"dV_max_pos", s.pos.dV_max},
      {"dV_max_att", s.att.dV_max},
      {"dV_max_l", s.l.dV_max},
      {"dV_max_own", s.own.dV_max},
      {"dV_argmax_step", s.total.argmax_step},
      {"positive_increments", s.total.positive},
      {"increments",
       {{"total", increments_json(s.total)}, {"pos", increments_json(s.pos)},
        {"att", increments_json(s.att)}, {"l", increments_json(s.l)},
        {"own", increments_json(s.own)}}},
      {"final_position_error", s.final_position_error},
      {"final_attitude_error", s.final_attitude_error},
      {"settling_tolerance", s.settle_tol},
      {"tracking",
       {{"max_position_error", s.max_position_error}, {"rms_position_error", s.rms_position_error},
        {"heading_error_final", s.heading_error_final}, {"heading_error_max", s.heading_error_max},
        {"heading_error_rms", s.heading_error_rms}, {"rms_thrust", s.rms_thrust}, {"rms_torque", s.rms_torque},
        {"overshoot", s.overshoot}, {"time_in_saturation", s.clipped_steps * s.dt}}},
      {"max_thrust", s.max_thrust},
      {"min_thrust", s.min_thrust},
      {"max_torque", s.max_torque},
      {"applied_inputs",
       {{"max_thrust", s.max_applied_thrust}, {"min_thrust", s.min_applied_thrust},
        {"max_torque_component", s.max_applied_torque_component}, {"clipped_steps", s.clipped_steps}}},
  };
  j["settling_time"] = s.settling_time ? nlohmann::json(*s.settling_time) : nlohmann::json(nullptr);
  return j;
}

std::string status_cell(const RolloutResult& r) {
  std::string s = to_string(r.status);
  if (!r.ok()) s += "@" + std::to_string(r.step);
  return s;
}

nlohmann::json warnings_json(const Problem& pb) {
  nlohmann::json w = nlohmann::json::array();
  for (const PlausibilityWarning& x : plausibility_warnings(pb)) w.push_back({{"key", x.key}, {"message", x.message}});
  return w;
}

nlohmann::json record_json(const Problem& pb, const TuneSpec* tune) {
  return {{"problem", problem_json(pb, tune)}, {"versions", versions_json()}, {"warnings", warnings_json(pb)}};
}

nlohmann::json cvode_stats_json(const CvodeStats& st, const CvodeSettings& cv, CvodeMode mode) {
  return {{"integrator", "SUNDIALS CVODE"},
          {"mode", to_string(mode)},
          {"method", to_string(cv.method)},
          {"rtol", cv.rtol},
          {"atol", cv.atol},
          {"jacobian", "CVODE difference quotient (dense)"},
          {"steps", st.steps},
          {"rhs_evals", st.rhs_evals},
          {"error_test_failures", st.error_test_failures},
          {"nonlinear_failures", st.nonlinear_failures},
          {"restarts", st.restarts},
          {"max_orthogonality_error", st.max_orthogonality_error},
          {"final_orthogonality_error", st.final_orthogonality_error},
          {"max_quaternion_drift", st.max_quaternion_drift},
          {"stopped_at_v_stop", st.converged_early},
          {"stop_time", st.stop_time},
          {"message", st.message}};
}

std::string json_text(nlohmann::json j, const Problem& pb, const TuneSpec* tune) {
  j.update(record_json(pb, tune));
  return j.dump(2) + "\n";
}

void write_text(const std::string& path, const std::string& text) {
  const std::filesystem::path parent = std::filesystem::path(path).parent_path();
  std::error_code ec;
  if (!parent.empty()) std::filesystem::create_directories(parent, ec);
  write_file_atomic(path, text);
}

}  // namespace ftstune
