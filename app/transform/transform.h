#pragma once
// One modal transform of selected control points, in the manner of Blender's editors/transform: a
// mode (translate.cpp, rotate.cpp, resize.cpp) turns the mouse or a typed number into an affine map
// about a pivot, an axis constraint (X / Y / Z, pressed twice: the local axis) restricts it, and the
// map moves every point by its soft-selection weight w times its motion,
//   p' = p + w (A(p) - p),        A(p) = pivot + L (p - pivot) + t,
// then mirror editing gives each point's partner the mirrored motion (the point with the larger
// weight drives the pair; a point on the plane keeps its coordinate across it). The session never
// touches the scene: the editor previews positions() through a converter (transform_convert.h) and
// commits one edit command on confirm, or restores the start positions exactly on cancel.
#include <Eigen/Core>
#include <string>
#include <vector>

namespace cw::app {

enum class TransformKind { Translate, Rotate, Resize };

struct AffineMap {
  Eigen::Matrix3d linear = Eigen::Matrix3d::Identity();
  Eigen::Vector3d translation = Eigen::Vector3d::Zero();
  Eigen::Vector3d pivot = Eigen::Vector3d::Zero();
  Eigen::Vector3d operator()(const Eigen::Vector3d& p) const { return pivot + linear * (p - pivot) + translation; }
};

// What the mouse did, as the view sees it (pixels relative to the view, y down).
struct TransformMouse {
  Eigen::Vector2d pivot_screen = Eigen::Vector2d::Zero();
  Eigen::Vector2d start = Eigen::Vector2d::Zero(), current = Eigen::Vector2d::Zero();
  // Points under start / current on the plane through the pivot facing the camera.
  Eigen::Vector3d start_point = Eigen::Vector3d::Zero(), current_point = Eigen::Vector3d::Zero();
  Eigen::Vector3d view_axis = Eigen::Vector3d(0, 0, -1);  // from the eye into the screen, unit
};

// Axis constraint: none, a world axis, or the local frame's axis. Pressing an axis key cycles
// world -> local -> none for that axis; another axis starts at world.
struct AxisConstraint {
  int axis = -1;  // -1 none, 0..2
  bool local = false;
  void press(int key_axis);
  // The constraint's direction in world space (unit); the local frame's columns are its axes.
  Eigen::Vector3d direction(const Eigen::Matrix3d& local_frame) const;
  std::string describe() const;  // "", "along X", "along local Z"
};

// Typed value: digits, '.', '-' (toggles the sign anywhere), backspace.
class NumericInput {
 public:
  void type(char c);
  void backspace();
  bool active() const { return !text_.empty() || negative_; }
  double value() const;  // 0 for "" or "-"
  std::string text() const { return (negative_ ? "-" : "") + text_; }

 private:
  std::string text_;
  bool negative_ = false;
};

// The modes (one file each): the map for a mouse motion or a typed value under a constraint.
AffineMap translate_map(const TransformMouse& m, const Eigen::Vector3d& pivot, const AxisConstraint& c,
                        const Eigen::Matrix3d& frame);
AffineMap translate_by(const Eigen::Vector3d& pivot, const Eigen::Vector3d& delta);
double rotate_angle_from_mouse(const TransformMouse& m);  // degrees, positive clockwise on screen
AffineMap rotate_map(const Eigen::Vector3d& pivot, const Eigen::Vector3d& axis, double degrees);
double resize_factor_from_mouse(const TransformMouse& m);
AffineMap resize_map(const Eigen::Vector3d& pivot, const Eigen::Vector3d& factors, const Eigen::Matrix3d& frame);

// Mirror editing: partner per point (core/geometry/mirror_partners.h), the plane's axis; empty = off.
struct MirrorPairs {
  std::vector<int> partner;
  int axis = -1;
  bool on() const { return axis >= 0 && !partner.empty(); }
};

// p' for every point (rows of `start`), weights w (0 = stays, 1 = follows A fully; negative = locked:
// stays even as a mirror partner).
Eigen::MatrixXd transform_points(const Eigen::MatrixXd& start, const Eigen::VectorXd& weights, const AffineMap& map,
                                 const MirrorPairs& mirror);

class TransformSession {
 public:
  TransformSession(TransformKind kind, Eigen::MatrixXd start, Eigen::VectorXd weights, Eigen::Vector3d pivot,
                   Eigen::Matrix3d local_frame, MirrorPairs mirror);

  TransformKind kind() const { return kind_; }
  const Eigen::MatrixXd& start() const { return start_; }
  const Eigen::Vector3d& pivot() const { return pivot_; }
  const AxisConstraint& constraint() const { return constraint_; }
  const Eigen::Matrix3d& local_frame() const { return frame_; }
  const Eigen::VectorXd& weights() const { return weights_; }
  void set_weights(Eigen::VectorXd weights) { weights_ = std::move(weights); }

  void press_axis(int axis) { constraint_.press(axis); }
  NumericInput& numeric() { return numeric_; }
  void set_mouse(const TransformMouse& mouse) { mouse_ = mouse, have_mouse_ = true; }

  AffineMap map() const;              // from the typed value if any, else the mouse
  Eigen::MatrixXd positions() const;  // transform_points(start, weights, map(), mirror)
  std::string describe() const;       // status line: "Rotate 30 deg about local Z"

 private:
  TransformKind kind_;
  Eigen::MatrixXd start_;
  Eigen::VectorXd weights_;
  Eigen::Vector3d pivot_;
  Eigen::Matrix3d frame_;
  MirrorPairs mirror_;
  AxisConstraint constraint_;
  NumericInput numeric_;
  TransformMouse mouse_;
  bool have_mouse_ = false;
};

}  // namespace cw::app
