// Synthetic soccer-field scenes with their ImageTagger annotations: the data the project makes
// itself, for the README's main command and for tests on a machine with no other data.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "xyolo/dataset/annotation.h"

namespace xyolo::dataset {

// One rendered scene: BGR pixels and the annotations an ImageTagger user would have drawn
// (ball: 2-point box; goal post: 4-point polygon in a random point order; robot: box).
struct Scene {
  cv::Mat image;
  std::vector<Annotation> annotations;
};

// Draws scenes. The flat OpenCV renderer is the first; a renderer of 3-D meshes fits the same
// interface.
class SceneRenderer {
 public:
  virtual ~SceneRenderer() = default;
  virtual Scene render(std::mt19937_64& rng) const = 0;
};

// A green textured field with white lines under a wall, white goal posts standing on the field,
// a patterned ball sized by its distance, sometimes a robot, motion blur and image noise.
class FlatSceneRenderer : public SceneRenderer {
 public:
  FlatSceneRenderer(int width, int height) : width_(width), height_(height) {}
  Scene render(std::mt19937_64& rng) const override;

 private:
  int width_, height_;
};

struct SynthOptions {
  int count = 200;
  int width = 416;
  int height = 320;
  uint64_t seed = 1;
  int imagesets = 8;  // scenes are spread over this many imagesets (split groups)
  int threads = 0;
  std::ostream* progress = nullptr;
};

// Renders options.count scenes into DIR/images/ and writes DIR/annotations.yaml, an ImageTagger
// YAML export in TORSO-21's merged shape (image names "<imageset>-synth_NNNNN.jpg"), and
// DIR/preview.png, the first scenes with their labels drawn. The same seed gives the same files.
// Built in a temporary folder and renamed: nothing half-written.
void write_synthetic_export(const std::string& dir, const SynthOptions& options,
                            const SceneRenderer& renderer);

}  // namespace xyolo::dataset
