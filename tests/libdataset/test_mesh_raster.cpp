// Meshes (assimp) and the rasteriser, against analytic projections (issue 16).
#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <assimp/Exporter.hpp>
#include <assimp/Importer.hpp>

#include "test_support.h"
#include "xyolo/dataset/error.h"
#include "xyolo/dataset/mesh.h"
#include "xyolo/dataset/raster.h"

using namespace xyolo::dataset;
using namespace xyolo::testing;

namespace {

// A unit cube, [-1, 1]^3, red, as an OBJ with its MTL.
void write_cube(const TempDir& dir) {
  write_text(dir.path() / "cube.mtl", "newmtl red\nKd 1 0 0\n");
  write_text(dir.path() / "cube.obj",
             "mtllib cube.mtl\nusemtl red\n"
             "v -1 -1 -1\nv 1 -1 -1\nv 1 1 -1\nv -1 1 -1\nv -1 -1 1\nv 1 -1 1\nv 1 1 1\nv -1 1 1\n"
             "f 1 2 3 4\nf 5 8 7 6\nf 1 5 6 2\nf 2 6 7 3\nf 3 7 8 4\nf 4 8 5 1\n");
}

// A square of side 2 in the z = 0 plane, facing -z, of one colour.
Mesh square(cv::Vec3f rgb) {
  Mesh m;
  m.positions = {{-1, -1, 0}, {1, -1, 0}, {1, 1, 0}, {-1, 1, 0}};
  m.normals.assign(4, {0, 0, -1});
  m.triangles = {{0, 1, 2}, {0, 2, 3}};
  m.triangle_material = {0, 0};
  m.materials = {{"flat", rgb, {}}};
  return m;
}

cv::Matx44d translation(double x, double y, double z) {
  return cv::Matx44d(1, 0, 0, x, 0, 1, 0, y, 0, 0, 1, z, 0, 0, 0, 1);
}

}  // namespace

TEST(Mesh, LoadsAnObjWithItsMaterial) {
  TempDir dir;
  write_cube(dir);
  const Mesh cube = load_mesh(dir.str("cube.obj"));
  EXPECT_EQ(cube.triangles.size(), 12u) << "6 quads, triangulated";
  EXPECT_EQ(cube.positions.size(), cube.normals.size());
  EXPECT_EQ(cube.lowest(), cv::Vec3f(-1, -1, -1));
  EXPECT_EQ(cube.highest(), cv::Vec3f(1, 1, 1));
  bool red = false;
  for (const MeshMaterial& m : cube.materials)
    red |= m.name == "red" && m.diffuse == cv::Vec3f(1, 0, 0);
  EXPECT_TRUE(red);
  for (int m : cube.triangle_material) EXPECT_EQ(cube.materials[size_t(m)].name, "red");
}

// The other formats the issue names, each the same unit cube: STL and PLY written by hand (ASCII),
// FBX exported by assimp from the OBJ, as ASCII FBX: assimp 5.2 does not read back the binary FBX
// its own exporter writes ("FBX-Tokenize ... block offset is out of range").
TEST(Mesh, LoadsStlPlyAndFbx) {
  TempDir dir;
  write_cube(dir);
  const Mesh obj = load_mesh(dir.str("cube.obj"));
  std::string stl = "solid cube\n";
  for (const cv::Vec3i& t : obj.triangles) {
    stl += " facet normal 0 0 0\n  outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const cv::Vec3f& p = obj.positions[size_t(t[k])];
      stl += "   vertex " + std::to_string(p[0]) + " " + std::to_string(p[1]) + " " +
             std::to_string(p[2]) + "\n";
    }
    stl += "  endloop\n endfacet\n";
  }
  write_text(dir.path() / "cube.stl", stl + "endsolid cube\n");
  write_text(
      dir.path() / "cube.ply",
      "ply\nformat ascii 1.0\nelement vertex 8\nproperty float x\nproperty float y\n"
      "property float z\nelement face 6\nproperty list uchar int vertex_indices\nend_header\n"
      "-1 -1 -1\n1 -1 -1\n1 1 -1\n-1 1 -1\n-1 -1 1\n1 -1 1\n1 1 1\n-1 1 1\n"
      "4 0 1 2 3\n4 4 7 6 5\n4 0 4 5 1\n4 1 5 6 2\n4 2 6 7 3\n4 3 7 4 0\n");
  Assimp::Importer importer;
  const aiScene* scene = importer.ReadFile(dir.str("cube.obj"), aiProcess_Triangulate);
  ASSERT_NE(scene, nullptr) << importer.GetErrorString();
  Assimp::Exporter exporter;
  ASSERT_EQ(exporter.Export(scene, "fbxa", dir.str("cube.fbx")), AI_SUCCESS)
      << exporter.GetErrorString();
  for (const char* name : {"cube.stl", "cube.ply", "cube.fbx"}) {
    const Mesh cube = load_mesh(dir.str(name));
    EXPECT_EQ(cube.triangles.size(), 12u) << name;
    EXPECT_EQ(cube.positions.size(), cube.normals.size()) << name;
    // FBX keeps centimetres or metres as the exporter chose: the box's shape, not its unit.
    const cv::Vec3f size = cube.highest() - cube.lowest();
    EXPECT_GT(size[0], 0) << name;
    EXPECT_FLOAT_EQ(size[0], size[1]) << name;
    EXPECT_FLOAT_EQ(size[0], size[2]) << name;
    if (std::string(name) != "cube.fbx") EXPECT_FLOAT_EQ(size[0], 2) << name;
  }
}

TEST(Mesh, BadFilesAreOneErrorNamingTheFile) {
  TempDir dir;
  write_text(dir.path() / "junk.obj", "this is not\x01\x02 a mesh at all }{\n");
  const std::string junk = message_of<InputError>([&] { load_mesh(dir.str("junk.obj")); });
  EXPECT_EQ(junk.rfind(dir.str("junk.obj") + ": ", 0), 0u) << junk;
  EXPECT_EQ(message_of<InputError>([&] { load_mesh(dir.str("absent.glb")); }),
            dir.str("absent.glb") + ": no such mesh file");
  write_text(dir.path() / "textured.mtl", "newmtl t\nKd 1 1 1\nmap_Kd missing.png\n");
  write_text(dir.path() / "textured.obj",
             "mtllib textured.mtl\nusemtl t\nv 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\n"
             "f 1/1 2/2 3/3\n");
  EXPECT_EQ(message_of<InputError>([&] { load_mesh(dir.str("textured.obj")); }),
            dir.str("textured.obj") + ": texture " + dir.str("missing.png") +
                " is missing or not an image");
}

TEST(Raster, ProjectionIsThePinholeWithOpenCvsRadialModel) {
  CameraProfile camera;  // 640x480, 60 degrees
  EXPECT_NEAR(camera.focal_px(), 320 / std::tan(CV_PI / 6), 1e-9);
  const CameraPose identity;
  cv::Point2d pixel;
  double depth = 0;
  ASSERT_TRUE(project(camera, identity, {0, 0, 5}, pixel, &depth));
  EXPECT_NEAR(pixel.x, 320, 1e-9);
  EXPECT_NEAR(pixel.y, 240, 1e-9);
  EXPECT_NEAR(depth, 5, 1e-12);
  ASSERT_TRUE(project(camera, identity, {1, -0.5, 5}, pixel));
  EXPECT_NEAR(pixel.x, 320 + camera.focal_px() * 0.2, 1e-9);
  EXPECT_NEAR(pixel.y, 240 - camera.focal_px() * 0.1, 1e-9);
  camera.k1 = -0.3, camera.k2 = 0.05;  // barrel, as a wide lens
  ASSERT_TRUE(project(camera, identity, {1, -0.5, 5}, pixel));
  const double r2 = 0.2 * 0.2 + 0.1 * 0.1, radial = 1 - 0.3 * r2 + 0.05 * r2 * r2;
  EXPECT_NEAR(pixel.x, 320 + camera.focal_px() * 0.2 * radial, 1e-9);
  EXPECT_FALSE(project(camera, identity, {0, 0, -1}, pixel)) << "behind the camera";
  // look_at: the camera 1 m up (y down is the world's down), looking at a point on the ground
  // ahead; that point lands in the image centre.
  const CameraPose pose = CameraPose::look_at({0, -1, 0}, {0, 0, 4}, {0, 1, 0});
  ASSERT_TRUE(project(CameraProfile{}, pose, {0, 0, 4}, pixel, &depth));
  EXPECT_NEAR(pixel.x, 320, 1e-9);
  EXPECT_NEAR(pixel.y, 240, 1e-9);
  EXPECT_NEAR(depth, std::sqrt(17.0), 1e-9);
}

// ray_through inverts the projection over the whole image, corners included, for no lens,
// robocup_ml's barrel fisheye and a pincushion one.
TEST(Raster, TheRayThroughAPixelProjectsBackOntoIt) {
  for (const cv::Vec2d k : {cv::Vec2d(0, 0), cv::Vec2d(-0.285, 0.04), cv::Vec2d(0.1, 0)}) {
    const CameraProfile camera{608, 800, 67, k[0], k[1]};
    double worst = 0;
    for (const cv::Point2d pixel : {cv::Point2d(304, 400), cv::Point2d(0, 0), cv::Point2d(608, 800),
                                    cv::Point2d(500, 120), cv::Point2d(10, 700)}) {
      const cv::Vec3d ray = ray_through(camera, pixel);
      EXPECT_NEAR(cv::norm(ray), 1, 1e-12);
      cv::Point2d back;
      ASSERT_TRUE(project(camera, CameraPose{}, ray * 3.0, back));
      worst = std::max(worst, cv::norm(back - pixel));
    }
    EXPECT_LT(worst, 1e-6) << "k1 " << k[0] << ", px";
  }
}

TEST(Raster, ASquareCoversItsProjectedCornersAndIsShaded) {
  const CameraProfile camera;
  const CameraPose pose;
  RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
  Light light;
  light.towards_sun = {0, 0, -1};  // straight at the square's face
  draw_mesh(square({1, 0, 0}), translation(0, 0, 5), 7, camera, pose, light, target);
  // Corners at (+-1, +-1, 5): x = 320 +- f/5, y = 240 +- f/5.
  const double half = camera.focal_px() / 5;
  const cv::Rect covered = cv::boundingRect(target.ids == 7);
  EXPECT_NEAR(covered.x, 320 - half, 1.0);
  EXPECT_NEAR(covered.x + covered.width, 320 + half, 1.0);
  EXPECT_NEAR(covered.y, 240 - half, 1.0);
  EXPECT_NEAR(covered.y + covered.height, 240 + half, 1.0);
  EXPECT_NEAR(double(cv::countNonZero(target.ids == 7)), 4 * half * half, 4 * 2 * half)
      << "the whole square, no holes along its diagonal";
  EXPECT_EQ(target.colour.at<cv::Vec3b>(240, 320), cv::Vec3b(0, 0, 255)) << "red, fully lit";
  EXPECT_NEAR(target.depth.at<float>(240, 320), 5, 1e-5);
  light.towards_sun = {0, 0, 1};  // from behind: ambient only
  RenderTarget dark = make_target(camera, cv::Scalar(0, 0, 0));
  draw_mesh(square({1, 0, 0}), translation(0, 0, 5), 7, camera, pose, light, dark);
  EXPECT_EQ(dark.colour.at<cv::Vec3b>(240, 320), cv::Vec3b(0, 0, 89)) << "255 x 0.35";
}

TEST(Raster, TheNearerSurfaceWinsWhateverTheOrder) {
  const CameraProfile camera;
  const CameraPose pose;
  for (bool near_first : {true, false}) {
    RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
    const auto draw_near = [&] {
      draw_mesh(square({0, 1, 0}), translation(0, 0, 3), 1, camera, pose, Light{}, target);
    };
    const auto draw_far = [&] {
      draw_mesh(square({0, 0, 1}), translation(0, 0, 6), 2, camera, pose, Light{}, target);
    };
    if (near_first)
      draw_near(), draw_far();
    else
      draw_far(), draw_near();
    EXPECT_EQ(target.ids.at<int>(240, 320), 1) << near_first;
    EXPECT_NEAR(target.depth.at<float>(240, 320), 3, 1e-5);
    EXPECT_EQ(target.ids.at<int>(0, 0), -1) << "nothing drawn in the corner";
  }
  // A cube seen from the front shows its front face (depth 4 for the cube at 5).
  TempDir dir;
  write_cube(dir);
  RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
  draw_mesh(load_mesh(dir.str("cube.obj")), translation(0, 0, 5), 3, camera, pose, Light{}, target);
  EXPECT_NEAR(target.depth.at<float>(240, 320), 4, 1e-5);
}

// The field runs from under the camera to the horizon: its quad crosses the near plane, and the
// part in front of the camera is drawn (clipped), up to where the ground meets the horizon.
TEST(Raster, AGroundPlaneBehindAndInFrontOfTheCameraIsClipped) {
  const CameraProfile camera;
  const CameraPose pose = CameraPose::look_at({0, -0.6, 0}, {0, -0.6, 10}, {0, 1, 0});  // level
  Mesh ground;
  ground.positions = {{-50, 0, -50}, {50, 0, -50}, {50, 0, 50}, {-50, 0, 50}};  // y = 0, 0.6 below
  ground.normals.assign(4, {0, -1, 0});
  ground.triangles = {{0, 1, 2}, {0, 2, 3}};
  ground.triangle_material = {0, 0};
  ground.materials = {{"grass", {0, 0.6f, 0}, {}}};
  RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
  draw_mesh(ground, cv::Matx44d::eye(), 5, camera, pose, Light{}, target);
  EXPECT_EQ(target.ids.at<int>(camera.height - 1, 0), 5) << "the ground under the camera";
  EXPECT_EQ(target.ids.at<int>(camera.height - 1, camera.width - 1), 5);
  EXPECT_EQ(target.ids.at<int>(camera.height / 2 - 2, camera.width / 2), -1) << "the sky";
  // The row where the far edge (z = 50, 0.6 below the eye) appears: 240 + f * 0.6 / 50.
  const int horizon = int(std::ceil(240 + camera.focal_px() * 0.6 / 50 - 0.5));
  EXPECT_EQ(target.ids.at<int>(horizon + 1, camera.width / 2), 5);
  EXPECT_EQ(target.ids.at<int>(horizon - 2, camera.width / 2), -1);
  // Depth along the image's centre column: the ground at row y is 0.6 f / (y + 0.5 - 240) away.
  const int row = 400;
  EXPECT_NEAR(target.depth.at<float>(row, 320), 0.6 * camera.focal_px() / (row + 0.5 - 240), 1e-3);
}

// A box over the ground, the sun straight above: its shadow is its footprint, darkened to the
// ambient share of the light; the ground beside it keeps the sun.
TEST(Raster, AShadowFallsOnTheGroundUnderTheSun) {
  const CameraProfile camera;
  const CameraPose pose = CameraPose::look_at({0, -2, 2}, {0, 0, 0}, {0, 0, -1});
  Mesh ground = square({0.2f, 0.6f, 0.2f});  // z = 0, 2 x 2, scaled up below
  ground.normals.assign(4, {0, 0, 1});
  const cv::Matx44d big(5, 0, 0, 0, 0, 5, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1);
  Mesh box = square({1, 1, 1});  // a 0.4 m square lid 0.5 m up: its shadow is below it
  const cv::Matx44d lid(0.2, 0, 0, 1, 0, 0.2, 0, 0, 0, 0, 1, 0.5, 0, 0, 0, 1);
  Light light;
  light.towards_sun = {0, 0, 1};
  RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
  draw_mesh(ground, big, 0, camera, pose, light, target);
  const cv::Mat lit = target.colour.clone();
  draw_shadow(box, lid, 0, 0, camera, pose, light, target);
  cv::Point2d under, beside;
  ASSERT_TRUE(project(camera, pose, {1, 0, 0}, under));
  ASSERT_TRUE(project(camera, pose, {-1, 0, 0}, beside));
  const cv::Point u(int(under.x), int(under.y)), b(int(beside.x), int(beside.y));
  EXPECT_EQ(target.shadowed.at<uchar>(u), 255);
  EXPECT_EQ(target.shadowed.at<uchar>(b), 0);
  EXPECT_EQ(target.colour.at<cv::Vec3b>(b), lit.at<cv::Vec3b>(b));
  const double keep = light.ambient / (light.ambient + light.sun);
  EXPECT_NEAR(target.colour.at<cv::Vec3b>(u)[1], lit.at<cv::Vec3b>(u)[1] * keep, 1.0);
  // Drawn twice, the shadow does not darken twice.
  draw_shadow(box, lid, 0, 0, camera, pose, light, target);
  EXPECT_NEAR(target.colour.at<cv::Vec3b>(u)[1], lit.at<cv::Vec3b>(u)[1] * keep, 1.0);
  light.towards_sun = {1, 0, 0};  // on the horizon: no shadow
  RenderTarget dusk = make_target(camera, cv::Scalar(0, 0, 0));
  draw_mesh(ground, big, 0, camera, pose, light, dusk);
  draw_shadow(box, lid, 0, 0, camera, pose, light, dusk);
  EXPECT_EQ(cv::countNonZero(dusk.shadowed), 0);
}

// A 1-texel checkerboard seen from afar: mipmaps give its mean grey; nearest texels alias to
// black and white.
TEST(Raster, MipmapsFilterADistantTexture) {
  cv::Mat checker(256, 256, CV_8UC3);
  for (int y = 0; y < 256; ++y)
    for (int x = 0; x < 256; ++x)
      checker.at<cv::Vec3b>(y, x) = cv::Vec3b::all((x + y) % 2 ? 255 : 0);
  Mesh far_square = square({1, 1, 1});
  far_square.uvs = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  far_square.materials[0].texture = checker;
  Light light;
  light.towards_sun = {0, 0, -1}, light.ambient = 0, light.sun = 1;
  const CameraProfile camera;
  const auto spread = [&](bool mipmapped) {
    far_square.materials[0].mipmaps.clear();
    if (mipmapped) build_mipmaps(far_square.materials[0]);
    RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
    draw_mesh(far_square, translation(0, 0, 20), 1, camera, CameraPose{}, light, target);
    cv::Mat grey;
    cv::cvtColor(target.colour, grey, cv::COLOR_BGR2GRAY);
    cv::Scalar mean, deviation;
    cv::meanStdDev(grey, mean, deviation, target.ids == 1);
    EXPECT_NEAR(mean[0], 127.5, 40) << mipmapped;
    return deviation[0];
  };
  EXPECT_GT(spread(false), 80) << "aliased";
  EXPECT_LT(spread(true), 10) << "filtered";
}

TEST(Raster, ObjectOutlinesAreSmoothed) {
  const CameraProfile camera;
  RenderTarget target = make_target(camera, cv::Scalar(0, 0, 0));
  draw_mesh(square({1, 1, 1}), translation(0, 0, 5), 1, camera, CameraPose{}, Light{}, target);
  const cv::Rect inside = cv::boundingRect(target.ids == 1);
  const cv::Vec3b centre = target.colour.at<cv::Vec3b>(240, 320);
  smooth_object_edges(target);
  const cv::Vec3b edge = target.colour.at<cv::Vec3b>(240, inside.x);
  EXPECT_GT(edge[0], 0);
  EXPECT_LT(edge[0], centre[0]) << "the outline blends with the background";
  EXPECT_EQ(target.colour.at<cv::Vec3b>(240, 320), centre) << "the inside stays";
}
