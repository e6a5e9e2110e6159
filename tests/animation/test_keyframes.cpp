// Keyframe tracks and the timeline: interpolation values against the formulas, clamping/looping,
// and every validation error.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/base/error.h"
#include "core/animation/keyframe_track.h"
#include "core/animation/timeline.h"

using namespace cw;

static std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(KeyframeTrack, LinearMidpointsOfScalarsAndPoses) {
  KeyframeTrack s("twist");
  s.add_scalar_key(0.0, 1.0);
  s.add_scalar_key(2.0, 5.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(1.0), 3.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(0.5), 2.0);

  Eigen::MatrixXd a(2, 3), b(2, 3);
  a << 0, 0, 0, 1, 2, 3;
  b << 2, 4, 6, -1, 0, 7;
  KeyframeTrack pose("cage");
  pose.add_key(1.0, a);
  pose.add_key(3.0, b);
  const Eigen::MatrixXd mid = pose.evaluate(2.0);
  EXPECT_TRUE(mid.isApprox(0.5 * (a + b), 1e-15));
  const Eigen::MatrixXd quarter = pose.evaluate(1.5);
  EXPECT_TRUE(quarter.isApprox(0.75 * a + 0.25 * b, 1e-15));
}

TEST(KeyframeTrack, ClampsOutsideAndLoops) {
  KeyframeTrack s("k");
  s.add_scalar_key(1.0, 10.0);
  s.add_scalar_key(3.0, 30.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(-5.0), 10.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(9.0), 30.0);
  // Loop: period 2 starting at 1.
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(3.5, true), s.evaluate_scalar(1.5));
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(0.5, true), s.evaluate_scalar(2.5));
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(7.25, true), 10.0 + 20.0 * 0.125);
}

TEST(KeyframeTrack, SingleKeyIsConstant) {
  KeyframeTrack s("k");
  s.add_scalar_key(2.0, 4.0, Interpolation::Smooth);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(-1), 4.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(10, true), 4.0);
}

TEST(KeyframeTrack, StepHoldsUntilNextKey) {
  KeyframeTrack s("k");
  s.add_scalar_key(0.0, 1.0, Interpolation::Step);
  s.add_scalar_key(1.0, 7.0, Interpolation::Step);
  s.add_scalar_key(2.0, -3.0, Interpolation::Step);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(0.0), 1.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(0.999), 1.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(1.0), 7.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(1.5), 7.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(2.0), -3.0);
}

TEST(KeyframeTrack, CatmullRomPassesThroughKeysAndHasTextbookMidpoint) {
  const double p[4] = {0.0, 1.0, 4.0, 2.0};
  KeyframeTrack s("k");
  for (int i = 0; i < 4; ++i) s.add_scalar_key(i, p[i], Interpolation::Smooth);
  for (int i = 0; i < 4; ++i) EXPECT_DOUBLE_EQ(s.evaluate_scalar(i), p[i]);
  // Uniform Catmull-Rom at u = 1/2 of the middle segment: (-p0 + 9 p1 + 9 p2 - p3) / 16.
  EXPECT_NEAR(s.evaluate_scalar(1.5), (-p[0] + 9 * p[1] + 9 * p[2] - p[3]) / 16.0, 1e-14);
  // General u: 0.5 * (2 p1 + (-p0 + p2) u + (2p0 - 5p1 + 4p2 - p3) u^2 + (-p0 + 3p1 - 3p2 + p3) u^3).
  const double u = 0.3;
  const double textbook = 0.5 * (2 * p[1] + (-p[0] + p[2]) * u + (2 * p[0] - 5 * p[1] + 4 * p[2] - p[3]) * u * u +
                                 (-p[0] + 3 * p[1] - 3 * p[2] + p[3]) * u * u * u);
  EXPECT_NEAR(s.evaluate_scalar(1.3), textbook, 1e-14);
}

TEST(KeyframeTrack, CatmullRomIsC1AtInteriorKeys) {
  KeyframeTrack s("k");
  const double t[4] = {0.0, 0.5, 2.0, 2.5};
  const double v[4] = {1.0, -2.0, 3.0, 0.0};
  for (int i = 0; i < 4; ++i) s.add_scalar_key(t[i], v[i], Interpolation::Smooth);
  const double h = 1e-6;
  for (int i = 1; i < 3; ++i) {
    const double left = (s.evaluate_scalar(t[i]) - s.evaluate_scalar(t[i] - h)) / h;
    const double right = (s.evaluate_scalar(t[i] + h) - s.evaluate_scalar(t[i])) / h;
    const double tangent = (v[i + 1] - v[i - 1]) / (t[i + 1] - t[i - 1]);
    EXPECT_NEAR(left, tangent, 1e-4);
    EXPECT_NEAR(right, tangent, 1e-4);
  }
}

TEST(KeyframeTrack, InterpolationIsPerKey) {
  KeyframeTrack s("k");
  s.add_scalar_key(0.0, 0.0, Interpolation::Step);
  s.add_scalar_key(1.0, 2.0, Interpolation::Linear);
  s.add_scalar_key(2.0, 4.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(0.5), 0.0);
  EXPECT_DOUBLE_EQ(s.evaluate_scalar(1.5), 3.0);
}

TEST(KeyframeTrack, ParsesInterpolationNames) {
  EXPECT_EQ(parse_interpolation("step"), Interpolation::Step);
  EXPECT_EQ(parse_interpolation("linear"), Interpolation::Linear);
  EXPECT_EQ(parse_interpolation("smooth"), Interpolation::Smooth);
  EXPECT_EQ(parse_interpolation("catmull-rom"), Interpolation::Smooth);
  EXPECT_NE(error_of([] { parse_interpolation("cubic", "scene.json"); }).find("scene.json: unknown interpolation 'cubic'"),
            std::string::npos);
}

TEST(KeyframeTrack, BadKeysNameTheKey) {
  {
    KeyframeTrack s("twist", "scene.json");
    s.add_scalar_key(0, 1);
    s.add_scalar_key(2, 1);
    s.add_scalar_key(1, 1);
    const std::string e = error_of([&] { s.validate(); });
    EXPECT_NE(e.find("scene.json: track 'twist': key 3 is out of order"), std::string::npos) << e;
    EXPECT_THROW(s.evaluate(0.5), Error);
  }
  {
    KeyframeTrack s("twist");
    s.add_scalar_key(0, 1);
    s.add_scalar_key(1, 2);
    s.add_scalar_key(1, 3);
    const std::string e = error_of([&] { s.validate(); });
    EXPECT_NE(e.find("key 3 has the same time as key 2"), std::string::npos) << e;
  }
  {
    KeyframeTrack s("twist");
    s.add_scalar_key(0, 1);
    s.add_scalar_key(1, std::numeric_limits<double>::quiet_NaN());
    EXPECT_NE(error_of([&] { s.validate(); }).find("key 2 has a NaN"), std::string::npos);
  }
  {
    KeyframeTrack s("twist");
    s.add_scalar_key(std::numeric_limits<double>::quiet_NaN(), 1);
    EXPECT_NE(error_of([&] { s.validate(); }).find("key 1 has a NaN or infinite time"), std::string::npos);
  }
  {
    KeyframeTrack s("cage");
    s.add_key(0, Eigen::MatrixXd::Zero(4, 3));
    s.add_key(1, Eigen::MatrixXd::Zero(5, 3));
    EXPECT_NE(error_of([&] { s.validate(); }).find("key 2 has 5x3 values but key 1 has 4x3"), std::string::npos);
  }
  {
    KeyframeTrack s("empty");
    EXPECT_NE(error_of([&] { s.validate(); }).find("track 'empty' has no keys"), std::string::npos);
  }
  {
    KeyframeTrack s("cage");
    s.add_key(0, Eigen::MatrixXd::Zero(4, 3));
    EXPECT_NE(error_of([&] { s.evaluate_scalar(0); }).find("not scalars"), std::string::npos);
    EXPECT_THROW(s.evaluate(std::numeric_limits<double>::infinity()), Error);
  }
}

TEST(Timeline, FpsAndRangeValidation) {
  Timeline tl("scene.json");
  EXPECT_NE(error_of([&] { tl.set_fps(0); }).find("scene.json: fps must be a positive number"), std::string::npos);
  EXPECT_THROW(tl.set_fps(-24), Error);
  EXPECT_THROW(tl.set_fps(std::numeric_limits<double>::quiet_NaN()), Error);
  EXPECT_THROW(tl.set_range(2, 1), Error);
  EXPECT_THROW(tl.set_range(0, std::numeric_limits<double>::infinity()), Error);
  tl.set_fps(30);
  EXPECT_DOUBLE_EQ(tl.fps(), 30);
}

TEST(Timeline, FrameSampling) {
  Timeline tl;
  tl.set_fps(24);
  tl.set_range(1.0, 3.0);
  EXPECT_EQ(tl.frame_count(), 49);
  const std::vector<double> all = tl.frame_times();
  ASSERT_EQ(all.size(), 49u);
  EXPECT_DOUBLE_EQ(all.front(), 1.0);
  EXPECT_NEAR(all.back(), 3.0, 1e-12);
  const std::vector<double> some = tl.frame_times(12, 14);
  ASSERT_EQ(some.size(), 3u);
  EXPECT_DOUBLE_EQ(some[0], 1.5);
  EXPECT_NEAR(some[2], 1.0 + 14.0 / 24.0, 1e-15);
  const std::string e = error_of([&] { tl.frame_times(10, 49); });
  EXPECT_NE(e.find("outside the timeline's frames 0:48"), std::string::npos) << e;
  EXPECT_THROW(tl.frame_times(-1, 3), Error);
  EXPECT_THROW(tl.frame_times(5, 3), Error);
  // A single frame when start == end; an absurd frame count is an error, not an overflow.
  tl.set_range(2.0, 2.0);
  EXPECT_EQ(tl.frame_count(), 1);
  EXPECT_EQ(tl.frame_times(), std::vector<double>{2.0});
  tl.set_fps(1e6);
  tl.set_range(0, 1e6);
  EXPECT_THROW(tl.frame_count(), Error);
}

TEST(Timeline, TracksByNameAndLooping) {
  Timeline tl("scene.json");
  KeyframeTrack k("twist");
  k.add_scalar_key(0, 0);
  k.add_scalar_key(1, 2);
  tl.add_track(k);
  EXPECT_TRUE(tl.has_track("twist"));
  EXPECT_THROW(tl.add_track(k), Error);
  EXPECT_NE(error_of([&] { tl.track("bend"); }).find("no track named 'bend'"), std::string::npos);
  KeyframeTrack bad("bad");
  bad.add_scalar_key(1, 0);
  bad.add_scalar_key(0, 0);
  EXPECT_NE(error_of([&] { tl.add_track(bad); }).find("scene.json: track 'bad': key 2"), std::string::npos);
  tl.fit_range_to_tracks();
  EXPECT_DOUBLE_EQ(tl.end(), 1.0);
  EXPECT_DOUBLE_EQ(tl.evaluate_scalar("twist", 1.25), 2.0);
  tl.set_loop(true);
  EXPECT_DOUBLE_EQ(tl.evaluate_scalar("twist", 1.25), 0.5);
}

TEST(Timeline, ParsesFrameRanges) {
  EXPECT_EQ(parse_frame_range("3:7"), std::make_pair(3, 7));
  EXPECT_EQ(parse_frame_range("0:0"), std::make_pair(0, 0));
  EXPECT_EQ(parse_frame_range("5"), std::make_pair(5, 5));
  EXPECT_NE(error_of([] { parse_frame_range("7:3"); }).find("--frames: frame range '7:3' ends before it starts"),
            std::string::npos);
  EXPECT_THROW(parse_frame_range("a:3"), Error);
  EXPECT_THROW(parse_frame_range("-1:3"), Error);
  EXPECT_THROW(parse_frame_range("1:"), Error);
  EXPECT_THROW(parse_frame_range("1:2:3"), Error);
  EXPECT_THROW(parse_frame_range(""), Error);
}
