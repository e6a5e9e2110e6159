#pragma once
// Timeline: named keyframe tracks plus playback settings (fps, start/end time, loop) and the
// sampling of frames A:B. Frame f is at time start + f / fps; frames run 0 .. frame_count()-1 where
// the last frame is the last one not after `end`.
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "core/animation/keyframe_track.h"

namespace cw {

class Timeline {
 public:
  explicit Timeline(std::string source = "") : source_(std::move(source)) {}

  // fps must be finite and > 0; start/end finite with end >= start. Throw cw::Error(source, ...).
  void set_fps(double fps);
  void set_range(double start, double end);
  void set_loop(bool loop) { loop_ = loop; }
  double fps() const { return fps_; }
  double start() const { return start_; }
  double end() const { return end_; }
  bool loop() const { return loop_; }
  const std::string& source() const { return source_; }

  // Validates the track; a second track with the same name is an error.
  void add_track(KeyframeTrack track);
  bool has_track(const std::string& name) const { return tracks_.count(name) != 0; }
  const KeyframeTrack& track(const std::string& name) const;  // throws when missing
  const std::map<std::string, KeyframeTrack>& tracks() const { return tracks_; }
  // Sets start/end to the earliest / latest key of all tracks (0..0 when there are none).
  void fit_range_to_tracks();

  // Track values at time t, looped when the timeline loops.
  Eigen::MatrixXd evaluate(const std::string& name, double t) const { return track(name).evaluate(t, loop_); }
  double evaluate_scalar(const std::string& name, double t) const {
    return track(name).evaluate_scalar(t, loop_);
  }

  int frame_count() const;
  double frame_time(int frame) const { return start_ + frame / fps_; }
  // Times of frames first..last inclusive; throws when first > last or either is outside 0..frame_count()-1.
  std::vector<double> frame_times(int first, int last) const;
  std::vector<double> frame_times() const { return frame_times(0, frame_count() - 1); }

 private:
  std::string source_;
  double fps_ = 24;
  double start_ = 0, end_ = 0;
  bool loop_ = false;
  std::map<std::string, KeyframeTrack> tracks_;
};

// Parses "A:B" (inclusive frame numbers, A <= B, both >= 0) or a single "A"; throws cw::Error(context, ...).
std::pair<int, int> parse_frame_range(const std::string& text, const std::string& context = "--frames");

}  // namespace cw
