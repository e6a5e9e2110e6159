#pragma once
// Orbit camera: the eye sits on a sphere of radius `distance` around `target`, placed by `yaw` (about
// the world +y axis, degrees; 0 = eye on +z looking towards -z) and `pitch` (elevation, degrees,
// positive = looking down from above). World up is +y. Perspective projection with vertical field of
// view `fov_y`, near/far planes derived from the framed scene size so depth precision stays good.
// Pixel coordinates used by project()/pixel_ray() have their origin at the TOP-LEFT of the viewport
// with y growing down (GLFW cursor / ImGui convention), in the same units as the viewport size given.
#include <Eigen/Core>
#include <glm/glm.hpp>

namespace cw {

enum class StandardView { Front, Back, Side, Top, ThreeQuarter };

// "front", "back", "side", "top", "three-quarter"; throws cw::Error on an unknown name.
StandardView parse_standard_view(const char* name);

struct Ray {
  glm::vec3 origin;
  glm::vec3 direction;  // unit length
};

class Camera {
 public:
  glm::vec3 target{0.0f};
  float yaw = 35.0f;        // degrees
  float pitch = 20.0f;      // degrees, clamped to (-89, 89)
  float distance = 3.0f;    // eye-to-target
  float fov_y = 35.0f;      // degrees
  float scene_radius = 1.0f;  // set by frame(); drives near/far

  // Rotate around the target by the given angles (degrees). Pitch is clamped.
  void orbit(float delta_yaw, float delta_pitch);
  // Move target and eye in the view plane by a pixel delta, so the point under the cursor follows
  // it (at the target's depth). viewport_height in pixels.
  void pan(float dx_pixels, float dy_pixels, float viewport_height);
  // Multiply the distance by `factor` (< 1 zooms in), clamped to a sane range.
  void zoom(float factor);
  // Centre on the box and choose the smallest distance at which the whole box is visible at
  // `aspect` (w/h) for the CURRENT yaw/pitch, with a small margin (so set the view first).
  void frame(const glm::vec3& box_min, const glm::vec3& box_max, float aspect = 1.0f);
  // Tighter framing of a point set (#P x 3, e.g. the deformed mesh plus the posed cage): centres the
  // points' projection and fits them, for the current yaw/pitch. Empty P leaves the camera as is.
  void frame(const Eigen::MatrixXd& P, float aspect = 1.0f);
  // Set yaw/pitch of a standard view (keeps target/distance).
  void set_view(StandardView view);

  glm::vec3 eye() const;
  glm::vec3 forward() const;  // unit, eye -> target
  glm::vec3 right() const;    // unit
  glm::vec3 up() const;       // unit, camera up
  float near_plane() const;
  float far_plane() const;
  glm::mat4 view_matrix() const;
  glm::mat4 projection_matrix(float aspect) const;  // aspect = width / height

  // Screen position of a world point: x, y in pixels (top-left origin), z = NDC depth in [-1,1]
  // (> 1 or w <= 0 means behind the camera / beyond far: check in_front).
  glm::vec3 project(const glm::vec3& world, float viewport_width, float viewport_height,
                    bool* in_front = nullptr) const;
  // World-space ray from the eye through pixel (x, y) (top-left origin; pixel centres at +0.5).
  Ray pixel_ray(float x, float y, float viewport_width, float viewport_height) const;
};

}  // namespace cw
