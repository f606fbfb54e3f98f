#pragma once
// How a rollout ends, per lane (a plain scalar has one): the failure's code, step and rows, and
// its message in parts that are static texts or owned by a status, so a failing lane costs no
// allocation inside the loop. RolloutEnd::result() is the one place the message is composed.

#include <array>
#include <string>
#include <type_traits>

#include "src/lanes.hpp"
#include "src/status.hpp"
#include "src/step_record.hpp"

namespace ftstune {

/// The status message of a rollout that left the bounds.
inline constexpr const char* kLeftBounds =
    "state left the bounds (options.max_position_error / max_angular_velocity) or is not finite";

/// The status message of a reference that overflowed at step j.
inline std::string reference_overflow_message(long j) {
  return "the reference b_d(t) or its derivatives overflow at step " + std::to_string(j) +
         " (trajectory parameters too large)";
}

/// How one rollout ended.
struct RolloutEnd {
  bool stopped = false;
  StatusCode code = StatusCode::ok;
  const char* prefix = "";     // "initial state: ", "at the predicted step k+1: ", ...
  const char* text = nullptr;  // a static message, or nullptr: detail's
  Status detail;               // a law's status or a solver's message (plain scalars)
  const char* suffix = "";     // " is not finite (overflow)"
  long step = -1, rows = 0, state_rows = 0;
  long reference_step = -1;    // the reference overflowed at this step

  /// What rollout() returns for this end.
  RolloutResult result() const {
    if (reference_step >= 0)
      return RolloutResult::failed(StatusCode::non_finite, reference_overflow_message(reference_step), 0, 0, false);
    RolloutResult r;
    r.step = step;
    r.rows = rows;
    r.state_rows = state_rows;
    if (stopped) r.status = Status::failure(code, std::string(prefix) + (text ? text : detail.message().c_str()) + suffix);
    return r;
  }
};

/// Each lane's end, filled as the lanes stop; `running` holds the lanes not stopped yet.
template <class T>
struct RolloutEnds {
  static constexpr int W = lane_traits<T>::lanes;
  mask_t<T> running = mask_t<T>(true);
  std::array<RolloutEnd, W> end{};

  /// The running lanes of m stop: (code, prefix + text + suffix) at `step`, after `rows`
  /// complete rows, `state_rows` rows holding a state.
  void stop(const mask_t<T>& m, StatusCode code, const char* prefix, const char* text, long step, long rows,
            long state_rows, const char* suffix = "") {
    const mask_t<T> now = m && running;
    if (none(now)) return;
    for (int l = 0; l < W; ++l)
      if (lane_of(now, l)) {
        RolloutEnd& e = end[static_cast<size_t>(l)];
        e.stopped = true;
        e.code = code;
        e.prefix = prefix;
        e.text = text;
        e.suffix = suffix;
        e.step = step;
        e.rows = rows;
        e.state_rows = state_rows;
      }
    running = running && !m;
  }

  /// The running lanes that failed in `law` stop with its code and message, prefixed by at[l].
  void stop_law(const law_status_t<T>& law, const std::array<const char*, W>& at, long step, long rows,
                long state_rows) {
    const mask_t<T> now = !ok_mask(law) && running;
    if (none(now)) return;
    for (int l = 0; l < W; ++l)
      if (lane_of(now, l)) {
        RolloutEnd& e = end[static_cast<size_t>(l)];
        e.stopped = true;
        e.code = failure_code(law, l);
        e.prefix = at[static_cast<size_t>(l)];
        e.text = failure_text(law, l);
        if constexpr (std::is_same_v<law_status_t<T>, Status>) e.detail = law;
        e.suffix = "";
        e.step = step;
        e.rows = rows;
        e.state_rows = state_rows;
      }
    running = running && ok_mask(law);
  }

  /// Every lane stops with a message that is not static (a solver's: plain scalars only).
  void stop_all(Status why, long step, long rows, long state_rows) {
    for (RolloutEnd& e : end) {
      e = RolloutEnd{};
      e.stopped = true;
      e.code = why.code;
      e.detail = why;
      e.step = step;
      e.rows = rows;
      e.state_rows = state_rows;
    }
    running = mask_t<T>(false);
  }

  /// Every lane stops before step 0: the reference overflowed at step j.
  void stop_reference(long j) {
    stop(mask_t<T>(true), StatusCode::non_finite, "", "", 0, 0, 0);
    for (RolloutEnd& e : end) e.reference_step = j;
  }

  /// The lanes still running completed `rows` rows.
  void complete(long rows) {
    for (int l = 0; l < W; ++l)
      if (lane_of(running, l)) {
        RolloutEnd& e = end[static_cast<size_t>(l)];
        e = RolloutEnd{};
        e.rows = e.state_rows = rows;
      }
  }
};

}  // namespace ftstune
