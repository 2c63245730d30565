#include "xyolo/dataset/augment.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <filesystem>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "colour_pass.h"
#include "text_util.h"
#include "xyolo/dataset/draw.h"
#include "xyolo/dataset/error.h"
#include "xyolo/dataset/schema.h"
#include "yaml_tree.h"

namespace fs = std::filesystem;

namespace xyolo::dataset {
namespace {

double uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * double(rng() >> 11) * (1.0 / 9007199254740992.0);
}
bool chance(std::mt19937_64& rng, double p) {
  return p > 0 && uniform(rng, 0, 1) < p;
}
int uniform_int(std::mt19937_64& rng, int lo, int hi) {
  return lo + int(rng() % uint64_t(hi - lo + 1));
}

// Darknet's rand_scale: U(1, s), inverted half of the time.
double rand_scale(std::mt19937_64& rng, double s) {
  const double scale = uniform(rng, 1, s);
  return rng() % 2 ? scale : 1 / scale;
}

// dst = a * src + b on each axis, in continuous pixel coordinates (pixel i covers [i, i + 1)).
struct Placing {
  double ax, bx, ay, by;
  bool
      grey_fill;  // letterbox and Darknet's placement fill with grey, AlexeyAB's crop with the mean
};

Placing choose_placement(const AugmentConfig& c, int ow, int oh, std::mt19937_64& rng) {
  const double W = c.output.width, H = c.output.height, j = c.geometric.jitter;
  if (c.output.placement == Placement::kDarknet) {  // PJ load_data_detection, scale 1
    const double dw = j * ow, dh = j * oh;
    const double new_ar = (ow + uniform(rng, -dw, dw)) / (oh + uniform(rng, -dh, dh));
    double nw, nh;
    if (new_ar < 1) {
      nh = H, nw = nh * new_ar;
    } else {
      nw = W, nh = nw / new_ar;
    }
    const double dx = uniform(rng, 0, W - nw), dy = uniform(rng, 0, H - nh);
    return {nw / ow, dx, nh / oh, dy, true};
  }
  // AlexeyAB: each side's offset ~ U(-jitter x side, +jitter x side), as an int; may pad.
  const int dw = int(j * ow), dh = int(j * oh);
  int pleft = dw ? uniform_int(rng, -dw, dw) : 0, pright = dw ? uniform_int(rng, -dw, dw) : 0;
  int ptop = dh ? uniform_int(rng, -dh, dh) : 0, pbottom = dh ? uniform_int(rng, -dh, dh) : 0;
  if (c.geometric.resize != 1) {  // AlexeyAB's resize (his load_data_detection)
    // Each side of the crop moves by a draw from (r - 1) / 2 of the image outwards (a pad: zoom out
    // to 1/r) to, for r > 1, (1 - 1/r) / 2 inwards (zoom in to r); left and top share one draw,
    // right and bottom another, so the scale changes alike on both axes. r < 1 only zooms out.
    const double r = c.geometric.resize, down = std::min(r, 1 / r), up = std::max(r, 1 / r);
    const int out_w = int(ow * (1 - 1 / down) / 2), out_h = int(oh * (1 - 1 / down) / 2);
    const int in_w = r < 1 ? 0 : int(ow * (1 - 1 / up) / 2),
              in_h = r < 1 ? 0 : int(oh * (1 - 1 / up) / 2);
    const double near_side = uniform(rng, 0, 1), far_side = uniform(rng, 0, 1);
    pleft = int(pleft + out_w + near_side * (in_w - out_w));
    ptop = int(ptop + out_h + near_side * (in_h - out_h));
    pright = int(pright + out_w + far_side * (in_w - out_w));
    pbottom = int(pbottom + out_h + far_side * (in_h - out_h));
    if (ow - pleft - pright <= 0 || oh - ptop - pbottom <= 0)  // his reset of an empty crop
      pleft = pright = ptop = pbottom = 0;
  }
  double cw = ow - pleft - pright, ch = oh - ptop - pbottom, x0 = pleft, y0 = ptop;
  const double zoom = uniform(rng, c.geometric.min_scale, c.geometric.max_scale);
  x0 += (cw - cw / zoom) / 2, y0 += (ch - ch / zoom) / 2, cw /= zoom, ch /= zoom;
  if (c.output.placement == Placement::kLetterbox) {
    const double k = std::min(W / cw, H / ch);
    return {k, (W - cw * k) / 2 - x0 * k, k, (H - ch * k) / 2 - y0 * k, true};
  }
  return {W / cw, -x0 * W / cw, H / ch, -y0 * H / ch, false};
}

// The box [x1, x2) x [y1, y2) (output pixels) clipped to `bounds` and normalised to the output;
// false, counted, when under 1 px or under min_visible of its area.
bool clip_box(int cls, double x1, double y1, double x2, double y2, const cv::Rect2d& bounds,
              const AugmentConfig& c, AugmentCounts& counts, std::vector<LabelBox>& out) {
  const double W = c.output.width, H = c.output.height;
  const double area = (x2 - x1) * (y2 - y1);
  const double cx1 = std::clamp(x1, bounds.x, bounds.br().x);
  const double cx2 = std::clamp(x2, bounds.x, bounds.br().x);
  const double cy1 = std::clamp(y1, bounds.y, bounds.br().y);
  const double cy2 = std::clamp(y2, bounds.y, bounds.br().y);
  const double visible = area > 0 ? (cx2 - cx1) * (cy2 - cy1) / area : 0;
  if (cx2 - cx1 < 1 || cy2 - cy1 < 1) {
    ++counts.dropped_tiny;
    return false;
  }
  if (visible < c.geometric.min_visible) {
    ++counts.dropped_invisible;
    return false;
  }
  out.push_back({cls, (cx1 + cx2) / 2 / W, (cy1 + cy2) / 2 / H, (cx2 - cx1) / W, (cy2 - cy1) / H});
  return true;
}

std::vector<LabelBox> place_boxes(const std::vector<LabelBox>& boxes, const Placing& p, int ow,
                                  int oh, const AugmentConfig& c, AugmentCounts& counts) {
  const cv::Rect2d output(0, 0, c.output.width, c.output.height);
  std::vector<LabelBox> out;
  for (const LabelBox& b : boxes) {
    double x1 = p.ax * (b.cx - b.w / 2) * ow + p.bx, x2 = p.ax * (b.cx + b.w / 2) * ow + p.bx;
    const double y1 = p.ay * (b.cy - b.h / 2) * oh + p.by, y2 = p.ay * (b.cy + b.h / 2) * oh + p.by;
    if (x1 > x2) std::swap(x1, x2);  // flipped
    clip_box(b.cls, x1, y1, x2, y2, output, c, counts, out);
  }
  return out;
}

void draw_hsv(const AugmentConfig::Photometric& p, std::mt19937_64& rng, ColourPlan& plan) {
  const double dhue = uniform(rng, -p.hue, p.hue), dsat = rand_scale(rng, p.saturation);
  const double dexp = rand_scale(rng, p.exposure);
  plan.hsv = !(dhue == 0 && dsat == 1 && dexp == 1);
  plan.hue = float(dhue), plan.saturation = float(dsat), plan.exposure = float(dexp);
}

void draw_brightness_contrast(const AugmentConfig::Photometric& p, std::mt19937_64& rng,
                              ColourPlan& plan) {
  if (p.brightness == 0 && p.contrast == 0) return;
  plan.gain = float(1 + uniform(rng, -p.contrast, p.contrast));
  plan.shift = float(255 * uniform(rng, -p.brightness, p.brightness));
}

void motion_blur(cv::Mat& image, const AugmentConfig::MotionBlur& m, std::mt19937_64& rng) {
  if (!chance(rng, m.probability)) return;
  if (chance(rng, m.gaussian_probability)) {
    cv::GaussianBlur(image, image, cv::Size(), std::max(0.3, uniform(rng, 0.3, m.max_sigma)));
    return;
  }
  const int length = uniform_int(rng, m.min_length, m.max_length);
  if (length < 2) return;
  line_motion_blur(image, length, uniform(rng, 0, CV_PI));
}

// Shadows multiply every channel by 1 - strength x mask (the HSV value falls, hue and saturation
// stay); sunlight adds warm light x mask, clipped later (overexposure). Noise: a window of a fixed
// tile. All three become image-sized maps of the colour pass.
void draw_light_and_shade(int W, int H, const AugmentConfig& c, std::mt19937_64& rng,
                          ColourPlan& plan) {
  const bool shade = chance(rng, c.shadows.probability), sun = chance(rng, c.sunlight.probability);
  const int side = std::min(W, H);
  // Soft masks are drawn and blurred at 1/8 of the size, then enlarged: a full-size blur of sigma
  // 13 px cost more than all other effects together.
  constexpr int kShrink = 8;
  const int mw = std::max(2, W / kShrink), mh = std::max(2, H / kShrink);
  const double ms = double(mw) / W;
  const auto enlarge = [&](const cv::Mat& small, double sigma) {
    cv::Mat blurred, full;
    cv::GaussianBlur(small, blurred, cv::Size(), std::max(0.5, sigma * ms));
    cv::resize(blurred, full, cv::Size(W, H), 0, 0, cv::INTER_LINEAR);
    return full;
  };
  if (shade) {
    cv::Mat mask = cv::Mat::zeros(mh, mw, CV_32F);
    const int count = uniform_int(rng, 1, c.shadows.max_count);
    for (int k = 0; k < count; ++k) {
      // A robot's, a person's or a goal frame's shadow: a convex blob from the field's lower part.
      const cv::Point2d centre(uniform(rng, 0, W), uniform(rng, H * 0.3, H));
      const double radius = side * uniform(rng, 0.1, 0.35), stretch = uniform(rng, 0.4, 2.5);
      std::vector<cv::Point> polygon;
      const int corners = uniform_int(rng, 4, 7);
      for (int i = 0; i < corners; ++i) {
        const double a = 2 * CV_PI * (i + uniform(rng, -0.3, 0.3)) / corners,
                     r = radius * uniform(rng, 0.6, 1.0);
        polygon.emplace_back(cvRound((centre.x + r * std::cos(a) * stretch) * ms),
                             cvRound((centre.y + r * std::sin(a)) * ms));
      }
      cv::fillConvexPoly(mask, polygon,
                         cv::Scalar(uniform(rng, c.shadows.min_strength, c.shadows.max_strength)));
    }
    plan.keep = 1 - enlarge(mask, std::max(0.5, c.shadows.softness * side));
  }
  if (sun) {
    cv::Mat mask = cv::Mat::zeros(mh, mw, CV_32F);
    const int count = uniform_int(rng, 1, c.sunlight.max_count);
    for (int k = 0; k < count; ++k) {
      const cv::Point centre(cvRound(uniform(rng, 0, W) * ms), cvRound(uniform(rng, 0, H) * ms));
      const double r = side * uniform(rng, c.sunlight.min_size, c.sunlight.max_size) * ms;
      const cv::Size axes(std::max(1, cvRound(r * uniform(rng, 0.5, 1.5))),
                          std::max(1, cvRound(r * uniform(rng, 0.3, 0.8))));
      cv::ellipse(mask, centre, axes, uniform(rng, 0, 180), 0, 360,
                  cv::Scalar(uniform(rng, c.sunlight.min_gain, c.sunlight.max_gain)), cv::FILLED);
    }
    plan.light = enlarge(mask, std::max(1.0, side * c.sunlight.min_size / 2));  // soft falloff
    const float w = float(c.sunlight.warmth);
    plan.warmth[0] = 255 * (1 - w), plan.warmth[1] = 255 * (1 - w / 2), plan.warmth[2] = 255;
  }
  if (c.photometric.noise > 0) {
    // A window at a random offset of one fixed tile of uniform noise (unit standard deviation):
    // drawing fresh noise per image cost a fifth of the whole pipeline.
    static const std::vector<cv::Mat> tile = [] {
      cv::Mat t(512, 512, CV_32FC3);
      cv::RNG fixed(0x5eed);
      fixed.fill(t, cv::RNG::UNIFORM, cv::Scalar::all(-std::sqrt(3.0)),
                 cv::Scalar::all(std::sqrt(3.0)));
      std::vector<cv::Mat> planes;
      cv::split(t, planes);
      return planes;
    }();
    const int tw = tile[0].cols, th = tile[0].rows;
    const bool fits = W <= tw && H <= th;
    const cv::Rect window(fits ? uniform_int(rng, 0, tw - W) : 0,
                          fits ? uniform_int(rng, 0, th - H) : 0, W, H);
    for (int k = 0; k < 3; ++k) {
      if (fits) {
        plan.noise[k] = tile[size_t(k)](window);
      } else {
        cv::resize(tile[size_t(k)], plan.noise[k], cv::Size(W, H), 0, 0, cv::INTER_NEAREST);
      }
    }
    plan.noise_scale = float(255 * c.photometric.noise);
  }
}

void check_probability(double p, const char* name) {
  if (!(p >= 0 && p <= 1))
    throw std::invalid_argument(std::string(name) + " must be a probability in [0, 1]");
}

}  // namespace

AugmentConfig AugmentConfig::all_effects() {
  AugmentConfig c;
  c.geometric.flip = 1;
  c.motion_blur.probability = 1;
  c.shadows.probability = 1;
  c.sunlight.probability = 1;
  c.photometric.brightness = 0.1;
  c.photometric.contrast = 0.2;
  c.photometric.noise = 0.02;
  return c;
}

AugmentConfig AugmentConfig::geometric_only() const {
  AugmentConfig c = *this;
  c.photometric = {0, 1, 1, 0, 0, 0};
  c.motion_blur.probability = 0;
  c.shadows.probability = 0;
  c.sunlight.probability = 0;
  return c;
}

void AugmentConfig::validate() const {
  if (output.width < 8 || output.height < 8)
    throw std::invalid_argument("output.width and height must be at least 8");
  if (!(geometric.jitter >= 0 && geometric.jitter < 0.5))
    throw std::invalid_argument("geometric.jitter must be in [0, 0.5)");
  if (!(geometric.resize > 0)) throw std::invalid_argument("geometric.resize must be positive");
  check_probability(geometric.flip, "geometric.flip");
  check_probability(geometric.min_visible, "geometric.min_visible");
  if (!(geometric.min_scale > 0 && geometric.min_scale <= geometric.max_scale))
    throw std::invalid_argument("geometric.min_scale must be positive and at most max_scale");
  if (!(photometric.saturation >= 1 && photometric.exposure >= 1))
    throw std::invalid_argument(
        "photometric.saturation and exposure are Darknet's factors: at least 1");
  check_probability(motion_blur.probability, "motion_blur.probability");
  check_probability(motion_blur.gaussian_probability, "motion_blur.gaussian_probability");
  if (motion_blur.min_length < 1 || motion_blur.max_length < motion_blur.min_length)
    throw std::invalid_argument("motion_blur.min_length must be at least 1 and at most max_length");
  check_probability(shadows.probability, "shadows.probability");
  if (shadows.max_count < 1 || shadows.min_strength > shadows.max_strength)
    throw std::invalid_argument(
        "shadows.max_count must be at least 1 and min_strength at most max_strength");
  check_probability(mosaic.probability, "mosaic.probability");
  check_probability(sunlight.probability, "sunlight.probability");
  if (sunlight.max_count < 1 || sunlight.min_gain > sunlight.max_gain ||
      sunlight.min_size > sunlight.max_size)
    throw std::invalid_argument("sunlight: max_count at least 1, each min at most its max");
}

AugmentConfig parse_augment_config(const std::string& text, const std::string& file) {
  const nlohmann::json json =
      parse_yaml_config(text, file, "augment-config.schema.json",
                        "an augmentation config is a map of sections (output, geometric, ...)");
  AugmentConfig c;
  const auto get = [&](const char* section, const char* key, auto& value) {
    if (json.contains(section) && json[section].contains(key))
      value = json[section][key].get<std::decay_t<decltype(value)>>();
  };
  get("output", "width", c.output.width);
  get("output", "height", c.output.height);
  if (json.contains("output") && json["output"].contains("placement")) {
    const std::string p = json["output"]["placement"];
    c.output.placement = p == "letterbox" ? Placement::kLetterbox
                         : p == "darknet" ? Placement::kDarknet
                                          : Placement::kStretch;
  }
  get("geometric", "jitter", c.geometric.jitter);
  get("geometric", "flip", c.geometric.flip);
  get("geometric", "min_scale", c.geometric.min_scale);
  get("geometric", "max_scale", c.geometric.max_scale);
  get("geometric", "min_visible", c.geometric.min_visible);
  get("geometric", "resize", c.geometric.resize);
  get("photometric", "hue", c.photometric.hue);
  get("photometric", "saturation", c.photometric.saturation);
  get("photometric", "exposure", c.photometric.exposure);
  get("photometric", "brightness", c.photometric.brightness);
  get("photometric", "contrast", c.photometric.contrast);
  get("photometric", "noise", c.photometric.noise);
  get("motion_blur", "probability", c.motion_blur.probability);
  get("motion_blur", "min_length", c.motion_blur.min_length);
  get("motion_blur", "max_length", c.motion_blur.max_length);
  get("motion_blur", "gaussian_probability", c.motion_blur.gaussian_probability);
  get("motion_blur", "max_sigma", c.motion_blur.max_sigma);
  get("shadows", "probability", c.shadows.probability);
  get("shadows", "max_count", c.shadows.max_count);
  get("shadows", "min_strength", c.shadows.min_strength);
  get("shadows", "max_strength", c.shadows.max_strength);
  get("shadows", "softness", c.shadows.softness);
  get("sunlight", "probability", c.sunlight.probability);
  get("sunlight", "max_count", c.sunlight.max_count);
  get("sunlight", "min_gain", c.sunlight.min_gain);
  get("sunlight", "max_gain", c.sunlight.max_gain);
  get("sunlight", "warmth", c.sunlight.warmth);
  get("sunlight", "min_size", c.sunlight.min_size);
  get("sunlight", "max_size", c.sunlight.max_size);
  get("mosaic", "probability", c.mosaic.probability);
  try {
    c.validate();
  } catch (const std::invalid_argument& e) {
    throw InputError({file, 1}, e.what());
  }
  return c;
}

AugmentConfig read_augment_config(const std::string& path) {
  return parse_augment_config(read_text_file(path), path);
}

namespace {

// Everything but the colour pass: placement, boxes, motion blur, and the colour effects drawn.
struct Prepared {
  cv::Mat image;  // network-sized, 8-bit BGR
  std::vector<LabelBox> boxes;
  ColourPlan colour;
  double left = 0, right = 0, top = 0, bottom = 0;  // the source's extent in the output, px
};

Prepared prepare(const Sample& in, const AugmentConfig& c, std::mt19937_64& rng,
                 AugmentCounts* counts, const cv::Scalar* mean_colour) {
  AugmentCounts local;
  AugmentCounts& n = counts ? *counts : local;
  const int ow = in.image.cols, oh = in.image.rows, W = c.output.width, H = c.output.height;
  Placing p = choose_placement(c, ow, oh, rng);
  if (chance(rng, c.geometric.flip)) p.ax = -p.ax, p.bx = W - p.bx;
  Prepared out;
  const cv::Scalar fill = p.grey_fill   ? cv::Scalar::all(127)
                          : mean_colour ? *mean_colour
                                        : cv::mean(in.image);
  // warpAffine samples at pixel centres: shift the continuous map by half a pixel on both sides.
  const cv::Matx23d m(p.ax, 0, p.bx + 0.5 * p.ax - 0.5, 0, p.ay, p.by + 0.5 * p.ay - 0.5);
  cv::warpAffine(in.image, out.image, m, cv::Size(W, H), cv::INTER_LINEAR, cv::BORDER_CONSTANT,
                 fill);
  out.boxes = place_boxes(in.boxes, p, ow, oh, c, n);
  out.left = std::clamp(std::min(p.bx, p.ax * ow + p.bx), 0.0, double(W));
  out.right = std::clamp(std::max(p.bx, p.ax * ow + p.bx), 0.0, double(W));
  out.top = std::clamp(p.by, 0.0, double(H));
  out.bottom = std::clamp(p.ay * oh + p.by, 0.0, double(H));
  n.boxes_in += int(in.boxes.size());
  n.boxes_out += int(out.boxes.size());
  // The draws keep their order (HSV, brightness/contrast, blur, light and shade, noise); the blur
  // is applied first, to the placed image, and every colour effect after it in one pass.
  draw_hsv(c.photometric, rng, out.colour);
  draw_brightness_contrast(c.photometric, rng, out.colour);
  motion_blur(out.image, c.motion_blur, rng);
  draw_light_and_shade(W, H, c, rng, out.colour);
  return out;
}

}  // namespace

Sample augment(const Sample& in, const AugmentConfig& c, std::mt19937_64& rng,
               AugmentCounts* counts, const cv::Scalar* mean_colour) {
  Prepared prepared = prepare(in, c, rng, counts, mean_colour);
  Sample out;
  apply_colour(prepared.image, prepared.colour, out.image);
  out.boxes = std::move(prepared.boxes);
  return out;
}

std::vector<LabelBox> augment_into(const Sample& in, const AugmentConfig& c, std::mt19937_64& rng,
                                   float* rgb_planes, AugmentCounts* counts,
                                   const cv::Scalar* mean_colour) {
  Prepared prepared = prepare(in, c, rng, counts, mean_colour);
  apply_colour(prepared.image, prepared.colour, rgb_planes);
  return std::move(prepared.boxes);
}

std::vector<LabelBox> mosaic_into(const Sample* const samples[4], const cv::Scalar* const means[4],
                                  const AugmentConfig& c, std::mt19937_64& rng, float* rgb_planes,
                                  AugmentCounts* counts, cv::Point* cut) {
  AugmentCounts local;
  AugmentCounts& n = counts ? *counts : local;
  const int W = c.output.width, H = c.output.height;
  const size_t plane = size_t(W) * H;
  // AlexeyAB's rand_int(w * 0.2, w * 0.8), both ends included
  const int cut_x = uniform_int(rng, int(W * 0.2), int(W * 0.8));
  const int cut_y = uniform_int(rng, int(H * 0.2), int(H * 0.8));
  if (cut) *cut = {cut_x, cut_y};
  thread_local std::vector<float> source;  // one augmented sample; reused, as the loader's batches
  source.resize(3 * plane);
  std::vector<LabelBox> boxes;
  for (int k = 0; k < 4; ++k) {
    const Prepared p = prepare(*samples[k], c, rng, &n, means[k]);
    apply_colour(p.image, p.colour, source.data());
    const bool right_half = k % 2 == 1, lower_half = k >= 2;
    // Past the fill: AlexeyAB's left/right/top/bot_shift, at most the quadrant's size.
    const int shift_left = std::min(cut_x, int(p.left)), shift_top = std::min(cut_y, int(p.top));
    const int shift_right = std::min(W - cut_x, int(W - p.right));
    const int shift_bottom = std::min(H - cut_y, int(H - p.bottom));
    const int x0 = right_half ? cut_x : 0, x1 = right_half ? W : cut_x;
    const int y0 = lower_half ? cut_y : 0, y1 = lower_half ? H : cut_y;
    // The quadrant's pixel (x, y) is the sample's (x - dx, y - dy).
    const int dx = right_half ? cut_x - shift_left : -(W - cut_x - shift_right);
    const int dy = lower_half ? cut_y - shift_top : -(H - cut_y - shift_bottom);
    for (int ch = 0; ch < 3; ++ch)
      for (int y = y0; y < y1; ++y)
        std::copy_n(source.data() + ch * plane + size_t(y - dy) * W + (x0 - dx), x1 - x0,
                    rgb_planes + ch * plane + size_t(y) * W + x0);
    const cv::Rect2d quadrant(x0, y0, x1 - x0, y1 - y0);
    for (const LabelBox& b : p.boxes)  // prepare() counted it out; the cut may drop it after all
      if (!clip_box(b.cls, (b.cx - b.w / 2) * W + dx, (b.cy - b.h / 2) * H + dy,
                    (b.cx + b.w / 2) * W + dx, (b.cy + b.h / 2) * H + dy, quadrant, c, n, boxes))
        --n.boxes_out;
  }
  return boxes;
}

void darknet_distort(cv::Mat& bgr, double hue, double saturation, double exposure) {
  ColourPlan plan;
  plan.hsv = true;
  plan.hue = float(hue), plan.saturation = float(saturation), plan.exposure = float(exposure);
  apply_colour(bgr, plan, bgr);
}

void line_motion_blur(cv::Mat& image, int length, double angle) {
  if (length < 2) return;
  const double r = (length - 1) / 2.0;
  cv::Mat kernel = cv::Mat::zeros(length, length, CV_32F);
  const cv::Point2d c(r, r), d(r * std::cos(angle), r * std::sin(angle));
  cv::line(kernel, cv::Point(cvRound(c.x - d.x), cvRound(c.y - d.y)),
           cv::Point(cvRound(c.x + d.x), cvRound(c.y + d.y)), cv::Scalar(1.0), 1, cv::LINE_8);
  kernel /= cv::sum(kernel)[0];
  cv::filter2D(image, image, -1, kernel, cv::Point(-1, -1), 0, cv::BORDER_REFLECT);
}

namespace {

Sample read_sample(const LoadedDataset& dataset, size_t index) {
  const ImageEntry& entry = dataset.data.images[index];
  const std::string path = (fs::path(entry.images_dir) / entry.name).string();
  Sample sample{cv::imread(path, cv::IMREAD_COLOR), boxes_of(entry, dataset.class_names)};
  if (sample.image.empty()) throw std::runtime_error(path + ": image cannot be decoded");
  return sample;
}

// Image `index` (already read: `sample`) with the three images a quarter of the list apart.
Sample mosaic_preview(const LoadedDataset& dataset, size_t index, const Sample& sample,
                      const AugmentConfig& config, std::mt19937_64& rng) {
  const size_t n = dataset.data.images.size();
  Sample parts[4] = {sample};
  for (size_t k = 1; k < 4; ++k) parts[k] = read_sample(dataset, (index + k * n / 4 + k) % n);
  const cv::Scalar means[4] = {cv::mean(parts[0].image), cv::mean(parts[1].image),
                               cv::mean(parts[2].image), cv::mean(parts[3].image)};
  const Sample* samples[4] = {&parts[0], &parts[1], &parts[2], &parts[3]};
  const cv::Scalar* mean_of[4] = {&means[0], &means[1], &means[2], &means[3]};
  const int W = config.output.width, H = config.output.height;
  std::vector<float> planes(size_t(3) * W * H);
  Sample out;
  out.boxes = mosaic_into(samples, mean_of, config, rng, planes.data());
  std::vector<cv::Mat> channels;  // B, G, R from the R, G, B planes
  for (int c = 2; c >= 0; --c)
    cv::Mat(H, W, CV_32F, planes.data() + size_t(c) * W * H)
        .convertTo(channels.emplace_back(), CV_8U, 255);
  cv::merge(channels, out.image);
  return out;
}

}  // namespace

cv::Mat augmentation_preview(const LoadedDataset& dataset, const AugmentConfig& config, int rows,
                             int columns, uint64_t seed) {
  const std::vector<ImageEntry>& images = dataset.data.images;
  if (images.empty()) throw std::runtime_error("the dataset has no images to preview");
  std::vector<cv::Mat> tiles;
  std::vector<std::string> captions;
  const cv::Size cell(config.output.width, config.output.height);
  const int shown = std::min<int>(rows, int(images.size()));
  for (int row = 0; row < shown; ++row) {
    const size_t index = size_t(row) * images.size() / size_t(shown);
    const Sample sample = read_sample(dataset, index);
    cv::Mat original;
    cv::resize(sample.image, original, cell, 0, 0, cv::INTER_AREA);
    draw_boxes(original, sample.boxes, dataset.class_names);
    tiles.push_back(original);
    captions.push_back("original");
    for (int k = 1; k < columns; ++k) {
      std::mt19937_64 rng = augmentation_rng(seed, index, k);
      // With mosaics on, the last column is one: this image with three others of the list.
      const bool mosaic = config.mosaic.probability > 0 && k == columns - 1 && columns > 2;
      Sample out = mosaic ? mosaic_preview(dataset, index, sample, config, rng)
                          : augment(sample, config, rng);
      draw_boxes(out.image, out.boxes, dataset.class_names);
      tiles.push_back(out.image);
      captions.push_back(mosaic ? "mosaic" : "augmented " + std::to_string(k));
    }
  }
  return tile_images(tiles, columns, cell, captions);
}

}  // namespace xyolo::dataset
