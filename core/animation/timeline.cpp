#include "core/animation/timeline.h"

#include <cmath>
#include <cstdlib>

#include "core/base/error.h"

namespace cw {

void Timeline::set_fps(double fps) {
  if (!std::isfinite(fps) || fps <= 0)
    throw Error(source_, "fps must be a positive number, got " + std::to_string(fps));
  fps_ = fps;
}

void Timeline::set_range(double start, double end) {
  if (!std::isfinite(start) || !std::isfinite(end)) throw Error(source_, "start/end time must be finite");
  if (end < start)
    throw Error(source_, "end time " + std::to_string(end) + " is before start time " + std::to_string(start));
  start_ = start;
  end_ = end;
}

void Timeline::add_track(KeyframeTrack track) {
  if (track.source().empty()) track.set_source(source_);
  track.validate();
  const std::string name = track.name();
  if (tracks_.count(name)) throw Error(source_, "two tracks are named '" + name + "'");
  tracks_.emplace(name, std::move(track));
}

const KeyframeTrack& Timeline::track(const std::string& name) const {
  auto it = tracks_.find(name);
  if (it == tracks_.end()) throw Error(source_, "no track named '" + name + "'");
  return it->second;
}

void Timeline::fit_range_to_tracks() {
  if (tracks_.empty()) {
    set_range(0, 0);
    return;
  }
  double lo = tracks_.begin()->second.start_time(), hi = tracks_.begin()->second.end_time();
  for (const auto& [name, track] : tracks_) {
    lo = std::min(lo, track.start_time());
    hi = std::max(hi, track.end_time());
  }
  set_range(lo, hi);
}

int Timeline::frame_count() const {
  // A tiny tolerance so that end = start + n / fps gives n + 1 frames despite rounding.
  const double frames = std::floor((end_ - start_) * fps_ + 1e-9) + 1;
  if (frames > 1e7)
    throw Error(source_, "timeline has " + std::to_string(frames) + " frames (more than 10 million)");
  return static_cast<int>(frames);
}

std::vector<double> Timeline::frame_times(int first, int last) const {
  const int count = frame_count();
  if (first > last)
    throw Error(source_, "frame range " + std::to_string(first) + ":" + std::to_string(last) + " is empty");
  if (first < 0 || last >= count)
    throw Error(source_, "frame range " + std::to_string(first) + ":" + std::to_string(last) +
                             " is outside the timeline's frames 0:" + std::to_string(count - 1));
  std::vector<double> times;
  times.reserve(static_cast<size_t>(last - first + 1));
  for (int f = first; f <= last; ++f) times.push_back(frame_time(f));
  return times;
}

static int parse_frame_number(const std::string& text, const std::string& whole, const std::string& context) {
  if (text.empty()) throw Error(context, "'" + whole + "' is not a frame range A:B");
  char* end = nullptr;
  const long value = std::strtol(text.c_str(), &end, 10);
  if (*end != '\0' || value < 0 || value > 100000000)
    throw Error(context, "'" + whole + "' is not a frame range A:B of non-negative frame numbers");
  return static_cast<int>(value);
}

std::pair<int, int> parse_frame_range(const std::string& text, const std::string& context) {
  const auto colon = text.find(':');
  if (colon == std::string::npos) {
    const int f = parse_frame_number(text, text, context);
    return {f, f};
  }
  const int a = parse_frame_number(text.substr(0, colon), text, context);
  const int b = parse_frame_number(text.substr(colon + 1), text, context);
  if (a > b) throw Error(context, "frame range '" + text + "' ends before it starts");
  return {a, b};
}

}  // namespace cw
