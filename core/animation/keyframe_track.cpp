#include "core/animation/keyframe_track.h"

#include <algorithm>
#include <cmath>

#include "core/base/error.h"

namespace cw {

Interpolation parse_interpolation(const std::string& name, const std::string& context) {
  if (name == "step") return Interpolation::Step;
  if (name == "linear") return Interpolation::Linear;
  if (name == "smooth" || name == "catmull-rom") return Interpolation::Smooth;
  throw Error(context, "unknown interpolation '" + name + "' (expected step, linear or smooth)");
}

std::string interpolation_name(Interpolation interpolation) {
  switch (interpolation) {
    case Interpolation::Step: return "step";
    case Interpolation::Linear: return "linear";
    case Interpolation::Smooth: return "smooth";
  }
  return "linear";
}

KeyframeTrack::KeyframeTrack(std::string name, std::string source)
    : name_(std::move(name)), source_(std::move(source)) {}

void KeyframeTrack::add_key(double time, Eigen::MatrixXd value, Interpolation interpolation) {
  keys_.push_back({time, std::move(value), interpolation});
}

void KeyframeTrack::add_scalar_key(double time, double value, Interpolation interpolation) {
  add_key(time, Eigen::MatrixXd::Constant(1, 1, value), interpolation);
}

double KeyframeTrack::start_time() const { return keys_.empty() ? 0.0 : keys_.front().time; }
double KeyframeTrack::end_time() const { return keys_.empty() ? 0.0 : keys_.back().time; }

void KeyframeTrack::validate() const {
  const std::string who = "track '" + name_ + "'";
  if (keys_.empty()) throw Error(source_, who + " has no keys");
  for (size_t k = 0; k < keys_.size(); ++k) {
    const std::string key = who + ": key " + std::to_string(k + 1);
    if (!std::isfinite(keys_[k].time)) throw Error(source_, key + " has a NaN or infinite time");
    if (keys_[k].value.size() == 0) throw Error(source_, key + " has an empty value");
    if (!keys_[k].value.allFinite()) throw Error(source_, key + " has a NaN or infinite value");
    if (keys_[k].value.rows() != keys_[0].value.rows() || keys_[k].value.cols() != keys_[0].value.cols())
      throw Error(source_, key + " has " + std::to_string(keys_[k].value.rows()) + "x" +
                               std::to_string(keys_[k].value.cols()) + " values but key 1 has " +
                               std::to_string(keys_[0].value.rows()) + "x" + std::to_string(keys_[0].value.cols()));
    if (k > 0 && keys_[k].time == keys_[k - 1].time)
      throw Error(source_, key + " has the same time as key " + std::to_string(k) + " (" +
                               std::to_string(keys_[k].time) + ")");
    if (k > 0 && keys_[k].time < keys_[k - 1].time)
      throw Error(source_, key + " is out of order: time " + std::to_string(keys_[k].time) +
                               " comes before key " + std::to_string(k) + "'s time " +
                               std::to_string(keys_[k - 1].time));
  }
}

// Catmull-Rom tangent at key i, as a rate per unit time.
static Eigen::MatrixXd catmull_rom_tangent(const std::vector<Keyframe>& keys, size_t i) {
  const size_t last = keys.size() - 1;
  const size_t a = i == 0 ? 0 : i - 1;
  const size_t b = i == last ? last : i + 1;
  return (keys[b].value - keys[a].value) / (keys[b].time - keys[a].time);
}

Eigen::MatrixXd KeyframeTrack::evaluate(double t, bool loop) const {
  validate();
  if (!std::isfinite(t)) throw Error(source_, "track '" + name_ + "': evaluated at a NaN or infinite time");
  if (keys_.size() == 1) return keys_[0].value;
  const double t0 = keys_.front().time, t1 = keys_.back().time;
  if (loop) {
    const double span = t1 - t0;
    t = t0 + std::fmod(t - t0, span);
    if (t < t0) t += span;
  }
  if (t <= t0) return keys_.front().value;
  if (t >= t1) return keys_.back().value;
  // Segment i with keys[i].time <= t < keys[i+1].time.
  const auto after = std::upper_bound(keys_.begin(), keys_.end(), t,
                                      [](double time, const Keyframe& key) { return time < key.time; });
  const size_t i = static_cast<size_t>(after - keys_.begin()) - 1;
  const Keyframe& k0 = keys_[i];
  const Keyframe& k1 = keys_[i + 1];
  const double dt = k1.time - k0.time;
  const double u = (t - k0.time) / dt;
  switch (k0.interpolation) {
    case Interpolation::Step: return k0.value;
    case Interpolation::Linear: return (1 - u) * k0.value + u * k1.value;
    case Interpolation::Smooth: {
      // Cubic Hermite basis; tangents scaled by the segment duration.
      const double u2 = u * u, u3 = u2 * u;
      const double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u;
      const double h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
      return h00 * k0.value + h10 * dt * catmull_rom_tangent(keys_, i) + h01 * k1.value +
             h11 * dt * catmull_rom_tangent(keys_, i + 1);
    }
  }
  return k0.value;
}

double KeyframeTrack::evaluate_scalar(double t, bool loop) const {
  validate();
  if (keys_[0].value.size() != 1)
    throw Error(source_, "track '" + name_ + "' holds " + std::to_string(keys_[0].value.rows()) + "x" +
                             std::to_string(keys_[0].value.cols()) + " values, not scalars");
  return evaluate(t, loop)(0, 0);
}

}  // namespace cw
