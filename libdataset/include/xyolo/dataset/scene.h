// Scenes of 3-D meshes (issue 16): a marked field, two goals, balls and robots, seen by a
// humanoid's camera under a random sun, with exact labels from the projection.
//
//   const SceneConfig config = read_scene_config("examples/scenes/humanoid.yaml");
//   write_synthetic_export("synth", options, MeshSceneRenderer(config));
#pragma once

#include <memory>
#include <string>

#include "xyolo/dataset/annotation.h"
#include "xyolo/dataset/raster.h"
#include "xyolo/dataset/shapes.h"
#include "xyolo/dataset/synth.h"

namespace xyolo::dataset {

struct Range {
  double min = 0, max = 0;
};

// What a scene may hold. Sizes are in metres, angles in degrees. Every field has a default, and
// schemas/scene.schema.json documents the YAML keys.
struct SceneConfig {
  std::string type = "mesh";  // or "flat": synth.h's 2-D scenes, at the camera's size
  CameraProfile camera{640, 480, 70, 0, 0};  // a humanoid's camera
  Range camera_height{0.45, 0.95};           // its head above the ground
  Range camera_tilt{5, 50};                  // below the horizon
  double look_at_goal = 0.5;                 // chance that the camera faces a goal

  std::string ball_mesh;  // empty: the generated football
  double ball_diameter = 0.15;
  Range ball_count{1, 1}, ball_distance{0.3, 6};  // distance from the camera, for balls in view
  double ball_in_view = 0.85;                     // chance that a ball is placed in the view

  std::string robot_mesh;  // empty: the generated robot
  double robot_height = 0.65;
  Range robot_count{0, 3};

  double goal_width = 2.6, goal_height = 1.2, post_diameter = 0.1;  // the KidSize goal
  FieldSpec field;

  Range sun_elevation{25, 80};
  double motion_blur = 0.3;  // chance of camera motion blur
  Range motion_blur_px{3, 14};
  double noise = 0.02;  // sensor noise, standard deviation as a fraction of 255
  // Anti-aliasing: drawn at this multiple of the size, then reduced; 1 smooths the objects'
  // outlines instead (smooth_object_edges), 3x faster.
  int supersampling = 1;
  std::string backgrounds;  // a folder of photographs for what lies beyond the field
};

// Reads SCENE.yaml (relative mesh and folder paths are taken from the file's folder). Bad keys
// or values throw InputError at their line.
SceneConfig read_scene_config(const std::string& path);
SceneConfig parse_scene_config(const std::string& text, const std::string& file);

// An OpenCV calibration file (camera_matrix, distortion_coefficients, image_width and
// image_height, as OpenCV's calibration sample writes them) as a camera profile: the field of
// view from fx, and k1, k2.
CameraProfile read_camera_calibration(const std::string& path);

// One labelled object of a scene, before it becomes an annotation: what the labels are made of,
// kept for tests.
struct ObjectLabel {
  std::string type;            // ball, goalpost, robot
  cv::Vec3d position;          // world: a ball's centre, a post's or a robot's foot
  cv::Rect2d box;              // where its pixels would be with nothing in front (image pixels)
  std::vector<Point> corners;  // goal posts: the projected post's 4 corners
  double alone_px = 0, visible_px = 0;  // pixels drawn alone, and pixels seen in the scene
  bool blurred = false;
};

// How a scene was made: the camera's pose and the labelled objects.
struct SceneTruth {
  CameraPose pose;
  std::vector<ObjectLabel> objects;
};

class MeshSceneRenderer : public SceneRenderer {
 public:
  explicit MeshSceneRenderer(SceneConfig config);
  Scene render(std::mt19937_64& rng) const override;
  // The same scene and how it was made, for tests.
  Scene render(std::mt19937_64& rng, SceneTruth* truth) const;

 private:
  SceneConfig config_;
  Mesh ball_, robot_, post_, crossbar_;
  std::vector<Mesh> fields_;  // a few grass colours
  std::vector<std::string> backgrounds_;
  cv::Mat noise_;  // N(0, 1) per channel, a little larger than the image
};

}  // namespace xyolo::dataset
