#pragma once
// A point dragged in the view plane through its anchor (the plane facing the camera): the tools turn
// the mouse's view-plane point into the step to apply since the last update, so a drag applied in
// merged steps adds up to the mouse's motion.
#include <Eigen/Core>
#include <optional>

namespace cw::app {

class ViewPlaneDrag {
 public:
  // `hit`: the view-plane point under the press (none: the anchor).
  void start(const Eigen::Vector3d& anchor, const std::optional<Eigen::Vector3d>& hit) {
    anchor_ = anchor;
    start_hit_ = hit ? *hit : anchor;
    applied_.setZero();
  }
  const Eigen::Vector3d& anchor() const { return anchor_; }
  Eigen::Vector3d total(const Eigen::Vector3d& point) const { return point - start_hit_; }
  // The step from what was applied so far to `total`, which then counts as applied.
  Eigen::Vector3d advance(const Eigen::Vector3d& total) {
    const Eigen::Vector3d step = total - applied_;
    applied_ = total;
    return step;
  }

 private:
  Eigen::Vector3d anchor_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d start_hit_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d applied_ = Eigen::Vector3d::Zero();
};

}  // namespace cw::app
