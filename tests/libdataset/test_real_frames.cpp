// Scenes made of labelled frames (issue 16): a new ball painted over the old ones, and more balls
// placed on the ground that the frame's own balls give.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "analytic_sphere.h"
#include "test_support.h"
#include "xyolo/dataset/error.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/real_frames.h"

using namespace xyolo::dataset;
using namespace xyolo::testing;

TEST(Repaint, TheNewBallTakesTheOldBallsPlaceAndTheRestStays) {
  TempDir dir;
  cv::Mat frame(300, 400, CV_8UC3, cv::Scalar(40, 140, 40));
  cv::circle(frame, {200, 150}, 20, cv::Scalar(200, 200, 200), cv::FILLED);
  cv::imwrite(dir.str("frame.png"), frame);
  write_text(dir.path() / "export.yaml",
             "images:\n  frame.png:\n    width: 400\n    height: 300\n    annotations:\n"
             "    - {type: ball, in_image: true, blurred: true, concealed: false, "
             "vector: [[180, 130], [220, 170]]}\n"
             "    - {type: ball, in_image: true, blurred: false, concealed: true, "
             "vector: [[40, 40], [60, 60]]}\n"
             "    - {type: ball, in_image: true, blurred: false, concealed: false, "
             "vector: [[380, 100], [400, 120]]}\n"
             "    - {type: goalpost, in_image: true, blurred: false, concealed: false, "
             "vector: [[300, 200], [310, 200], [310, 120], [300, 120]]}\n");
  xyolo::dataset::ReadOptions read;
  read.images_dir = dir.str();
  const xyolo::dataset::Export frames = xyolo::dataset::read_export(dir.str("export.yaml"), read);
  const xyolo::dataset::BallRepainter repainter(frames, {});
  EXPECT_EQ(repainter.paintable_balls(), 1u) << "not the concealed one, nor the one at the border";
  std::mt19937_64 rng(3);
  const xyolo::dataset::Scene scene = repainter.render(rng);
  ASSERT_EQ(scene.annotations.size(), 4u);
  const auto& painted = scene.annotations[0];
  ASSERT_EQ(painted.vector.size(), 2u);
  const double w = painted.vector[1].x - painted.vector[0].x,
               h = painted.vector[1].y - painted.vector[0].y;
  EXPECT_NEAR(w, 1.1 * 40, 2) << "the cover's size";
  EXPECT_NEAR(h, 1.1 * 40, 2);
  EXPECT_NEAR((painted.vector[0].x + painted.vector[1].x) / 2, 200, 1.5) << "where the old one was";
  EXPECT_NEAR((painted.vector[0].y + painted.vector[1].y) / 2, 150, 1.5);
  EXPECT_FALSE(painted.blurred) << "drawn sharp";
  for (size_t k = 1; k < 4; ++k)
    EXPECT_EQ(scene.annotations[k].vector, frames.images[0].annotations[k].vector) << k;
  // The old disc is covered, and the frame away from the new ball is untouched.
  cv::Mat changed;
  cv::absdiff(scene.image, frame, changed);
  cv::Mat outside = cv::Mat::ones(frame.size(), CV_8U) * 255;
  cv::rectangle(outside, {176, 126, 48, 48}, 0, cv::FILLED);
  cv::Mat grey;
  cv::cvtColor(changed, grey, cv::COLOR_BGR2GRAY);
  cv::Mat changed_outside;
  cv::bitwise_and(grey > 0, outside, changed_outside);
  EXPECT_EQ(cv::countNonZero(changed_outside), 0);
  EXPECT_GT(cv::countNonZero(grey(cv::Rect(180, 130, 40, 40)) > 30), 200) << "the ball is new";
  std::mt19937_64 again(3);
  EXPECT_EQ(cv::norm(repainter.render(again).image, scene.image, cv::NORM_INF), 0)
      << "the same seed, the same frame";
  // An export with no ball to paint is one error naming it.
  write_text(dir.path() / "none.yaml",
             "images:\n  frame.png:\n    width: 400\n    height: 300\n    annotations:\n"
             "    - {type: goalpost, in_image: false}\n");
  EXPECT_NE(message_of<xyolo::dataset::InputError>([&] {
              xyolo::dataset::BallRepainter(xyolo::dataset::read_export(dir.str("none.yaml"), read),
                                            {});
            }).find("none.yaml: no labelled ball to paint over"),
            std::string::npos);
}

// Near the corner of a fisheye frame a ball is squeezed towards the centre. The old ball's box is
// a sphere's analytic projection through robocup_ml's lens, 33 degrees off the axis (64 x 67 px):
// the new ball drawn through the same lens fills the same box (1.3 px at worst); drawn through none
// (the control), it is stretched the other way (3.6 px).
TEST(Repaint, TheNewBallIsDrawnThroughTheFramesLens) {
  TempDir dir;
  const CameraProfile lens{400, 300, 67, -0.285, 0.04};
  const cv::Vec3d centre = ray_through(lens, {345, 245}) * 0.7;
  const cv::Rect2d old_box = analytic_sphere_box(lens, CameraPose{}, centre, 0.075);
  ASSERT_TRUE(well_inside(old_box, lens));
  cv::Mat frame(300, 400, CV_8UC3, cv::Scalar(40, 140, 40));
  cv::ellipse(frame, cv::RotatedRect((old_box.tl() + old_box.br()) / 2, old_box.size(), 0),
              cv::Scalar(200, 200, 200), cv::FILLED);
  cv::imwrite(dir.str("frame.png"), frame);
  char annotation[200];
  std::snprintf(annotation, sizeof annotation,
                "    - {type: ball, in_image: true, blurred: false, concealed: false, "
                "vector: [[%.2f, %.2f], [%.2f, %.2f]]}\n",
                old_box.x, old_box.y, old_box.br().x, old_box.br().y);
  write_text(dir.path() / "export.yaml",
             std::string("images:\n  frame.png:\n    width: 400\n    height: 300\n") +
                 "    annotations:\n" + annotation);
  ReadOptions read;
  read.images_dir = dir.str();
  const Export frames = read_export(dir.str("export.yaml"), read);
  // The worst side of the painted box against the old one, px, over a few turns of the ball.
  const auto worst_side = [&](double k1, double k2) {
    RepaintOptions options;
    options.k1 = k1, options.k2 = k2, options.cover = 1;
    const BallRepainter repainter(frames, options);
    double worst = 0;
    for (uint64_t seed = 1; seed <= 3; ++seed) {
      std::mt19937_64 rng(seed);
      const auto v = repainter.render(rng).annotations.at(0).vector;
      for (const double error : {v[0].x - old_box.x, v[0].y - old_box.y, v[1].x - old_box.br().x,
                                 v[1].y - old_box.br().y})
        worst = std::max(worst, std::abs(error));
    }
    return worst;
  };
  EXPECT_LE(worst_side(lens.k1, lens.k2), 1.5) << "through the lens";
  EXPECT_GT(worst_side(0, 0), 2.5) << "the control, through no lens";
}

// A ball labelled blurred whose box is stretched (60 x 40: a 40 px ball smeared 20 px along x)
// gets a 40 px ball (x 1.1) smeared by 20 px: its label spans the smear, it stays blurred, and
// the ball is blurred along x. The same box labelled sharp is the control.
TEST(Repaint, ASmearedBallGetsTheSameSmear) {
  TempDir dir;
  cv::Mat frame(300, 400, CV_8UC3, cv::Scalar(40, 140, 40));
  cv::ellipse(frame, {{200, 150}, {60, 40}, 0}, cv::Scalar(200, 200, 200), cv::FILLED);
  cv::imwrite(dir.str("frame.png"), frame);
  xyolo::dataset::ReadOptions read;
  read.images_dir = dir.str();
  const auto repainter = [&](bool blurred) {
    write_text(dir.path() / "export.yaml",
               std::string("images:\n  frame.png:\n    width: 400\n    height: 300\n") +
                   "    annotations:\n    - {type: ball, in_image: true, blurred: " +
                   (blurred ? "true" : "false") +
                   ", concealed: false, vector: [[170, 130], [230, 170]]}\n");
    return xyolo::dataset::BallRepainter(xyolo::dataset::read_export(dir.str("export.yaml"), read),
                                         {});
  };
  const xyolo::dataset::BallRepainter smeared = repainter(true), sharp = repainter(false);
  // Inside the ball (clear of the old ball's outline, which shows at the smear's faded ends as in
  // a real frame): how much the image changes along x against along y.
  const auto x_over_y = [](const cv::Mat& image) {
    cv::Mat grey, dx, dy;
    cv::cvtColor(image(cv::Rect(188, 138, 24, 24)), grey, cv::COLOR_BGR2GRAY);
    cv::Sobel(grey, dx, CV_32F, 1, 0);
    cv::Sobel(grey, dy, CV_32F, 0, 1);
    return cv::sum(cv::abs(dx))[0] / cv::sum(cv::abs(dy))[0];
  };
  double smeared_ratio = 0, sharp_ratio = 0;
  for (uint64_t seed = 5; seed < 10; ++seed) {
    std::mt19937_64 rng(seed), same(seed);
    const xyolo::dataset::Scene scene = smeared.render(rng);
    ASSERT_EQ(scene.annotations.size(), 1u);
    const auto& painted = scene.annotations[0];
    const double w = painted.vector[1].x - painted.vector[0].x,
                 h = painted.vector[1].y - painted.vector[0].y;
    EXPECT_NEAR(h, 1.1 * 40, 2) << "the ball is the box's shorter side; seed " << seed;
    EXPECT_NEAR(w, 1.1 * 40 + 20, 3) << "and the smear its length; seed " << seed;
    EXPECT_NEAR((painted.vector[0].x + painted.vector[1].x) / 2, 200, 1.5) << seed;
    EXPECT_TRUE(painted.blurred);
    const xyolo::dataset::Scene control = sharp.render(same);
    EXPECT_FALSE(control.annotations[0].blurred);
    EXPECT_NEAR(control.annotations[0].vector[1].x - control.annotations[0].vector[0].x, 1.1 * 60,
                2)
        << "a sharp ball covers the whole box";
    smeared_ratio += x_over_y(scene.image) / 5;
    sharp_ratio += x_over_y(control.image) / 5;
  }
  EXPECT_LT(smeared_ratio, 0.5 * sharp_ratio) << smeared_ratio << " against " << sharp_ratio;
}

namespace {

// A camera `height` m above the ground z = 0, tilted `tilt_deg` below the horizon, looking along
// +y: the pose the placer fits.
CameraPose camera_at(double height, double tilt_deg) {
  const double t = tilt_deg * CV_PI / 180;
  const cv::Vec3d eye(0, 0, height);
  return CameraPose::look_at(eye, eye + cv::Vec3d(0, std::cos(t), -std::sin(t)), {0, 0, -1});
}

// The boxes of balls of `diameter` lying on the ground at (x, y), seen by that camera.
std::vector<cv::Rect2d> balls_on_the_ground(const CameraProfile& lens, const CameraPose& pose,
                                            const std::vector<cv::Vec2d>& places, double diameter) {
  std::vector<cv::Rect2d> boxes;
  for (const cv::Vec2d& at : places)
    boxes.push_back(analytic_sphere_box(lens, pose, {at[0], at[1], diameter / 2}, diameter / 2));
  return boxes;
}

std::string ball_line(const cv::Rect2d& b) {
  char line[200];
  std::snprintf(line, sizeof line,
                "    - {type: ball, in_image: true, blurred: false, concealed: false, "
                "vector: [[%.2f, %.2f], [%.2f, %.2f]]}\n",
                b.x, b.y, b.br().x, b.br().y);
  return line;
}

}  // namespace

// Balls of known places on the ground, seen by a camera of known height and tilt through
// robocup_ml's fisheye: their boxes alone give the camera back. Three balls fix both; one ball
// fixes the tilt where the height is the prior's.
TEST(PlaceBalls, TheCameraIsFittedToTheBallsOnTheGround) {
  const CameraProfile lens{608, 800, 67, -0.285, 0.04};
  for (const auto& [height, tilt] : {std::pair{0.7, 10.0}, {0.45, 30.0}, {1.0, 2.0}}) {
    const CameraPose pose = camera_at(height, tilt);
    const auto three = balls_on_the_ground(lens, pose, {{-0.8, 2.5}, {0.6, 4.0}, {0.2, 1.4}}, 0.22);
    for (const cv::Rect2d& b : three) ASSERT_TRUE(well_inside(b, lens)) << height << " " << tilt;
    const FramePose fitted = fit_frame_pose(three, lens, 0.22, 0.8);  // the prior off by 0.1-0.35
    EXPECT_NEAR(fitted.height_m, height, 0.03) << "tilt " << tilt;
    EXPECT_NEAR(fitted.tilt_deg, tilt, 0.5) << "height " << height;
    EXPECT_LT(fitted.rms_m, 0.01);
    EXPECT_EQ(fitted.balls, 3);
    const FramePose one = fit_frame_pose({three[1]}, lens, 0.22, height);
    EXPECT_NEAR(one.height_m, height, 0.01);
    EXPECT_NEAR(one.tilt_deg, tilt, 0.5) << "one ball, height " << height;
  }
}

// A frame with two labelled balls on the ground of a known camera: the placed balls keep clear of
// the labels and the border, and stand on the same ground (fitted with the frame's own balls,
// they agree within 2 cm); the frame's labels stay as they were, and the frame away from the new
// balls and their shadows is untouched.
TEST(PlaceBalls, NewBallsStandOnTheFramesGroundClearOfItsLabels) {
  TempDir dir;
  const CameraProfile lens{400, 300, 67, -0.285, 0.04};
  const auto own = balls_on_the_ground(lens, camera_at(0.7, 12), {{-0.5, 2.0}, {0.7, 3.5}}, 0.22);
  cv::Mat frame(300, 400, CV_8UC3, cv::Scalar(40, 140, 40));
  for (const cv::Rect2d& b : own)
    cv::ellipse(frame, cv::RotatedRect((b.tl() + b.br()) / 2, b.size(), 0),
                cv::Scalar(60, 200, 230), cv::FILLED);
  cv::imwrite(dir.str("frame.png"), frame);
  write_text(dir.path() / "export.yaml",
             "images:\n  frame.png:\n    width: 400\n    height: 300\n    annotations:\n" +
                 ball_line(own[0]) + ball_line(own[1]) +
                 "    - {type: goalpost, in_image: true, blurred: false, concealed: false, "
                 "vector: [[300, 200], [310, 200], [310, 90], [300, 90]]}\n");
  ReadOptions read;
  read.images_dir = dir.str();
  const Export frames = read_export(dir.str("export.yaml"), read);
  PlaceOptions options;
  options.ball_diameter = 0.22;
  options.count = {2, 2};
  options.distance = {1, 5};
  const BallPlacer placer(frames, options);
  ASSERT_EQ(placer.usable_frames(), 1u);
  EXPECT_NEAR(placer.pose(0).height_m, 0.7, 0.03);
  EXPECT_NEAR(placer.pose(0).tilt_deg, 12, 0.5);
  int placed = 0;
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    std::mt19937_64 rng(seed);
    const Scene scene = placer.render(rng);
    ASSERT_GE(scene.annotations.size(), 4u) << "seed " << seed;
    for (size_t k = 0; k < 3; ++k)
      EXPECT_EQ(scene.annotations[k].vector, frames.images[0].annotations[k].vector) << k;
    std::vector<cv::Rect2d> all = own;
    cv::Mat changed_mask = cv::Mat::zeros(frame.size(), CV_8U);
    for (size_t k = 3; k < scene.annotations.size(); ++k) {
      const auto& v = scene.annotations[k].vector;
      ASSERT_EQ(scene.annotations[k].type, "ball");
      const cv::Rect2d box(v[0].x, v[0].y, v[1].x - v[0].x, v[1].y - v[0].y);
      EXPECT_TRUE(well_inside(box, lens)) << "seed " << seed;
      for (size_t j = 0; j < 3; ++j) {
        std::vector<cv::Point2f> corners;
        for (const Point& p : frames.images[0].annotations[j].vector)
          corners.emplace_back(float(p.x), float(p.y));
        const cv::Rect2d label = cv::boundingRect(corners);
        EXPECT_EQ((box & label).area(), 0) << "seed " << seed << ", label " << j;
      }
      all.push_back(box);
      // the ball, and below it its shadow (the sun is above, so the shadow falls within a few
      // ball sizes of its foot)
      cv::rectangle(changed_mask,
                    cv::Rect(int(box.x) - 2 - int(2 * box.width), int(box.y) - 2,
                             int(5 * box.width) + 4, int(4 * box.height) + 4),
                    255, cv::FILLED);
      ++placed;
    }
    const FramePose together = fit_frame_pose(all, lens, 0.22, 0.7);
    EXPECT_LT(together.rms_m, 0.02) << "seed " << seed << ": the new balls on the same ground";
    cv::Mat grey;
    cv::cvtColor(cv::abs(scene.image - frame) + cv::abs(frame - scene.image), grey,
                 cv::COLOR_BGR2GRAY);
    cv::Mat elsewhere;
    cv::bitwise_and(grey > 0, ~changed_mask, elsewhere);
    EXPECT_EQ(cv::countNonZero(elsewhere), 0) << "seed " << seed;
    std::mt19937_64 again(seed);
    EXPECT_EQ(cv::norm(placer.render(again).image, scene.image, cv::NORM_INF), 0);
  }
  EXPECT_GE(placed, 6) << "of 8 asked for";
  // Frames whose balls give no camera in the heights or tilts allowed: one error naming the
  // export.
  PlaceOptions too_high = options, too_steep = options;
  too_high.camera_height = {2, 3};
  too_steep.camera_tilt = {20, 40};
  for (const PlaceOptions& o : {too_high, too_steep})
    EXPECT_NE(message_of<InputError>([&] {
                BallPlacer(frames, o);
              }).find("export.yaml: no frame to place balls in"),
              std::string::npos);
}

// A scene file describes the frames' camera: robocup_ml's lens, height and tilt, and its ball.
TEST(PlaceBalls, ASceneGivesTheFramesCamera) {
  const PlaceOptions o = place_options_from(
      read_scene_config(std::string(XYOLO_SOURCE_DIR) + "/examples/scenes/robocup-ml.yaml"));
  EXPECT_EQ(o.horizontal_fov_deg, 67);
  EXPECT_EQ(o.k1, -0.285);
  EXPECT_EQ(o.k2, 0.04);
  EXPECT_EQ(o.ball_diameter, 0.22);
  EXPECT_EQ(o.camera_height.min, 0.6);
  EXPECT_EQ(o.camera_height.max, 0.8);
  EXPECT_EQ(o.camera_tilt.min, 0);
  EXPECT_EQ(o.camera_tilt.max, 15);
  EXPECT_EQ(o.count.max, 2);
}
