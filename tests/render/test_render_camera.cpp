// Orbit camera math (no GL): eye placement from yaw/pitch, project / pixel_ray consistency (used by
// the editor for picking), framing keeps everything on screen, pan follows the cursor, zoom, views.
#include <gtest/gtest.h>

#include <cmath>
#include <glm/gtc/matrix_transform.hpp>

#include "core/base/error.h"
#include "render/camera.h"

namespace {

float distance_to_ray(const cw::Ray& ray, const glm::vec3& p) {
  const glm::vec3 v = p - ray.origin;
  return glm::length(v - glm::dot(v, ray.direction) * ray.direction);
}

TEST(RenderCamera, EyeFollowsYawAndPitch) {
  cw::Camera c;
  c.target = glm::vec3(1, 2, 3);
  c.distance = 5;
  c.yaw = 0;
  c.pitch = 0;
  EXPECT_NEAR(glm::length(c.eye() - glm::vec3(1, 2, 8)), 0.0f, 1e-5f);  // front: on +z
  c.yaw = 90;
  EXPECT_NEAR(glm::length(c.eye() - glm::vec3(6, 2, 3)), 0.0f, 1e-5f);  // side: on +x
  c.yaw = 0;
  c.pitch = 30;
  EXPECT_NEAR(c.eye().y - 2.0f, 5.0f * std::sin(glm::radians(30.0f)), 1e-5f);
  EXPECT_NEAR(glm::length(c.eye() - c.target), 5.0f, 1e-5f);
  // Orthonormal basis, forward towards the target, up has positive world-y.
  EXPECT_NEAR(glm::dot(c.forward(), c.right()), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::dot(c.forward(), c.up()), 0.0f, 1e-6f);
  EXPECT_NEAR(glm::length(c.up()), 1.0f, 1e-6f);
  EXPECT_GT(c.up().y, 0.0f);
  EXPECT_NEAR(glm::length(glm::normalize(c.target - c.eye()) - c.forward()), 0.0f, 1e-6f);
}

TEST(RenderCamera, ProjectAndPixelRayAreInverse) {
  cw::Camera c;
  c.target = glm::vec3(0.3f, -0.2f, 0.1f);
  c.yaw = 37;
  c.pitch = 24;
  c.distance = 4;
  const float w = 640, h = 480;
  const glm::vec3 points[] = {{0, 0, 0}, {0.5f, 0.7f, -0.3f}, {-0.9f, 0.2f, 0.4f}, {0.3f, -0.2f, 0.1f}};
  for (const glm::vec3& p : points) {
    bool in_front = false;
    const glm::vec3 s = c.project(p, w, h, &in_front);
    EXPECT_TRUE(in_front);
    const cw::Ray ray = c.pixel_ray(s.x, s.y, w, h);
    EXPECT_NEAR(glm::length(ray.direction), 1.0f, 1e-5f);
    EXPECT_LT(distance_to_ray(ray, p), 1e-4f);
  }
  // The target projects to the centre; top-left origin with y down.
  const glm::vec3 centre = c.project(c.target, w, h);
  EXPECT_NEAR(centre.x, w / 2, 1e-3f);
  EXPECT_NEAR(centre.y, h / 2, 1e-3f);
  const glm::vec3 above = c.project(c.target + 0.5f * c.up(), w, h);
  EXPECT_LT(above.y, h / 2);
  const glm::vec3 right = c.project(c.target + 0.5f * c.right(), w, h);
  EXPECT_GT(right.x, w / 2);
  // Behind the camera is reported.
  bool in_front = true;
  c.project(c.eye() - c.forward(), w, h, &in_front);
  EXPECT_FALSE(in_front);
}

TEST(RenderCamera, ProjectMatchesTheMatricesTheShadersUse) {
  cw::Camera c;
  c.yaw = -20;
  c.pitch = 10;
  c.distance = 3;
  const glm::vec3 p(0.2f, 0.4f, -0.6f);
  const glm::vec4 clip = c.projection_matrix(2.0f) * c.view_matrix() * glm::vec4(p, 1.0f);
  const glm::vec3 ndc = glm::vec3(clip) / clip.w;
  const glm::vec3 s = c.project(p, 200, 100);
  EXPECT_NEAR(s.x, (ndc.x * 0.5f + 0.5f) * 200, 1e-3f);
  EXPECT_NEAR(s.y, (0.5f - ndc.y * 0.5f) * 100, 1e-3f);
  EXPECT_NEAR(s.z, ndc.z, 1e-5f);
}

TEST(RenderCamera, FramingKeepsTheBoxOnScreenAndFillsIt) {
  for (float aspect : {0.5f, 1.0f, 2.0f}) {
    for (cw::StandardView v : {cw::StandardView::Front, cw::StandardView::Top, cw::StandardView::ThreeQuarter}) {
      cw::Camera c;
      c.set_view(v);
      const glm::vec3 lo(-1, 0, -3), hi(2, 1, 1);
      c.frame(lo, hi, aspect);
      const float w = 100 * aspect, h = 100;
      float x_lo = 1e9f, x_hi = -1e9f, y_lo = 1e9f, y_hi = -1e9f;
      for (int i = 0; i < 8; ++i) {
        const glm::vec3 corner((i & 1) ? hi.x : lo.x, (i & 2) ? hi.y : lo.y, (i & 4) ? hi.z : lo.z);
        bool in_front = false;
        const glm::vec3 s = c.project(corner, w, h, &in_front);
        EXPECT_TRUE(in_front);
        EXPECT_GE(s.x, 0);
        EXPECT_LE(s.x, w);
        EXPECT_GE(s.y, 0);
        EXPECT_LE(s.y, h);
        EXPECT_GT(s.z, -1);
        EXPECT_LT(s.z, 1);  // inside near/far
        x_lo = std::min(x_lo, s.x), x_hi = std::max(x_hi, s.x), y_lo = std::min(y_lo, s.y), y_hi = std::max(y_hi, s.y);
      }
      // Tight in at least one direction (not a tiny object in a big frame).
      EXPECT_GT(std::max((x_hi - x_lo) / w, (y_hi - y_lo) / h), 0.6f);
    }
  }
}

TEST(RenderCamera, PointFramingCentresTheProjection) {
  Eigen::MatrixXd P(4, 3);
  P << 0, 0, 0, 4, 0, 0, 0, 1, 0, 4, 1, 0.5;
  cw::Camera c;
  c.set_view(cw::StandardView::ThreeQuarter);
  c.frame(P, 1.5f);
  float x_lo = 1e9f, x_hi = -1e9f;
  for (int i = 0; i < 4; ++i) {
    const glm::vec3 s = c.project(glm::vec3(P(i, 0), P(i, 1), P(i, 2)), 150, 100);
    EXPECT_GE(s.x, 0);
    EXPECT_LE(s.x, 150);
    EXPECT_GE(s.y, 0);
    EXPECT_LE(s.y, 100);
    x_lo = std::min(x_lo, s.x);
    x_hi = std::max(x_hi, s.x);
  }
  EXPECT_NEAR(0.5f * (x_lo + x_hi), 75.0f, 4.0f);
  EXPECT_GT(x_hi - x_lo, 0.75f * 150);
}

TEST(RenderCamera, PanMovesThePointUnderTheCursor) {
  cw::Camera c;
  c.yaw = 15;
  c.pitch = 35;
  c.distance = 6;
  const float w = 800, h = 600;
  const glm::vec3 anchor = c.target;
  const glm::vec3 before = c.project(anchor, w, h);
  c.pan(40, -25, h);
  const glm::vec3 after = c.project(anchor, w, h);
  EXPECT_NEAR(after.x - before.x, 40.0f, 0.05f);
  EXPECT_NEAR(after.y - before.y, -25.0f, 0.05f);
}

TEST(RenderCamera, OrbitClampsPitchAndZoomClampsDistance) {
  cw::Camera c;
  c.pitch = 80;
  c.orbit(10, 30);
  EXPECT_FLOAT_EQ(c.pitch, 89.0f);
  c.orbit(0, -500);
  EXPECT_FLOAT_EQ(c.pitch, -89.0f);
  c.scene_radius = 1;
  c.distance = 3;
  c.zoom(0.5f);
  EXPECT_FLOAT_EQ(c.distance, 1.5f);
  c.zoom(1e-6f);
  EXPECT_FLOAT_EQ(c.distance, 0.05f);
  c.zoom(1e9f);
  EXPECT_FLOAT_EQ(c.distance, 100.0f);
  EXPECT_GT(c.near_plane(), 0.0f);
  EXPECT_GT(c.far_plane(), c.near_plane());
}

TEST(RenderCamera, StandardViewsParse) {
  EXPECT_EQ(cw::parse_standard_view("front"), cw::StandardView::Front);
  EXPECT_EQ(cw::parse_standard_view("three-quarter"), cw::StandardView::ThreeQuarter);
  EXPECT_THROW(cw::parse_standard_view("diagonal"), cw::Error);
  cw::Camera c;
  c.set_view(cw::StandardView::Top);
  EXPECT_GT(-c.forward().y, 0.99f);
}

}  // namespace
