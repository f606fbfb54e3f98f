#pragma once
// The [certify] section of a problem file: which Lyapunov function, which condition, the
// region (bounds on named coordinates), the fixed values of the others, the excluded set and
// the limits of the branch and bound. Described once in certify_section (certify_schema.cpp);
// the problem's own sections give the gains ([discrete]), J ([plant]) and Δt ([scenario]).

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "src/names.hpp"
#include "src/schema.hpp"

namespace ftstune {
namespace certify {

/// attitude: V_att (66) over one step of the attitude loop (law (60)-(80) on the LGVI
/// rotational dynamics (15)); position: V_pos (35) or 𝒱_l (46) over one step of the fully
/// actuated translational loop.
enum class Function { attitude, position };
/// Which Lyapunov function of the translational loop.
enum class PositionLyapunov { V_l, V_pos };
/// decrease: ΔV < 0; rate: ΔV + γ V^α < 0 (Lemma 3.1's ΔV <= −γ V^α, strictly).
enum class Condition { decrease, rate };
/// The ψ part of ΔV_att: reduced = h(ψ_kᵀJψ_k) by eq (68); literal = the core's law and plant.
enum class PsiForm { reduced, literal, both };
/// The Morse part: increment = −<Q_{k+1} − Q_k, K> from exp(·) − I; entries = the difference of
/// the core's morse() at k+1 and k.
enum class MorseForm { increment, entries, both };
/// The translational step: reduced = 𝒱_l by eqs (49)-(50), V_pos by b̃_{k+1} = b̃_k + Δt ṽ_k
/// expanded; literal = the core's law, the fully actuated plant, and the law again at k+1.
enum class StepForm { reduced, literal, both };
/// Enclosures: the natural interval extension intersected with the mean-value form (centred),
/// or the natural extension alone.
enum class Enclosure { centred, natural };

/// The coordinates a function may have, in order.
const std::vector<std::string>& attitude_coordinates();  // r_x .. omega_z, Omegad_x .., Omegad_next_x ..
const std::vector<std::string>& position_coordinates();  // b_err_x .. v_err_z
const std::vector<std::string>& coordinates_of(Function f);

struct CertifySpec {
  Function function = Function::attitude;
  PositionLyapunov position_V = PositionLyapunov::V_l;
  Condition condition = Condition::decrease;
  double gamma = 1e-3, alpha = 0.5;  // rate only
  double v_min = 1e-6;               // states with V <= v_min are not judged (0: none)
  PsiForm psi_form = PsiForm::reduced;
  MorseForm morse_form = MorseForm::increment;
  StepForm position_form = StepForm::reduced;
  Enclosure enclosure = Enclosure::centred;
  long max_depth = 90;
  long max_boxes = 10000000;
  double max_seconds = 600;
  long refine_refuted = 0;  // refuted boxes at depth < this are bisected further
  long samples = 100000;    // seeded points in certified boxes, re-evaluated in double
  std::uint64_t seed = 1;
  long counterexample_files = 20;  // problem files written for the largest counterexamples (--out)

  /// Per coordinate of attitude_coordinates() / position_coordinates(): the region bounds and
  /// the fixed value as the file gives them (nullopt: not given; the default applies).
  std::vector<std::optional<std::array<double, 2>>> attitude_region = std::vector<std::optional<std::array<double, 2>>>(12);
  std::vector<std::optional<double>> attitude_fixed = std::vector<std::optional<double>>(12);
  std::vector<std::optional<std::array<double, 2>>> position_region = std::vector<std::optional<std::array<double, 2>>>(6);
  std::vector<std::optional<double>> position_fixed = std::vector<std::optional<double>>(6);
};

/// One coordinate of the certificate as resolved from the spec: in the region, or fixed.
struct ResolvedCoordinate {
  std::string name;
  bool in_region = false;
  double lower = 0, upper = 0;  // in_region: the bounds; else both the fixed value
};
/// Every coordinate of the spec's function, in order, with the defaults applied: attitude
/// r_*, omega_* in [-0.5, 0.5], Omegad*, Omegad_next* fixed at 0; position all in [-0.5, 0.5];
/// a coordinate given in [certify.fixed] is fixed.
std::vector<ResolvedCoordinate> resolve_coordinates(const CertifySpec& spec);

/// [certify], [certify.region], [certify.fixed] bound to spec.
Section certify_section(CertifySpec& spec);
/// Reads [certify] when the document has it.
std::optional<CertifySpec> read_certify(const ProblemDocument& doc);

}  // namespace certify

template <>
struct EnumNames<certify::Function> {
  static constexpr std::pair<certify::Function, const char*> list[] = {{certify::Function::attitude, "attitude"},
                                                                       {certify::Function::position, "position"}};
};
template <>
struct EnumNames<certify::PositionLyapunov> {
  static constexpr std::pair<certify::PositionLyapunov, const char*> list[] = {
      {certify::PositionLyapunov::V_l, "V_l"}, {certify::PositionLyapunov::V_pos, "V_pos"}};
};
template <>
struct EnumNames<certify::Condition> {
  static constexpr std::pair<certify::Condition, const char*> list[] = {{certify::Condition::decrease, "decrease"},
                                                                        {certify::Condition::rate, "rate"}};
};
template <>
struct EnumNames<certify::PsiForm> {
  static constexpr std::pair<certify::PsiForm, const char*> list[] = {
      {certify::PsiForm::reduced, "reduced"}, {certify::PsiForm::literal, "literal"}, {certify::PsiForm::both, "both"}};
};
template <>
struct EnumNames<certify::MorseForm> {
  static constexpr std::pair<certify::MorseForm, const char*> list[] = {{certify::MorseForm::increment, "increment"},
                                                                        {certify::MorseForm::entries, "entries"},
                                                                        {certify::MorseForm::both, "both"}};
};
template <>
struct EnumNames<certify::StepForm> {
  static constexpr std::pair<certify::StepForm, const char*> list[] = {
      {certify::StepForm::reduced, "reduced"}, {certify::StepForm::literal, "literal"}, {certify::StepForm::both, "both"}};
};
template <>
struct EnumNames<certify::Enclosure> {
  static constexpr std::pair<certify::Enclosure, const char*> list[] = {{certify::Enclosure::centred, "centred"},
                                                                        {certify::Enclosure::natural, "natural"}};
};

}  // namespace ftstune
