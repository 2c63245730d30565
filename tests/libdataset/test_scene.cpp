// Mesh scenes (issue 16): the generated meshes, SCENE.yaml, and labels against the projection.
#include <cmath>
#include <filesystem>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "analytic_sphere.h"
#include "test_support.h"
#include "xyolo/dataset/error.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/scene.h"

using namespace xyolo::dataset;
using namespace xyolo::testing;

namespace {

SceneConfig busy_scene() {
  SceneConfig config;
  config.ball_count = {2, 3};
  config.robot_count = {2, 5};
  config.motion_blur = 0;
  return config;
}

}  // namespace

TEST(Shapes, TheFootballIsBlackAtItsPentagonsAndWhiteAtItsHexagons) {
  const cv::Mat texture = football_texture(512);
  ASSERT_EQ(texture.size(), cv::Size(512, 256));
  const auto grey_at = [&](cv::Vec3d direction) {
    direction = cv::normalize(direction);
    const double theta = std::acos(direction[2]), phi = std::atan2(direction[1], direction[0]);
    const int col = int((phi < 0 ? phi + 2 * CV_PI : phi) / (2 * CV_PI) * texture.cols);
    const int row = int(theta / CV_PI * texture.rows);
    return int(texture.at<cv::Vec3b>(std::min(row, texture.rows - 1), col % texture.cols)[0]);
  };
  // A truncated icosahedron's pentagons face the icosahedron's corners, its hexagons its faces.
  const double g = (1 + std::sqrt(5.0)) / 2;
  EXPECT_LT(grey_at({0, 1, g}), 60);
  EXPECT_LT(grey_at({1, g, 0}), 60);
  EXPECT_LT(grey_at({g, 0, -1}), 60);
  EXPECT_GT(grey_at(cv::Vec3d(0, 1, g) + cv::Vec3d(0, -1, g) + cv::Vec3d(g, 0, 1)), 200);
  EXPECT_GT(grey_at(cv::Vec3d(1, g, 0) + cv::Vec3d(-1, g, 0) + cv::Vec3d(0, 1, g)), 200);
  const double dark = cv::countNonZero(texture.reshape(1) < 60) / 3.0 / double(texture.total());
  EXPECT_GT(dark, 0.08) << "12 pentagons of 32 panels, smaller than the hexagons";
  EXPECT_LT(dark, 0.35);
}

TEST(Shapes, WrittenGltfReadsBackThroughAssimp) {
  TempDir dir;
  const Mesh ball = make_football(0.15);
  write_gltf(ball, dir.str("ball.gltf"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "ball.bin"));
  EXPECT_TRUE(std::filesystem::exists(dir.path() / "ball_0.png"));
  Mesh read = load_mesh(dir.str("ball.gltf"));
  ASSERT_EQ(read.triangles.size(), ball.triangles.size());
  const MeshMaterial& leather = read.materials[size_t(read.triangle_material[0])];
  ASSERT_FALSE(leather.texture.empty()) << "the texture comes back with the mesh";
  EXPECT_EQ(leather.texture.size(), ball.materials[0].texture.size());
  EXPECT_FALSE(leather.mipmaps.empty());
  fit_to_size(read, y_up_to_z_up(), 0.15, false);  // glTF's y up, back to z up
  EXPECT_NEAR(read.highest()[2], 0.075, 1e-4);
  EXPECT_NEAR(read.lowest()[0], -0.075, 1e-4);

  const Mesh robot = make_robot(0.65);
  write_gltf(robot, dir.str("robot.gltf"));
  Mesh robot_read = load_mesh(dir.str("robot.gltf"));
  EXPECT_EQ(robot_read.triangles.size(), robot.triangles.size());
  int markers = 0;
  for (const MeshMaterial& m : robot_read.materials)
    if (m.name == "marker") {
      ++markers;
      EXPECT_NEAR(m.diffuse[2], robot.materials[1].diffuse[2], 1e-6);
    }
  EXPECT_EQ(markers, 1);
  fit_to_size(robot_read, y_up_to_z_up(), 0.65, true);
  EXPECT_NEAR(robot_read.lowest()[2], 0, 1e-6) << "standing on the ground";
  EXPECT_NEAR(robot_read.highest()[2], 0.65, 1e-5);
  EXPECT_THROW(write_gltf(ball, dir.str("ball.obj")), std::invalid_argument);
}

TEST(Shapes, MeshesAreFittedToTheSizeGiven) {
  Mesh cube = make_box({10, 10, 10}, {30, 20, 15}, {});  // 20 x 10 x 5 units, off the origin
  fit_to_size(cube, cv::Matx44d::eye(), 0.2, false);
  EXPECT_NEAR(cube.highest()[0] - cube.lowest()[0], 0.2, 1e-6) << "the largest side";
  EXPECT_NEAR(cube.highest()[1] + cube.lowest()[1], 0, 1e-6) << "centred";
  Mesh flat = make_box({0, 0, 0}, {1, 1, 0}, {});
  EXPECT_THROW(fit_to_size(flat, cv::Matx44d::eye(), 1, true), std::invalid_argument)
      << "no height to scale";
}

TEST(SceneLabels, ABallsBoxIsItsAnalyticProjectionWithAndWithoutDistortion) {
  for (const double k1 : {0.0, -0.25}) {
    SceneConfig config = busy_scene();
    config.camera.k1 = k1, config.camera.k2 = k1 == 0 ? 0 : 0.05;
    const MeshSceneRenderer renderer(config);
    int balls = 0;
    double worst = 0;
    for (uint64_t seed = 0; seed < 20; ++seed) {
      std::mt19937_64 rng(seed);
      SceneTruth truth;
      renderer.render(rng, &truth);
      for (const ObjectLabel& o : truth.objects) {
        if (o.type != "ball" || !well_inside(o.box, config.camera)) continue;
        const cv::Rect2d expected =
            analytic_sphere_box(config.camera, truth.pose, o.position, config.ball_diameter / 2);
        for (const double error : {o.box.x - expected.x, o.box.y - expected.y,
                                   o.box.br().x - expected.br().x, o.box.br().y - expected.br().y})
          worst = std::max(worst, std::abs(error));
        ++balls;
      }
    }
    EXPECT_GE(balls, 10) << "k1 " << k1;
    EXPECT_LE(worst, 1.0) << "k1 " << k1 << ": the box's worst side, px";
  }
}

TEST(SceneLabels, APostsPolygonIsItsCornersProjectionAndHoldsItsPixels) {
  SceneConfig config = busy_scene();
  const MeshSceneRenderer renderer(config);
  const double r = config.post_diameter / 2;
  int posts = 0, whole = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    std::mt19937_64 rng(seed);
    SceneTruth truth;
    renderer.render(rng, &truth);
    for (const ObjectLabel& o : truth.objects) {
      if (o.type != "goalpost") continue;
      ++posts;
      ASSERT_EQ(o.corners.size(), 4u);
      const cv::Vec3d top = o.position + cv::Vec3d(0, 0, config.goal_height);
      const cv::Vec3d across =
          cv::normalize(cv::Vec3d(0, 0, 1).cross(o.position - truth.pose.position)) * r;
      double top_depth = 0;
      cv::Point2d pixel;
      if (!project(config.camera, truth.pose, top, pixel, &top_depth)) continue;  // clipped top
      const cv::Vec3d corners[4] = {o.position - across, o.position + across, top + across,
                                    top - across};
      double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
      for (int k = 0; k < 4; ++k) {
        ASSERT_TRUE(project(config.camera, truth.pose, corners[k], pixel));
        const double x = std::clamp(pixel.x, 0.0, 640.0), y = std::clamp(pixel.y, 0.0, 480.0);
        EXPECT_NEAR(o.corners[size_t(k)].x, x, 1e-9);
        EXPECT_NEAR(o.corners[size_t(k)].y, y, 1e-9);
        x0 = std::min(x0, pixel.x), y0 = std::min(y0, pixel.y);
        x1 = std::max(x1, pixel.x), y1 = std::max(y1, pixel.y);
      }
      if (!well_inside({x0, y0, x1 - x0, y1 - y0}, config.camera)) continue;
      ++whole;  // the drawn post lies inside its polygon's box
      EXPECT_GE(o.box.x, x0 - 1);
      EXPECT_GE(o.box.y, y0 - 1);
      EXPECT_LE(o.box.br().x, x1 + 1);
      EXPECT_LE(o.box.br().y, y1 + 1);
      EXPECT_GT(o.box.width, 0.5 * (x1 - x0)) << "and fills it";
    }
  }
  EXPECT_GE(posts, 20);
  EXPECT_GE(whole, 3);
}

TEST(SceneLabels, ConcealedFlagsFollowThePixelCounts) {
  const MeshSceneRenderer renderer(busy_scene());
  int concealed = 0, seen = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    std::mt19937_64 rng(seed);
    SceneTruth truth;
    const Scene scene = renderer.render(rng, &truth);
    ASSERT_EQ(scene.annotations.size(), truth.objects.size());
    for (size_t k = 0; k < truth.objects.size(); ++k) {
      const ObjectLabel& o = truth.objects[k];
      EXPECT_LE(o.visible_px, o.alone_px);
      EXPECT_EQ(scene.annotations[k].type, o.type);
      EXPECT_EQ(scene.annotations[k].concealed, o.visible_px < 0.5 * o.alone_px);
      (scene.annotations[k].concealed ? concealed : seen) += 1;
    }
  }
  EXPECT_GE(concealed, 3) << "robots stand in front of balls and posts";
  EXPECT_GE(seen, 30);
}

TEST(SceneLabels, MotionBlurSetsTheBlurredFlag) {
  SceneConfig config;
  config.motion_blur = 1, config.motion_blur_px = {12, 12};
  const MeshSceneRenderer renderer(config);
  int blurred = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    std::mt19937_64 rng(seed);
    for (const Annotation& a : renderer.render(rng).annotations) blurred += a.blurred;
  }
  EXPECT_GT(blurred, 0);
  config.motion_blur = 0;
  const MeshSceneRenderer sharp(config);
  for (uint64_t seed = 0; seed < 10; ++seed) {
    std::mt19937_64 rng(seed);
    for (const Annotation& a : sharp.render(rng).annotations) EXPECT_FALSE(a.blurred);
  }
}

TEST(SceneLabels, TheSameSeedDrawsTheSameScene) {
  const MeshSceneRenderer renderer(SceneConfig{});
  std::mt19937_64 a(7), b(7);
  const Scene first = renderer.render(a), second = renderer.render(b);
  EXPECT_EQ(cv::norm(first.image, second.image, cv::NORM_INF), 0);
  ASSERT_EQ(first.annotations.size(), second.annotations.size());
}

TEST(SceneConfig, ReadsSectionsRangesAndPathsBesideTheFile) {
  TempDir dir;
  write_text(dir.path() / "scene.yaml",
             "camera:\n  width: 320\n  height: 240\n  tilt_deg: [10, 20]\n"
             "ball:\n  mesh: meshes/ball.obj\n  count: 2\n  diameter: 0.2\n"
             "image:\n  supersampling: 2\n");
  const SceneConfig c = read_scene_config(dir.str("scene.yaml"));
  EXPECT_EQ(c.camera.width, 320);
  EXPECT_EQ(c.camera_tilt.min, 10);
  EXPECT_EQ(c.camera_tilt.max, 20);
  EXPECT_EQ(c.ball_count.min, 2);
  EXPECT_EQ(c.ball_count.max, 2);
  EXPECT_EQ(c.ball_mesh, dir.str("meshes/ball.obj"));
  EXPECT_EQ(c.supersampling, 2);
  EXPECT_EQ(c.camera.horizontal_fov_deg, SceneConfig{}.camera.horizontal_fov_deg);
}

TEST(SceneConfig, BadKeysAndValuesNameTheirLine) {
  const auto error = [](const std::string& text) {
    return message_of<InputError>([&] { parse_scene_config(text, "s.yaml"); });
  };
  EXPECT_EQ(error("camera:\n  width: 640\nball:\n  colour: red\n"),
            "s.yaml:4: at ball.colour: unknown key 'colour' (known keys: "
            "schemas/scene.schema.json)");
  const std::string range = error("ball:\n  count: [3, 1]\n");
  EXPECT_NE(range.find("ball.count"), std::string::npos) << range;
  const std::string type = error("image:\n  noise: lots\n");
  EXPECT_EQ(type.rfind("s.yaml:2: at image.noise: ", 0), 0u) << type;
  EXPECT_NE(error("- 1\n").find("a map of sections"), std::string::npos);
}

TEST(SceneConfig, AnOpenCvCalibrationGivesTheProfile) {
  TempDir dir;
  {
    cv::FileStorage fs(dir.str("camera.yaml"), cv::FileStorage::WRITE);
    fs << "image_width" << 640 << "image_height" << 480;
    fs << "camera_matrix" << (cv::Mat_<double>(3, 3) << 400, 0, 320, 0, 400, 240, 0, 0, 1);
    fs << "distortion_coefficients" << (cv::Mat_<double>(1, 5) << -0.2, 0.04, 0, 0, 0);
  }
  const CameraProfile c = read_camera_calibration(dir.str("camera.yaml"));
  EXPECT_NEAR(c.focal_px(), 400, 1e-9);
  EXPECT_EQ(c.k1, -0.2);
  EXPECT_EQ(c.k2, 0.04);
  write_text(dir.path() / "scene.yaml", "camera:\n  calibration: camera.yaml\n  width: 320\n");
  const SceneConfig s = read_scene_config(dir.str("scene.yaml"));
  EXPECT_EQ(s.camera.width, 320) << "keys after the file override it";
  EXPECT_EQ(s.camera.k1, -0.2);
  write_text(dir.path() / "bad.yaml", "%YAML:1.0\nimage_width: 640\n");
  EXPECT_NE(message_of<InputError>([&] {
              read_camera_calibration(dir.str("bad.yaml"));
            }).find("camera_matrix"),
            std::string::npos);
}

TEST(SceneConfig, ABallMeshThatIsNotAMeshIsOneErrorNamingIt) {
  TempDir dir;
  write_text(dir.path() / "ball.obj", "not a mesh\x01\x02 }{\n");
  SceneConfig config;
  config.ball_mesh = dir.str("ball.obj");
  const std::string message = message_of<InputError>([&] { MeshSceneRenderer{config}; });
  EXPECT_EQ(message.rfind(dir.str("ball.obj") + ": ", 0), 0u) << message;
}

TEST(SceneExport, MeshScenesAreAnImageTaggerExportWithAPreview) {
  TempDir dir;
  SceneConfig config;
  config.camera.width = 320, config.camera.height = 240;
  SynthOptions options;
  options.count = 8;
  options.threads = 2;
  write_synthetic_export(dir.str("synth"), options, MeshSceneRenderer(config));
  const Export e = read_imagetagger_yaml(dir.str("synth/annotations.yaml"));
  ASSERT_EQ(e.images.size(), 8u);
  size_t annotations = 0;
  for (const ImageEntry& image : e.images) {
    EXPECT_EQ(image.width, 320);
    EXPECT_TRUE(std::filesystem::exists(dir.path() / "synth/images" / image.name));
    annotations += image.annotations.size();
  }
  EXPECT_GT(annotations, 4u);
  const cv::Mat preview = cv::imread(dir.str("synth/preview.png"));
  EXPECT_EQ(preview.cols, 4 * 320);
  // One thread or two, the same files.
  options.threads = 1;
  write_synthetic_export(dir.str("again"), options, MeshSceneRenderer(config));
  EXPECT_EQ(read_text(dir.path() / "synth/annotations.yaml"),
            read_text(dir.path() / "again/annotations.yaml"));
}

// Real frames with a new ball: a frame with a grey disc labelled as a ball (and one concealed, one
// cut by the border, one goal post). The free ball is painted over where it was, at the cover's
// size; the others and every pixel away from the ball are left as they were.
