#include "render/camera.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <glm/gtc/matrix_transform.hpp>
#include <string>

#include "core/base/error.h"

namespace cw {

StandardView parse_standard_view(const char* name) {
  const std::string s = name ? name : "";
  if (s == "front") return StandardView::Front;
  if (s == "back") return StandardView::Back;
  if (s == "side") return StandardView::Side;
  if (s == "top") return StandardView::Top;
  if (s == "three-quarter" || s == "threequarter" || s == "3/4") return StandardView::ThreeQuarter;
  throw Error("--view", "unknown view '" + s + "' (use front, back, side, top or three-quarter)");
}

void Camera::orbit(float delta_yaw, float delta_pitch) {
  yaw = std::fmod(yaw + delta_yaw, 360.0f);
  pitch = std::clamp(pitch + delta_pitch, -89.0f, 89.0f);
}

void Camera::pan(float dx_pixels, float dy_pixels, float viewport_height) {
  // World size of one pixel at the target's depth.
  const float world_per_pixel =
      2.0f * distance * std::tan(glm::radians(fov_y) * 0.5f) / std::max(viewport_height, 1.0f);
  target += (-dx_pixels * right() + dy_pixels * up()) * world_per_pixel;
}

void Camera::zoom(float factor) {
  const float r = std::max(scene_radius, 1e-6f);
  distance = std::clamp(distance * factor, 0.05f * r, 100.0f * r);
}

void Camera::frame(const glm::vec3& box_min, const glm::vec3& box_max, float aspect) {
  target = 0.5f * (box_min + box_max);
  scene_radius = std::max(0.5f * glm::length(box_max - box_min), 1e-6f);
  // Smallest distance at which all 8 box corners project inside the viewport (with a margin) for
  // the current orientation: corner p (relative to target) at depth d + p.f needs
  // |p.r| <= (d + p.f) tan(half_h) and |p.u| <= (d + p.f) tan(half_v).
  const float margin = 0.88f;
  const float tan_v = std::tan(glm::radians(fov_y) * 0.5f) * margin;
  const float tan_h = tan_v * std::max(aspect, 1e-3f);
  const glm::vec3 f = forward(), r = right(), u = up();
  float d = 0.0f;
  for (int i = 0; i < 8; ++i) {
    const glm::vec3 corner((i & 1) ? box_max.x : box_min.x, (i & 2) ? box_max.y : box_min.y,
                           (i & 4) ? box_max.z : box_min.z);
    const glm::vec3 p = corner - target;
    d = std::max(d, std::abs(glm::dot(p, r)) / tan_h - glm::dot(p, f));
    d = std::max(d, std::abs(glm::dot(p, u)) / tan_v - glm::dot(p, f));
  }
  // Never inside the bounding sphere (near plane, orbiting).
  distance = std::max(d, 1.05f * scene_radius);
}

void Camera::frame(const Eigen::MatrixXd& P, float aspect) {
  if (P.rows() == 0 || P.cols() != 3) return;
  const Eigen::Vector3d lo = P.colwise().minCoeff(), hi = P.colwise().maxCoeff();
  target = glm::vec3(0.5 * (lo + hi).x(), 0.5 * (lo + hi).y(), 0.5 * (lo + hi).z());
  scene_radius = std::max(0.5f * static_cast<float>((hi - lo).norm()), 1e-6f);
  const float margin = 0.88f;
  const float tan_v = std::tan(glm::radians(fov_y) * 0.5f) * margin;
  const float tan_h = tan_v * std::max(aspect, 1e-3f);
  const glm::vec3 f = forward(), r = right(), u = up();
  // Two rounds: fit the distance, then recentre on the projected extents and refit.
  for (int round = 0; round < 2; ++round) {
    float d = 0.0f;
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      const glm::vec3 p = glm::vec3(P(i, 0), P(i, 1), P(i, 2)) - target;
      d = std::max(d, std::abs(glm::dot(p, r)) / tan_h - glm::dot(p, f));
      d = std::max(d, std::abs(glm::dot(p, u)) / tan_v - glm::dot(p, f));
    }
    distance = std::max(d, 0.3f * scene_radius);
    if (round == 1) break;
    // Projected extents (as tangents of the view angle) of the points, then shift the target so they
    // are centred, at the target's depth.
    float x_lo = 1e30f, x_hi = -1e30f, y_lo = 1e30f, y_hi = -1e30f;
    for (Eigen::Index i = 0; i < P.rows(); ++i) {
      const glm::vec3 p = glm::vec3(P(i, 0), P(i, 1), P(i, 2)) - target;
      const float depth = std::max(distance + glm::dot(p, f), 1e-6f);
      x_lo = std::min(x_lo, glm::dot(p, r) / depth);
      x_hi = std::max(x_hi, glm::dot(p, r) / depth);
      y_lo = std::min(y_lo, glm::dot(p, u) / depth);
      y_hi = std::max(y_hi, glm::dot(p, u) / depth);
    }
    target += distance * (0.5f * (x_lo + x_hi) * r + 0.5f * (y_lo + y_hi) * u);
  }
}

void Camera::set_view(StandardView view) {
  switch (view) {
    case StandardView::Front: yaw = 0.0f; pitch = 0.0f; break;
    case StandardView::Back: yaw = 180.0f; pitch = 0.0f; break;
    case StandardView::Side: yaw = 90.0f; pitch = 0.0f; break;
    case StandardView::Top: yaw = 0.0f; pitch = 89.0f; break;
    case StandardView::ThreeQuarter: yaw = 35.0f; pitch = 20.0f; break;
  }
}

glm::vec3 Camera::forward() const {
  const float y = glm::radians(yaw), p = glm::radians(pitch);
  // Eye direction from the target is (sin y cos p, sin p, cos y cos p); forward points back.
  return -glm::vec3(std::sin(y) * std::cos(p), std::sin(p), std::cos(y) * std::cos(p));
}
glm::vec3 Camera::right() const { return glm::normalize(glm::cross(forward(), glm::vec3(0, 1, 0))); }
glm::vec3 Camera::up() const { return glm::cross(right(), forward()); }
glm::vec3 Camera::eye() const { return target - distance * forward(); }

float Camera::near_plane() const { return std::max(distance - 4.0f * scene_radius, distance * 0.01f); }
float Camera::far_plane() const { return distance + 8.0f * scene_radius; }

glm::mat4 Camera::view_matrix() const { return glm::lookAt(eye(), target, up()); }

glm::mat4 Camera::projection_matrix(float aspect) const {
  return glm::perspective(glm::radians(fov_y), std::max(aspect, 1e-6f), near_plane(), far_plane());
}

glm::vec3 Camera::project(const glm::vec3& world, float w, float h, bool* in_front) const {
  const glm::vec4 clip = projection_matrix(w / std::max(h, 1.0f)) * view_matrix() * glm::vec4(world, 1.0f);
  if (in_front) *in_front = clip.w > 1e-9f;
  const float inv_w = std::abs(clip.w) > 1e-12f ? 1.0f / clip.w : 0.0f;
  const glm::vec3 ndc = glm::vec3(clip) * inv_w;
  return {(ndc.x * 0.5f + 0.5f) * w, (0.5f - ndc.y * 0.5f) * h, ndc.z};
}

Ray Camera::pixel_ray(float x, float y, float w, float h) const {
  const float ndc_x = 2.0f * x / std::max(w, 1.0f) - 1.0f;
  const float ndc_y = 1.0f - 2.0f * y / std::max(h, 1.0f);
  const float t = std::tan(glm::radians(fov_y) * 0.5f);
  const float aspect = w / std::max(h, 1.0f);
  const glm::vec3 dir = glm::normalize(forward() + ndc_x * t * aspect * right() + ndc_y * t * up());
  return {eye(), dir};
}

}  // namespace cw
