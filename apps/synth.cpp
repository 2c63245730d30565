// xyolo synth -n N -o DIR: synthetic field scenes with an ImageTagger YAML export: flat 2-D
// scenes, 3-D mesh scenes (--scene SCENE.yaml, --ball MESH), or a team's own labelled frames with
// a new ball painted over the old (--repaint EXPORT) or more balls on their ground (--place-balls
// EXPORT).
// xyolo meshes -o DIR: the project's own meshes as glTF (ball, goal post, robot).
#include <filesystem>
#include <iostream>
#include <tuple>

#include "command.h"
#include "dataset_options.h"
#include "xyolo/dataset/readers.h"
#include "xyolo/dataset/real_frames.h"
#include "xyolo/dataset/scene.h"
#include "xyolo/dataset/shapes.h"
#include "xyolo/dataset/synth.h"

namespace xyolo::apps {

struct SynthOptions {
  dataset::SynthOptions synth;
  std::string out, scene, repaint, place_balls, images;
  std::vector<std::string> balls;  // --ball: one mesh, or several with --place-balls
  double ball_diameter = 0;
  dataset::RealFrameOptions frame_options;  // its lens defaults: robocup_ml's
  std::string size = "416x320";
  bool size_given = false, lens_given = false, quiet = false;
};

// A team's own frames: their balls painted over by the new ball, or more balls placed.
static int run_on_frames(const SynthOptions& o) {
  if (!o.scene.empty() && !o.place_balls.empty() && o.lens_given)
    throw std::invalid_argument("give the frames' lens by --scene or by --fov/--k1/--k2, not both");
  if (!o.scene.empty() && !o.repaint.empty())
    throw std::invalid_argument("--repaint takes the lens from --fov/--k1/--k2, not --scene");
  if (!o.repaint.empty() && !o.place_balls.empty())
    throw std::invalid_argument("give --repaint or --place-balls, not both");
  dataset::ReadOptions read;
  read.images_dir = o.images;
  dataset::RealFrameOptions frames = o.frame_options;
  frames.ball_mesh = o.balls.empty() ? "" : o.balls[0];
  if (o.ball_diameter > 0) frames.ball_diameter = o.ball_diameter;
  if (!o.repaint.empty()) {
    dataset::RepaintOptions repaint;
    static_cast<dataset::RealFrameOptions&>(repaint) = frames;
    const dataset::BallRepainter renderer(dataset::read_export(o.repaint, read), repaint);
    if (!o.quiet)
      std::cerr << "synth: " << renderer.paintable_balls() << " labelled balls to paint over\n";
    dataset::write_synthetic_export(o.out, o.synth, renderer);
    std::cout << "wrote " << o.synth.count << " repainted frames: " << o.out
              << "/annotations.yaml with images in " << o.out << "/images\n";
    return 0;
  }
  // The frames' camera and balls from a scene (examples/scenes/robocup-ml.yaml), else the flags'.
  dataset::PlaceOptions place;
  if (!o.scene.empty()) {
    place = dataset::place_options_from(dataset::read_scene_config(o.scene));
    if (!o.balls.empty()) place.ball_mesh = o.balls[0];
    if (o.ball_diameter > 0) place.ball_diameter = o.ball_diameter;
  } else {
    static_cast<dataset::RealFrameOptions&>(place) = frames;
  }
  place.ball_meshes = o.balls;
  const dataset::BallPlacer renderer(dataset::read_export(o.place_balls, read), place);
  if (!o.quiet)
    std::cerr << "synth: " << renderer.usable_frames()
              << " frames whose balls put the camera above their ground\n";
  dataset::write_synthetic_export(o.out, o.synth, renderer);
  std::cout << "wrote " << o.synth.count << " frames with placed balls: " << o.out
            << "/annotations.yaml with images in " << o.out << "/images\n";
  return 0;
}

static int run_synth(SynthOptions o) {
  if (o.balls.size() > 1 && o.place_balls.empty())
    throw std::invalid_argument("--ball: one mesh (several only with --place-balls)");
  std::tie(o.synth.width, o.synth.height) = parse_size(o.size);
  if (o.synth.width < 32 || o.synth.height < 32)
    throw std::invalid_argument("--size " + o.size + ": expected WxH of at least 32x32");
  o.synth.progress = o.quiet ? nullptr : &std::cerr;
  if (!o.repaint.empty() || !o.place_balls.empty()) return run_on_frames(o);
  const bool mesh = !o.scene.empty() || !o.balls.empty() || o.ball_diameter > 0;
  dataset::SceneConfig scene;
  if (!o.scene.empty()) scene = dataset::read_scene_config(o.scene);
  if (!o.balls.empty()) scene.ball_mesh = o.balls[0];
  if (o.ball_diameter > 0) scene.ball_diameter = o.ball_diameter;
  if (o.size_given) scene.camera.width = o.synth.width, scene.camera.height = o.synth.height;
  if (mesh && scene.type == "mesh") {
    dataset::write_synthetic_export(o.out, o.synth, dataset::MeshSceneRenderer(scene));
  } else {
    const int width = mesh ? scene.camera.width : o.synth.width;
    const int height = mesh ? scene.camera.height : o.synth.height;
    dataset::write_synthetic_export(o.out, o.synth, dataset::FlatSceneRenderer(width, height));
  }
  std::cout << "wrote " << o.synth.count << " scenes: " << o.out
            << "/annotations.yaml with images in " << o.out << "/images\n";
  return 0;
}

void add_synth(CLI::App& app, Run& run) {
  auto o = std::make_shared<SynthOptions>();
  CLI::App* c =
      app.add_subcommand("synth", "draw synthetic field scenes with an ImageTagger YAML export");
  c->add_option("-n,--count", o->synth.count, "number of scenes")->capture_default_str();
  c->add_option("-o,--out", o->out, "output folder (must not exist)")->required();
  c->add_option("--scene", o->scene,
                "SCENE.yaml: 3-D mesh scenes (schemas/scene.schema.json; "
                "examples/scenes/humanoid.yaml)");
  c->add_option("--ball", o->balls,
                "a ball mesh (OBJ, glTF, STL, PLY, FBX) in 3-D scenes, scaled to --ball-diameter "
                "(with --place-balls, several: one drawn at random for each ball)");
  c->add_option("--repaint", o->repaint,
                "an ImageTagger export (with --images): its frames, each labelled ball painted "
                "over by the ball mesh (--ball), the other labels kept");
  c->add_option("--place-balls", o->place_balls,
                "an ImageTagger export (with --images): its frames with 1-2 more balls (--ball) "
                "on the ground that their labelled balls give, the labels kept; --scene "
                "SCENE.yaml describes their camera (examples/scenes/robocup-ml.yaml)");
  c->add_option("--images", o->images, "the folder of the export's images");
  const auto lens = [o](const std::string&) { o->lens_given = true; };
  c->add_option("--fov", o->frame_options.horizontal_fov_deg,
                "with frames: their horizontal field of view, degrees (robocup_ml's)")
      ->capture_default_str()
      ->each(lens);
  c->add_option("--k1", o->frame_options.k1,
                "with frames: their radial distortion k1 (robocup_ml's)")
      ->capture_default_str()
      ->each(lens);
  c->add_option("--k2", o->frame_options.k2, "with frames: their radial distortion k2")
      ->capture_default_str()
      ->each(lens);
  c->add_option("--ball-diameter", o->ball_diameter,
                "the ball's diameter in metres (default: the scene's, 0.15)");
  c->add_option("--size", o->size, "image size WxH (3-D scenes: the camera's, default 640x480)")
      ->capture_default_str()
      ->each([o](const std::string&) { o->size_given = true; });
  c->add_option("--seed", o->synth.seed, "random seed: the same seed gives the same scenes")
      ->capture_default_str();
  c->add_option("--imagesets", o->synth.imagesets, "imagesets the scenes are spread over")
      ->capture_default_str();
  c->add_option("--threads", o->synth.threads, "worker threads (0: all cores)")
      ->capture_default_str();
  c->add_flag("--quiet", o->quiet, "no progress lines");
  c->callback([o, &run] { run = [o] { return run_synth(*o); }; });
}

static int run_meshes(const std::string& out, double ball_diameter) {
  std::filesystem::create_directories(out);
  const auto write = [&](const dataset::Mesh& mesh, const std::string& name) {
    const std::string path = (std::filesystem::path(out) / name).string();
    dataset::write_gltf(mesh, path);
    std::cout << "wrote " << path << "\n";
  };
  write(dataset::make_football(ball_diameter), "ball.gltf");
  // robocup_ml's balls are plain, yellow or cream (as its labelled balls show).
  write(dataset::make_sphere(ball_diameter / 2, 24, 48, {"yellow", {0.8f, 0.76f, 0.21f}, {}, {}}),
        "ball-yellow.gltf");
  write(dataset::make_sphere(ball_diameter / 2, 24, 48, {"cream", {0.9f, 0.78f, 0.6f}, {}, {}}),
        "ball-cream.gltf");
  const dataset::MeshMaterial paint{"goal", {0.95f, 0.95f, 0.95f}, {}, {}};
  write(dataset::make_cylinder(0.05, 1.2, 16, paint), "goal-post.gltf");
  write(dataset::make_robot(0.65), "robot.gltf");
  return 0;
}

void add_meshes(CLI::App& app, Run& run) {
  auto out = std::make_shared<std::string>();
  auto diameter = std::make_shared<double>(0.15);
  CLI::App* c = app.add_subcommand("meshes",
                                   "write the project's own meshes as glTF: a football, two plain "
                                   "balls, a goal post and a robot");
  c->add_option("-o,--out", *out, "output folder")->required();
  c->add_option("--ball-diameter", *diameter, "the football's diameter, metres")
      ->capture_default_str();
  c->callback(
      [out, diameter, &run] { run = [out, diameter] { return run_meshes(*out, *diameter); }; });
}

}  // namespace xyolo::apps
