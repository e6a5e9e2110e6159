#pragma once
// When the editor autosaves: once the document has been left alone for `delay` seconds after a change
// (a drag merges into one history state per frame, so the clock restarts while it lasts), and once per
// history state. The writing itself is app/recovery_files.h. No GL, no ImGui.
#include <chrono>
#include <optional>
#include <string>

namespace cw::app {

class AutosaveSchedule {
 public:
  using Clock = std::chrono::steady_clock;
  static constexpr double kDefaultDelay = 30.0;  // seconds
  static constexpr double kMaxDelay = 86400.0;

  // Seconds of idle after a change; 0 turns autosave off. Throws cw::Error outside [0, kMaxDelay]
  // (NaN included), naming `what` (the option or script line).
  void set_delay(double seconds, const std::string& what = "autosave");
  double delay() const { return delay_; }

  // Called every tick with the history's state: a state not seen before restarts the idle clock.
  void observe(unsigned long state, Clock::time_point now);
  // True when a modified document's current state has been idle for the delay and is not written yet.
  bool due(bool modified, Clock::time_point now) const;
  // The recovery file now holds `state` (or, after forget(), nothing: the document is clean).
  void written(unsigned long state) { written_ = state; }
  void forget() { written_.reset(); }
  bool holds(unsigned long state) const { return written_ && *written_ == state; }
  bool holds_anything() const { return written_.has_value(); }

 private:
  double delay_ = kDefaultDelay;
  std::optional<unsigned long> seen_, written_;
  Clock::time_point changed_at_{};
};

}  // namespace cw::app
