// The transform engine: constraint cycling, typed values, weighted and mirrored motion, the session.
#include "app/transform/transform.h"

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace cw::app {

void AxisConstraint::press(int key_axis) {
  if (key_axis != axis) {
    axis = key_axis;
    local = false;
  } else if (!local) {
    local = true;
  } else {
    axis = -1;
    local = false;
  }
}

Eigen::Vector3d AxisConstraint::direction(const Eigen::Matrix3d& local_frame) const {
  if (axis < 0) return Eigen::Vector3d::Zero();
  return local ? Eigen::Vector3d(local_frame.col(axis).normalized()) : Eigen::Vector3d::Unit(axis);
}

std::string AxisConstraint::describe() const {
  if (axis < 0) return "";
  return std::string(local ? "local " : "") + "XYZ"[axis];
}

void NumericInput::type(char c) {
  if (c == '-') negative_ = !negative_;
  else if ((c >= '0' && c <= '9') || (c == '.' && text_.find('.') == std::string::npos)) text_ += c;
}

void NumericInput::backspace() {
  if (!text_.empty()) text_.pop_back();
  else negative_ = false;
}

double NumericInput::value() const {
  const double v = text_.empty() || text_ == "." ? 0.0 : std::strtod(text_.c_str(), nullptr);
  return negative_ ? -v : v;
}

Eigen::MatrixXd transform_points(const Eigen::MatrixXd& start, const Eigen::VectorXd& weights, const AffineMap& map,
                                 const MirrorPairs& mirror) {
  Eigen::MatrixXd motion = Eigen::MatrixXd::Zero(start.rows(), 3);
  for (Eigen::Index i = 0; i < start.rows(); ++i)
    if (weights[i] > 0.0) {
      const Eigen::Vector3d p = start.row(i).transpose();
      motion.row(i) = (weights[i] * (map(p) - p)).transpose();
    }
  if (mirror.on()) {
    const Eigen::MatrixXd own = motion;
    for (Eigen::Index i = 0; i < start.rows(); ++i) {
      const int j = mirror.partner[size_t(i)];
      if (j < 0) continue;
      if (j == i) {
        motion(i, mirror.axis) = 0.0;  // on the plane: stays on it
      } else if (weights[i] > 0.0 && weights[j] >= 0.0 && (weights[i] > weights[j] || (weights[i] == weights[j] && i < j))) {
        motion.row(j) = own.row(i);
        motion(j, mirror.axis) = -own(i, mirror.axis);
      }
    }
  }
  return start + motion;
}

TransformSession::TransformSession(TransformKind kind, Eigen::MatrixXd start, Eigen::VectorXd weights,
                                   Eigen::Vector3d pivot, Eigen::Matrix3d local_frame, MirrorPairs mirror)
    : kind_(kind), start_(std::move(start)), weights_(std::move(weights)), pivot_(pivot), frame_(local_frame),
      mirror_(std::move(mirror)) {}

AffineMap TransformSession::map() const {
  const Eigen::Vector3d axis = constraint_.direction(frame_);
  const bool typed = numeric_.active();
  switch (kind_) {
    case TransformKind::Translate:
      if (typed) return translate_by(pivot_, numeric_.value() * (constraint_.axis < 0 ? Eigen::Vector3d::UnitX() : axis));
      return have_mouse_ ? translate_map(mouse_, pivot_, constraint_, frame_) : translate_by(pivot_, Eigen::Vector3d::Zero());
    case TransformKind::Rotate: {
      if (typed) return rotate_map(pivot_, constraint_.axis < 0 ? mouse_.view_axis : axis, numeric_.value());
      if (!have_mouse_) return rotate_map(pivot_, mouse_.view_axis, 0.0);
      // The view axis points away from the eye: a clockwise turn on screen is positive about it; an
      // axis towards the eye turns the other way so the points still follow the mouse.
      const double degrees = rotate_angle_from_mouse(mouse_);
      if (constraint_.axis < 0) return rotate_map(pivot_, mouse_.view_axis, degrees);
      return rotate_map(pivot_, axis, axis.dot(mouse_.view_axis) < 0 ? -degrees : degrees);
    }
    case TransformKind::Resize: {
      const double f = typed ? numeric_.value() : have_mouse_ ? resize_factor_from_mouse(mouse_) : 1.0;
      if (constraint_.axis < 0) return resize_map(pivot_, Eigen::Vector3d::Constant(f), Eigen::Matrix3d::Identity());
      Eigen::Vector3d factors = Eigen::Vector3d::Ones();
      factors[constraint_.axis] = f;
      return resize_map(pivot_, factors, constraint_.local ? frame_ : Eigen::Matrix3d::Identity());
    }
  }
  return {};
}

Eigen::MatrixXd TransformSession::positions() const { return transform_points(start_, weights_, map(), mirror_); }

std::string TransformSession::describe() const {
  const AffineMap a = map();
  char value[96];
  const std::string about = constraint_.axis < 0 ? "" : " along " + constraint_.describe();
  switch (kind_) {
    case TransformKind::Translate:
      std::snprintf(value, sizeof value, "Move %.4g %.4g %.4g", a.translation.x(), a.translation.y(), a.translation.z());
      break;
    case TransformKind::Rotate: {
      const Eigen::AngleAxisd r(a.linear);
      std::snprintf(value, sizeof value, "Rotate %.4g deg", r.angle() * 180.0 / M_PI);
      break;
    }
    case TransformKind::Resize:
      std::snprintf(value, sizeof value, "Scale %.4g", constraint_.axis < 0 ? a.linear(0, 0) :
                    constraint_.direction(frame_).dot(a.linear * constraint_.direction(frame_)));
      break;
  }
  std::string s = value + about;
  if (numeric_.active()) s += "  [" + numeric_.text() + "]";
  return s + "   (Enter/click: confirm, Esc/right click: cancel, X/Y/Z: axis)";
}

}  // namespace cw::app
