#pragma once
// One status for every law, rollout, plant and optimiser (Ceres-style: a code and a
// message; the command line decides what to print).
//   ok            the result is usable
//   singular      a law is undefined at this state (e.g. b̃ = 0 with ṽ ≠ 0 in (37))
//   diverged      the state left its bounds or stopped being finite
//   solver_failed a numerical solver (CVODE, an optimiser) failed; the message says how
//   non_finite    a computed quantity (a Lyapunov value, the reference) overflowed: the
//                 message names it
// A status is copied on every step of a rollout, so an ok status holds no string: the
// message is shared and allocated only when a status is made with one.

#include <memory>
#include <string>
#include <utility>

#include "src/names.hpp"

namespace ftstune {

enum class StatusCode { ok, singular, diverged, solver_failed, non_finite };

template <>
struct EnumNames<StatusCode> {
  static constexpr std::pair<StatusCode, const char*> list[] = {{StatusCode::ok, "ok"},
                                                                {StatusCode::singular, "singular"},
                                                                {StatusCode::diverged, "diverged"},
                                                                {StatusCode::solver_failed, "solver_failed"},
                                                                {StatusCode::non_finite, "non_finite"}};
};

class Status {
 public:
  Status() = default;
  Status(StatusCode code, std::string message)
      : code(code), message_(message.empty() ? nullptr : std::make_shared<const std::string>(std::move(message))) {}
  static Status failure(StatusCode code, std::string why) { return {code, std::move(why)}; }

  StatusCode code = StatusCode::ok;
  bool ok() const { return code == StatusCode::ok; }
  /// What failed, naming the quantity (empty when ok, unless a note was attached).
  const std::string& message() const {
    static const std::string none;
    return message_ ? *message_ : none;
  }

  friend bool operator==(const Status& s, StatusCode c) { return s.code == c; }
  friend bool operator!=(const Status& s, StatusCode c) { return s.code != c; }

 private:
  std::shared_ptr<const std::string> message_;
};

inline const char* to_string(const Status& s) { return to_string(s.code); }

}  // namespace ftstune
