// The pieces that the mesh scenes (scene.cpp) and the scenes made of real frames
// (real_frames.cpp) share: random draws, placing meshes and the id buffer's labelled ids.
#pragma once

#include <random>
#include <string>

#include "xyolo/dataset/raster.h"
#include "xyolo/dataset/scene.h"

namespace xyolo::dataset::scene_parts {

// Ids in a RenderTarget's id buffer from here on are the labelled objects.
constexpr int kFirstLabelled = 10;

double uniform(std::mt19937_64& rng, double a, double b);
double uniform(std::mt19937_64& rng, const Range& r);
int count_in(std::mt19937_64& rng, const Range& r);  // an integer in [min, max]
double radians(double degrees);

cv::Matx44d translation(const cv::Vec3d& t);
// Rodrigues' formula: a turn by |axis_angle| radians about its direction.
cv::Matx44d rotation(const cv::Vec3d& axis_angle);
// A turn about a random axis by a random angle.
cv::Matx44d random_turn(std::mt19937_64& rng);

// The pixels a mesh can cover: its projected vertices' box, or the whole image when a vertex is
// behind the camera (its projection is unbounded).
cv::Rect screen_bounds(const Mesh& mesh, const cv::Matx44d& to_world, const CameraProfile& camera,
                       const CameraPose& pose);

// Meshes come in any unit: a file's mesh scaled to the size the scene gives (InputError naming
// the file where it cannot be).
Mesh fitted(const std::string& path, const cv::Matx44d& turn, double size, bool by_height);

}  // namespace xyolo::dataset::scene_parts
