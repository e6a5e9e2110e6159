#include "app/autosave.h"

#include <cmath>

#include "core/base/error.h"

namespace cw::app {

void AutosaveSchedule::set_delay(double seconds, const std::string& what) {
  if (!(seconds >= 0.0 && seconds <= kMaxDelay))
    throw Error(what, "the autosave delay is seconds between 0 (off) and 86400, not " + std::to_string(seconds));
  delay_ = seconds;
}

void AutosaveSchedule::observe(unsigned long state, Clock::time_point now) {
  if (seen_ && *seen_ == state) return;
  seen_ = state;
  changed_at_ = now;
}

bool AutosaveSchedule::due(bool modified, Clock::time_point now) const {
  if (!modified || delay_ <= 0.0 || !seen_ || holds(*seen_)) return false;
  return std::chrono::duration<double>(now - changed_at_).count() >= delay_;
}

}  // namespace cw::app
