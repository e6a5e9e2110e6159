#pragma once
// Keyframe track: keys (time, value) and their interpolation, evaluated at any time t.
// A value is a matrix: a control-point pose (#points x 3: cage, lattice, polyline, bone rotations)
// or a scalar parameter (1 x 1: twist k, taper, bend angle, falloff k, ...). All keys of a track have
// the same shape. Each key carries the interpolation of the segment that starts at it:
//   Step    value of the key until the next key,
//   Linear  (1-u) p_i + u p_{i+1},  u = (t - t_i) / (t_{i+1} - t_i),
//   Smooth  cubic Hermite with Catmull-Rom tangents m_i = (p_{i+1} - p_{i-1}) / (t_{i+1} - t_{i-1})
//           (one-sided differences at the first / last key); passes through every key and is C1.
// Outside [first key, last key] the track is clamped, or, when looped, t is wrapped into that range.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace cw {

enum class Interpolation { Step, Linear, Smooth };

// "step", "linear", "smooth" (also "catmull-rom"); throws cw::Error(context, ...) otherwise.
Interpolation parse_interpolation(const std::string& name, const std::string& context = "");
std::string interpolation_name(Interpolation interpolation);

struct Keyframe {
  double time = 0;
  Eigen::MatrixXd value;
  Interpolation interpolation = Interpolation::Linear;  // of the segment [this key, next key]
};

class KeyframeTrack {
 public:
  // `name` and `source` (the file the keys came from) prefix every error message.
  explicit KeyframeTrack(std::string name = "", std::string source = "");

  const std::string& name() const { return name_; }
  const std::string& source() const { return source_; }
  void set_source(std::string source) { source_ = std::move(source); }

  // Appends a key; call validate() (or evaluate) to check order and shape.
  void add_key(double time, Eigen::MatrixXd value, Interpolation interpolation = Interpolation::Linear);
  void add_scalar_key(double time, double value, Interpolation interpolation = Interpolation::Linear);

  const std::vector<Keyframe>& keys() const { return keys_; }
  int size() const { return static_cast<int>(keys_.size()); }
  bool empty() const { return keys_.empty(); }
  double start_time() const;  // time of the first key (0 when empty)
  double end_time() const;    // time of the last key (0 when empty)
  Eigen::Index rows() const { return keys_.empty() ? 0 : keys_[0].value.rows(); }
  Eigen::Index cols() const { return keys_.empty() ? 0 : keys_[0].value.cols(); }

  // Throws cw::Error("<source>", "track '<name>': key K ...") for no keys, a NaN/infinite time or
  // value, times not strictly increasing (out of order or duplicated), or a shape different from key 1.
  // K is 1-based, as in the scene file's key list.
  void validate() const;

  // Value at time t (validates first). loop wraps t into [start_time, end_time).
  Eigen::MatrixXd evaluate(double t, bool loop = false) const;
  double evaluate_scalar(double t, bool loop = false) const;  // track of 1x1 values

 private:
  std::string name_;
  std::string source_;
  std::vector<Keyframe> keys_;
};

}  // namespace cw
