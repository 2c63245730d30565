// Scenes made of a team's own labelled frames (issue 16): a new ball painted over the old ones
// (BallRepainter), or more balls placed on the frame's ground (BallPlacer), with exact labels.
//
//   const Export frames = read_export("robocup_ml.imagetagger.txt", read);
//   write_synthetic_export("out", options, BallPlacer(frames, PlaceOptions{}));
#pragma once

#include <string>
#include <vector>

#include "xyolo/dataset/annotation.h"
#include "xyolo/dataset/scene.h"

namespace xyolo::dataset {

// The new ball and the frames' lens.
struct RealFrameOptions {
  std::string ball_mesh;  // empty: the generated football
  double ball_diameter = 0.15;
  // The frames' lens: robocup_ml's fisheye by default (examples/scenes/robocup-ml.yaml, from
  // scripts/estimate-camera-profile.py). The new ball is drawn through it, so that near the
  // corners it is squeezed as the old one was.
  double horizontal_fov_deg = 67;
  double k1 = -0.285, k2 = 0.04;
};

// Real frames with a new ball (a ball design before it is photographed): every labelled ball of
// an export, unless it is concealed or cut by the frame's border, is painted over by the ball
// mesh at the same place and size, through the frames' lens, turned at random, lit by a random sun
// and matched to the frame's brightness there. A ball labelled blurred whose box is stretched along
// x or y gets the same smear: the new ball spans the box's shorter side and is blurred along the
// longer one by the difference. Its label becomes the painted ball's exact box (all of the smear);
// every other label is kept as it was. The frame is picked at random; the old balls that are left
// stay labelled.
struct RepaintOptions : RealFrameOptions {
  double cover = 1.1;  // the new ball's size over the old box, so that no rim shows
};

class BallRepainter : public SceneRenderer {
 public:
  // Frames: an export's images (names relative to images_dir) with their annotations.
  BallRepainter(Export frames, RepaintOptions options);
  Scene render(std::mt19937_64& rng) const override;
  // The balls of the export that can be painted over (for the command's summary and tests).
  size_t paintable_balls() const { return paintable_; }

 private:
  Export frames_;
  RepaintOptions options_;
  Mesh ball_;
  size_t paintable_ = 0;
};

// A frame's camera above its ground, fitted to its labelled balls.
struct FramePose {
  double height_m = 0;  // the camera above the ground
  double tilt_deg = 0;  // below the horizon (no roll)
  double rms_m = 0;     // how far the balls' centres lie from one ball radius above that ground
  int balls = 0;
};

// The camera height and tilt that put the balls (boxes of sharp, whole balls of `diameter`) on
// the ground: each box's angular size through the lens gives its ball's distance, so its centre
// in the camera's frame; the ground is the plane one radius below the centres, the camera at
// `prior_height` where the balls leave the height free (one ball fixes only the tilt).
FramePose fit_frame_pose(const std::vector<cv::Rect2d>& balls, const CameraProfile& camera,
                         double diameter, double prior_height);

// Real frames with more balls: each frame's camera is fitted to its labelled balls
// (fit_frame_pose), and `count` new balls (the ball mesh) are placed on its ground, between
// `distance` metres from the camera, clear of every labelled object and of the border, turned
// at random, lit by a random sun, with their shadows on the ground, and brought to the
// brightness of the frame's own ball. The frame's labels are kept; the new balls get their exact
// boxes. Frames whose fitted camera lies outside `camera_height` and `camera_tilt` are left out.
struct PlaceOptions : RealFrameOptions {
  // Several ball meshes, one drawn at random for each new ball (a venue with two kinds of ball);
  // empty: ball_mesh.
  std::vector<std::string> ball_meshes;
  Range count{1, 2};
  Range distance{0.5, 6};
  // The fitted cameras a frame may have (beyond them a ball's label is more likely wrong than
  // the camera): the height's middle is the prior where the balls leave it free.
  Range camera_height{0.3, 1.2};
  Range camera_tilt{-10, 45};
};

// The placer's options from a scene's camera and balls (SCENE.yaml describing the frames' camera,
// as examples/scenes/robocup-ml.yaml does robocup_ml's): the lens, the height and tilt, the ball's
// mesh and diameter, how many balls and how far.
PlaceOptions place_options_from(const SceneConfig& scene);

class BallPlacer : public SceneRenderer {
 public:
  BallPlacer(Export frames, PlaceOptions options);
  Scene render(std::mt19937_64& rng) const override;
  // The frames that take new balls, and their fitted cameras (for the summary and tests).
  size_t usable_frames() const { return frames_.size(); }
  const FramePose& pose(size_t frame) const { return frames_.at(frame).pose; }

 private:
  struct Frame {
    ImageEntry entry;
    FramePose pose;
    cv::Rect2d reference_ball;  // whose brightness the new balls take
  };
  std::vector<Frame> frames_;
  PlaceOptions options_;
  std::vector<Mesh> balls_;
};

}  // namespace xyolo::dataset
