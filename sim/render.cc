#include "sim/render.h"

#include <algorithm>
#include <cmath>
#include <functional>
#include <opencv2/imgproc.hpp>

namespace camsonar {
namespace {

constexpr int kShift = 4;  // sub-pixel bits for OpenCV's polygon filling
constexpr double kScale = 1 << kShift;
constexpr double kNearClipM = 0.1;

cv::Scalar Colour(const Bgr& c, double shade = 1.0) {
  return cv::Scalar(std::min(255.0, c[0] * shade), std::min(255.0, c[1] * shade),
                    std::min(255.0, c[2] * shade));
}

uint32_t Hash(int32_t a, int32_t b, uint32_t seed) {
  uint32_t h =
      seed ^ (static_cast<uint32_t>(a) * 0x8da6b343u) ^ (static_cast<uint32_t>(b) * 0xd8163841u);
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}
double Hash01(int32_t a, int32_t b, uint32_t seed) { return (Hash(a, b, seed) & 0xffff) / 65535.0; }

// Value noise in [0, 1]: Hash01 on the integer lattice, interpolated with a smoothstep. It
// keeps the last lattice cell's corner values, since a frame's neighbouring pixels mostly fall
// in one cell (the values are the same either way).
class ValueNoise {
 public:
  explicit ValueNoise(uint32_t seed) : seed_(seed) {}
  double operator()(double x, double y) {
    const double fx = std::floor(x), fy = std::floor(y);
    const int32_t ix = static_cast<int32_t>(fx), iy = static_cast<int32_t>(fy);
    if (!cached_ || ix != ix_ || iy != iy_) {
      a_ = Hash01(ix, iy, seed_), b_ = Hash01(ix + 1, iy, seed_);
      c_ = Hash01(ix, iy + 1, seed_), d_ = Hash01(ix + 1, iy + 1, seed_);
      ix_ = ix, iy_ = iy, cached_ = true;
    }
    double wx = x - fx, wy = y - fy;
    wx = wx * wx * (3 - 2 * wx);
    wy = wy * wy * (3 - 2 * wy);
    return (a_ + (b_ - a_) * wx) + ((c_ + (d_ - c_) * wx) - (a_ + (b_ - a_) * wx)) * wy;
  }

 private:
  uint32_t seed_;
  bool cached_ = false;
  int32_t ix_ = 0, iy_ = 0;
  double a_ = 0, b_ = 0, c_ = 0, d_ = 0;
};

// The factor on the light of a texture of amplitude `amp` whose noise is n in [0, 1]: mean 1,
// within 1 +- amp.
double Modulation(double n, double amp) { return 1 + amp * 2 * (n - 0.5); }

// The clothes' and walls' texture at (x, y) (lattice units): two octaves of value noise.
class Texture {
 public:
  Texture(double amp, uint32_t seed) : amp_(amp), coarse_(seed), fine_(seed + 1) {}
  double Gain(double x, double y) {
    return Modulation(0.65 * coarse_(x, y) + 0.35 * fine_(2.03 * x, 2.03 * y), amp_);
  }

 private:
  double amp_;
  ValueNoise coarse_, fine_;
};

// Where drawing goes: colour into the frame, or one value into a mask (the target's silhouette
// is 255, anything drawn in front of it clears it to 0).
struct Canvas {
  cv::Mat* image;
  bool mask;
  uchar mask_value;
  cv::Point2d offset;  // added to every pixel coordinate

  cv::Scalar Ink(const cv::Scalar& c) const { return mask ? cv::Scalar(mask_value) : c; }
  cv::Point P(const cv::Point2d& p) const {
    return cv::Point(static_cast<int>(std::lround((p.x + offset.x) * kScale)),
                     static_cast<int>(std::lround((p.y + offset.y) * kScale)));
  }
  void Poly(const std::vector<cv::Point2d>& pts, const cv::Scalar& c) const {
    std::vector<cv::Point> q;
    for (const auto& p : pts) q.push_back(P(p));
    cv::fillConvexPoly(*image, q, Ink(c), cv::LINE_8, kShift);
  }
  void Ellipse(const cv::Point2d& centre, double ax, double ay, const cv::Scalar& c) const {
    if (ax < 0.5 && ay < 0.5) return;
    cv::ellipse(*image, P(centre),
                cv::Size(static_cast<int>(ax * kScale), static_cast<int>(ay * kScale)), 0, 0, 360,
                Ink(c), cv::FILLED, cv::LINE_8, kShift);
  }
  void Line(const cv::Point2d& a, const cv::Point2d& b, const cv::Scalar& c, int width) const {
    if (mask) return;  // thin details do not change what hides the target
    cv::line(*image, P(a), P(b), c, std::max(1, width), cv::LINE_8, kShift);
  }
};

// A person standing at `feet` (pixels), `k` pixels per metre, `height` metres tall.
struct FigureView {
  cv::Point2d feet;
  double k = 0;
  double height = 1.7;
  double swing = 0;  // leg swing, metres
  Bgr skin, shirt, trousers;
  bool stripes = false;
  bool pod = false;
  double pod_height = 0.9;  // above the ground
};

void DrawFigure(const Canvas& cv_, const FigureView& f) {
  const double k = f.k, H = f.height;
  auto at = [&](double lateral, double up) {
    return cv::Point2d(f.feet.x + lateral * k, f.feet.y - up * k);
  };
  const cv::Scalar trousers = Colour(f.trousers), shirt = Colour(f.shirt), skin = Colour(f.skin);
  const cv::Scalar shoes(25, 25, 30), hair(20, 25, 35);
  const double hip = 0.5 * H, shoulder = 0.81 * H;
  for (int side : {-1, 1}) {  // legs, then shoes
    const double s = side * f.swing;
    cv_.Poly({at(side * 0.03, hip), at(side * 0.15, hip), at(side * 0.14 + s, 0.04),
              at(side * 0.03 + s, 0.04)},
             trousers);
    cv_.Poly({at(side * 0.03 + s, 0.06), at(side * 0.15 + s, 0.06), at(side * 0.16 + s, 0),
              at(side * 0.02 + s, 0)},
             shoes);
  }
  for (int side : {-1, 1}) {  // arms swing against the legs
    const double s = -side * 0.6 * f.swing;
    cv_.Poly({at(side * 0.17, shoulder), at(side * 0.25, shoulder - 0.02),
              at(side * 0.25 + s, 0.47 * H), at(side * 0.18 + s, 0.47 * H)},
             Colour(f.shirt, 0.8));
    cv_.Ellipse(at(side * 0.215 + s, 0.45 * H), 0.04 * k, 0.05 * k, skin);
  }
  cv_.Poly({at(-0.18, shoulder), at(0.18, shoulder), at(0.16, hip - 0.02), at(-0.16, hip - 0.02)},
           shirt);
  if (f.stripes) {
    for (int i = 1; i <= 3; ++i) {
      const double h = hip + (shoulder - hip) * i / 4.0;
      cv_.Poly({at(-0.17, h + 0.02), at(0.17, h + 0.02), at(0.17, h - 0.02), at(-0.17, h - 0.02)},
               Colour(f.shirt, 0.45));
    }
  }
  cv_.Poly({at(-0.04, shoulder + 0.03), at(0.04, shoulder + 0.03), at(0.04, shoulder - 0.01),
            at(-0.04, shoulder - 0.01)},
           skin);
  const double head_r = 0.065 * H;
  cv_.Ellipse(at(0, H - head_r), 0.045 * H * k, head_r * k, skin);
  cv_.Ellipse(at(0, H - 0.45 * head_r), 0.046 * H * k, 0.5 * head_r * k, hair);
  if (f.pod) {
    cv_.Poly({at(-0.05, f.pod_height + 0.04), at(0.05, f.pod_height + 0.04),
              at(0.05, f.pod_height - 0.04), at(-0.05, f.pod_height - 0.04)},
             cv::Scalar(40, 40, 40));
  }
}

// The light at world point (x, y) on the floor: shade_gain inside a shade patch, else 1.
double ShadeGainAt(const Scene& scene, double x, double y) {
  for (const auto& p : scene.shade_patches)
    if (x >= p[0] && x <= p[2] && y >= p[1] && y <= p[3]) return scene.shade_gain;
  return 1.0;
}

// Clips a polygon (camera frame) against the near plane z = kNearClipM.
std::vector<Eigen::Vector3d> ClipNear(const std::vector<Eigen::Vector3d>& in) {
  std::vector<Eigen::Vector3d> out;
  for (size_t i = 0; i < in.size(); ++i) {
    const Eigen::Vector3d& a = in[i];
    const Eigen::Vector3d& b = in[(i + 1) % in.size()];
    const bool ia = a.z() >= kNearClipM, ib = b.z() >= kNearClipM;
    if (ia) out.push_back(a);
    if (ia != ib) out.push_back(a + (b - a) * ((kNearClipM - a.z()) / (b.z() - a.z())));
  }
  return out;
}

}  // namespace

struct Renderer::Drawable {
  double depth = 0;
  std::function<void(const Canvas&)> draw;
  bool target = false;
};

Renderer::Renderer(const Scene& scene, const World& world, const CameraModel& camera, uint64_t seed)
    : scene_(scene), world_(world), camera_(camera), rng_(seed, 20) {
  Rng build(seed, 21);
  BuildPanorama(build);
  BuildRayTables();
  cv::RNG noise_rng(static_cast<uint64_t>(seed) * 7919u + 17u);
  for (int i = 0; i < 8; ++i) {
    cv::Mat n(camera_.height, camera_.width, CV_32FC3);
    noise_rng.fill(n, cv::RNG::NORMAL, 0.0, scene_.noise_sigma);
    cv::Mat pos, neg;
    n.convertTo(pos, CV_8UC3);
    cv::Mat negated = -n;
    negated.convertTo(neg, CV_8UC3);
    noise_pos_.push_back(pos);
    noise_neg_.push_back(neg);
  }
  if (scene_.shake_pitch_deg > 0 || scene_.shake_roll_deg > 0) {
    Rng shake(seed, 22);
    constexpr int kWaves = 4;  // variance kWaves a^2 / 2 = sd^2
    for (auto [sd_deg, waves] : {std::pair{scene_.shake_pitch_deg, &shake_pitch_},
                                 std::pair{scene_.shake_roll_deg, &shake_roll_}}) {
      const double a = sd_deg * M_PI / 180.0 * std::sqrt(2.0 / kWaves);
      for (int k = 0; k < kWaves; ++k)
        waves->push_back({a, shake.Uniform(0.3, scene_.shake_hz), shake.Uniform(0, 2 * M_PI)});
    }
  }
  if (scene_.sensor_model) {
    cv::RNG unit_rng(static_cast<uint64_t>(seed) * 104729u + 29u);
    for (int i = 0; i < 8; ++i) {
      cv::Mat n(camera_.height, camera_.width, CV_32FC3);
      unit_rng.fill(n, cv::RNG::NORMAL, 0.0, 1.0);
      unit_noise_.push_back(n);
    }
    exposure_ = std::clamp(1.0 / scene_.base_light, 1.0, scene_.max_gain);  // settled at start
  }
  if (scene_.light_events_per_min > 0) {
    for (double t = 2.0 + build.Exponential(scene_.light_events_per_min / 60.0);
         t < world.duration(); t += build.Exponential(scene_.light_events_per_min / 60.0)) {
      const double d = build.Uniform(2.0, 6.0);
      const double g = build.Bernoulli(0.6) ? build.Uniform(0.5, 0.75) : build.Uniform(1.2, 1.4);
      light_events_.push_back({t, d, g});
      t += d;
    }
  }
}

void Renderer::BuildPanorama(Rng& rng) {
  const int cols = 3600, rows = 400;
  panorama_top_m_ = scene_.outdoor ? 24.0 : 3.2;
  const double m_per_row = panorama_top_m_ / rows;
  panorama_ = cv::Mat(rows, cols, CV_8UC3);
  // Row 0 is the top of the far layer, the last row the ground.
  auto row_of = [&](double h) {
    return std::clamp(static_cast<int>(rows - 1 - h / m_per_row), 0, rows - 1);
  };
  auto rect = [&](int c0, int c1, double h0, double h1, const cv::Scalar& c) {
    for (int w = 0; w < 2; ++w) {  // wrap around 360 degrees
      const int a = c0 - w * cols, b = c1 - w * cols;
      const int lo = std::max(0, a), hi = std::min(cols - 1, b);
      if (lo <= hi)
        cv::rectangle(panorama_, cv::Point(lo, row_of(h1)), cv::Point(hi, row_of(h0)), c,
                      cv::FILLED);
    }
  };
  if (!scene_.outdoor) {
    panorama_.setTo(cv::Scalar(170, 185, 195));      // wall paint
    rect(0, cols, 0, 0.12, cv::Scalar(60, 70, 80));  // skirting
    for (int c = 0; c < cols;) {
      const int w = rng.Integer(40, 160);
      const double pick = rng.Uniform();
      cv::Scalar col(rng.Uniform(40, 230), rng.Uniform(40, 230), rng.Uniform(40, 230));
      if (pick < 0.2) {
        rect(c, c + w / 2, 0, 2.1, cv::Scalar(50, 80, 110));  // door
      } else if (pick < 0.4) {
        rect(c, c + w, 0.9, 2.3, cv::Scalar(235, 220, 200));  // window
        rect(c + w / 2 - 2, c + w / 2 + 2, 0.9, 2.3, cv::Scalar(90, 90, 90));
      } else if (pick < 0.6) {
        rect(c, c + w / 3, 1.2, 1.9, col);  // poster
      } else if (pick < 0.85) {
        for (double h = 0.1; h < 1.9; h += 0.4) {  // bookshelf
          for (int b = c; b < c + w; b += rng.Integer(3, 8)) {
            rect(b, b + 3, h, h + rng.Uniform(0.2, 0.35),
                 cv::Scalar(rng.Uniform(20, 240), rng.Uniform(20, 240), rng.Uniform(20, 240)));
          }
        }
      }
      c += w + rng.Integer(10, 80);
    }
    rect(0, cols, 2.9, panorama_top_m_, cv::Scalar(215, 220, 222));  // ceiling edge
  } else {
    for (int r = 0; r < rows; ++r) {  // sky gradient
      const double f = static_cast<double>(r) / rows;
      cv::line(panorama_, cv::Point(0, r), cv::Point(cols - 1, r),
               cv::Scalar(235 - 40 * (1 - f), 200 - 50 * (1 - f), 170 - 60 * (1 - f)));
    }
    for (int c = 0; c < cols;) {
      const int w = rng.Integer(60, 260);
      const double h = rng.Uniform(6, 22);
      const cv::Scalar wall(rng.Uniform(70, 200), rng.Uniform(70, 200), rng.Uniform(70, 200));
      rect(c, c + w, 0, h, wall);
      for (double wh = 1.5; wh < h - 1; wh += 3) {
        for (int wc = c + 6; wc < c + w - 10; wc += 18) {
          rect(wc, wc + 9, wh, wh + 1.4, cv::Scalar(110, 90, 70));
        }
      }
      if (rng.Bernoulli(0.4)) {  // a tree in front
        const int tc = c + rng.Integer(0, w);
        rect(tc - 4, tc + 4, 0, 3, cv::Scalar(40, 60, 90));
        cv::ellipse(panorama_, cv::Point(tc % cols, row_of(4.5)), cv::Size(30, 60), 0, 0, 360,
                    cv::Scalar(40, 110 + rng.Uniform(-20, 20), 50), cv::FILLED);
      }
      c += w + rng.Integer(0, 40);
    }
  }
  if (scene_.texture_background > 0) {  // the far layer's surfaces, as grained as the floor
    const double m_per_col = 2 * M_PI * scene_.far_distance_m / cols;
    Texture texture(scene_.texture_background, 29);
    for (int r = 0; r < rows; ++r) {
      cv::Vec3b* px = panorama_.ptr<cv::Vec3b>(r);
      for (int c = 0; c < cols; ++c) {
        const double g = texture.Gain(c * m_per_col / scene_.texture_scale_m,
                                      r * m_per_row / scene_.texture_scale_m);
        for (int ch = 0; ch < 3; ++ch) px[c][ch] = cv::saturate_cast<uchar>(px[c][ch] * g);
      }
    }
  }
}

void Renderer::BuildRayTables() {
  const int W = camera_.width, H = camera_.height;
  floor_x_.create(H, W, CV_32F);
  floor_y_.create(H, W, CV_32F);
  floor_dist_.create(H, W, CV_32F);
  far_bearing_.create(H, W, CV_32F);
  far_row_.create(H, W, CV_32F);
  fog_keep_.create(H, W, CV_64F);
  fog_add_.create(H, W, CV_64F);
  const Eigen::Matrix3d Rrc = camera_.R_cam_robot.transpose();
  const Eigen::Vector3d c = camera_.CentreInRobot();
  const double ground = GroundZ(scene_);
  const double rows = panorama_.rows;
  for (int v = 0; v < H; ++v) {
    for (int u = 0; u < W; ++u) {
      const Eigen::Vector3d d =
          Rrc * Eigen::Vector3d((u - camera_.cx) / camera_.fx, (v - camera_.cy) / camera_.fy, 1);
      const double horiz = std::hypot(d.x(), d.y());
      float fd = 1e9f;
      if (d.z() < -1e-9) {
        const double lambda = (ground - c.z()) / d.z();
        fd = static_cast<float>(lambda * horiz);
        floor_x_.at<float>(v, u) = static_cast<float>(c.x() + lambda * d.x());
        floor_y_.at<float>(v, u) = static_cast<float>(c.y() + lambda * d.y());
      }
      floor_dist_.at<float>(v, u) = fd;
      // The haze towards the far layer: each floor pixel keeps fog_keep of its light and gains
      // fog_add of grey.
      const double fog = std::min(1.0, fd / (scene_.far_distance_m * 1.2));
      fog_keep_.at<double>(v, u) = 1 - 0.4 * fog;
      fog_add_.at<double>(v, u) = 60 * fog;
      far_bearing_.at<float>(v, u) = static_cast<float>(std::atan2(d.y(), d.x()));
      const double h = c.z() - ground + scene_.far_distance_m * d.z() / horiz;
      far_row_.at<float>(v, u) = static_cast<float>(rows - 1 - h / panorama_top_m_ * rows);
    }
  }
}

void Renderer::DrawBackground(const Pose2& robot, cv::Mat* bgr) const {
  const int W = camera_.width, H = camera_.height;
  const double cy = std::cos(robot.yaw), sy = std::sin(robot.yaw);
  const double far = scene_.far_distance_m;
  const int pcols = panorama_.cols, prows = panorama_.rows;
  const double col_per_rad = pcols / (2 * M_PI);
  const bool outdoor = scene_.outdoor;
  const cv::Vec3b top = outdoor ? cv::Vec3b(235, 200, 170) : cv::Vec3b(215, 220, 222);
  ValueNoise grain(23);
  // The last floor tile's (or asphalt cell's) hash: neighbouring pixels mostly share one.
  const uint32_t tile_seed = outdoor ? 11 : 7;
  int tile_x = 0, tile_y = 0;
  double tile_hash = Hash01(0, 0, tile_seed);
  for (int v = 0; v < H; ++v) {
    const float* fx = floor_x_.ptr<float>(v);
    const float* fy = floor_y_.ptr<float>(v);
    const float* fd = floor_dist_.ptr<float>(v);
    const float* fb = far_bearing_.ptr<float>(v);
    const float* fr = far_row_.ptr<float>(v);
    const double* keep = fog_keep_.ptr<double>(v);
    const double* add = fog_add_.ptr<double>(v);
    cv::Vec3b* out = bgr->ptr<cv::Vec3b>(v);
    for (int u = 0; u < W; ++u) {
      if (fd[u] < far) {
        const double X = robot.x + cy * fx[u] - sy * fy[u];
        const double Y = robot.y + sy * fx[u] + cy * fy[u];
        double b, g, r;
        if (!outdoor) {  // floor tiles with grout
          const double tx = X / 0.6, ty = Y / 0.6;
          const int ix = static_cast<int>(std::floor(tx)), iy = static_cast<int>(std::floor(ty));
          const bool grout = tx - ix < 0.04 || ty - iy < 0.04;
          if (ix != tile_x || iy != tile_y)
            tile_hash = Hash01(ix, iy, tile_seed), tile_x = ix, tile_y = iy;
          const double shade = grout ? 0.55 : 0.85 + 0.25 * tile_hash;
          b = 150 * shade, g = 160 * shade, r = 175 * shade;
        } else {  // asphalt with a kerb and lane marks
          const int ix = static_cast<int>(std::floor(X / 0.15)),
                    iy = static_cast<int>(std::floor(Y / 0.15));
          if (ix != tile_x || iy != tile_y)
            tile_hash = Hash01(ix, iy, tile_seed), tile_x = ix, tile_y = iy;
          const double n = 0.8 + 0.35 * tile_hash;
          b = 95 * n, g = 95 * n, r = 98 * n;
          const double lane = std::fmod(std::abs(Y + 100.0), 3.5);
          if (lane < 0.12 && std::fmod(X + 1000.0, 4.0) < 2.0) b = g = r = 210;
        }
        if (!scene_.shade_patches.empty()) {
          const double shade = ShadeGainAt(scene_, X, Y);
          b *= shade, g *= shade, r *= shade;
        }
        if (scene_.texture_background > 0) {  // wear, stains and grain, fixed to the floor
          const double n = Modulation(grain(X / scene_.texture_scale_m, Y / scene_.texture_scale_m),
                                      scene_.texture_background);
          b = std::min(255.0, b * n), g = std::min(255.0, g * n), r = std::min(255.0, r * n);
        }
        out[u] = cv::Vec3b(static_cast<uchar>(b * keep[u] + add[u]),
                           static_cast<uchar>(g * keep[u] + add[u]),
                           static_cast<uchar>(r * keep[u] + add[u]));
      } else {
        const int row = static_cast<int>(fr[u]);
        if (row < 0) {
          out[u] = top;
        } else {
          int col = static_cast<int>((fb[u] + robot.yaw) * col_per_rad);
          if (col < 0 || col >= pcols) {  // the division only where needed: it is slow
            col %= pcols;
            if (col < 0) col += pcols;
          }
          out[u] = panorama_.at<cv::Vec3b>(std::min(row, prows - 1), col);
        }
      }
    }
  }
}

// Each person's shadow on the floor, under everything standing on it: an ellipse from the
// feet towards the sun (0.25 m across, its length plus 0.25 m along), soft-edged, darkening
// the floor by shadow_darkness. Drawn together, so overlapping shadows do not darken twice.
void Renderer::DrawShadows(const Pose2& robot, const std::vector<Eigen::Vector2d>& feet,
                           cv::Mat* bgr) const {
  const double ground = GroundZ(scene_), L = scene_.shadow_length_m;
  const double sun = scene_.sun_bearing_deg * M_PI / 180;
  const Eigen::Vector2d along(std::cos(sun), std::sin(sun)), across(-along.y(), along.x());
  cv::Mat mask = cv::Mat::zeros(bgr->size(), CV_8U);
  cv::Rect drawn;
  for (const Eigen::Vector2d& f : feet) {
    const Eigen::Vector2d centre = f + 0.5 * L * along;
    std::vector<cv::Point> pts;
    bool behind = false;
    for (int i = 0; i < 24 && !behind; ++i) {
      const double a = 2 * M_PI * i / 24;
      const Eigen::Vector2d w =
          centre + (0.5 * L + 0.25) * std::cos(a) * along + 0.25 * std::sin(a) * across;
      const Eigen::Vector3d pc =
          RobotToCamera(camera_, WorldToRobot(robot, Eigen::Vector3d(w.x(), w.y(), ground)));
      if (pc.z() < kNearClipM) behind = true;
      pts.emplace_back(static_cast<int>(std::lround(camera_.fx * pc.x() / pc.z() + camera_.cx)),
                       static_cast<int>(std::lround(camera_.fy * pc.y() / pc.z() + camera_.cy)));
    }
    if (behind) continue;
    const cv::Rect r = cv::boundingRect(pts) & cv::Rect(0, 0, bgr->cols, bgr->rows);
    if (r.area() <= 0) continue;
    cv::fillPoly(mask, std::vector<std::vector<cv::Point>>{pts}, cv::Scalar(255), cv::LINE_8);
    drawn = drawn.area() > 0 ? (drawn | r) : r;
  }
  if (drawn.area() <= 0) return;
  const int pad = 6;
  const cv::Rect roi =
      cv::Rect(drawn.x - pad, drawn.y - pad, drawn.width + 2 * pad, drawn.height + 2 * pad) &
      cv::Rect(0, 0, bgr->cols, bgr->rows);
  cv::Mat soft;
  cv::blur(mask(roi), soft, cv::Size(5, 5));
  cv::Mat part = (*bgr)(roi);
  for (int v = 0; v < roi.height; ++v) {
    cv::Vec3b* px = part.ptr<cv::Vec3b>(v);
    const uchar* m = soft.ptr<uchar>(v);
    for (int u = 0; u < roi.width; ++u) {
      if (!m[u]) continue;
      const double k = 1 - scene_.shadow_darkness * m[u] / 255.0;
      for (int ch = 0; ch < 3; ++ch) px[u][ch] = static_cast<uchar>(px[u][ch] * k);
    }
  }
}

double Renderer::LightGain(double t) const {
  double g = 1.0 + scene_.light_variation * std::sin(2 * M_PI * t / scene_.light_period_s);
  for (const LightEvent& e : light_events_) {
    if (t < e.t0 || t > e.t0 + e.duration) continue;
    const double ramp = std::min({1.0, (t - e.t0) / 0.3, (e.t0 + e.duration - t) / 0.3});
    g *= 1.0 + (e.gain - 1.0) * ramp;
  }
  return std::max(0.2, g);
}

void Renderer::Render(double t, cv::Mat* bgr, PixelBox* box, double* visible) {
  const bool draw = bgr != nullptr;  // else the truth only (see render.h)
  if (draw) bgr->create(camera_.height, camera_.width, CV_8UC3);
  const Pose2 robot = world_.Robot(t);
  if (draw) DrawBackground(robot, bgr);

  const double ground = GroundZ(scene_);
  auto to_cam = [&](const Eigen::Vector3d& w) {
    return RobotToCamera(camera_, WorldToRobot(robot, w));
  };
  auto pix = [&](const Eigen::Vector3d& pc) {
    return cv::Point2d(camera_.fx * pc.x() / pc.z() + camera_.cx,
                       camera_.fy * pc.y() / pc.z() + camera_.cy);
  };

  std::vector<Drawable> items;
  // Panels: true perspective quads with a few lines of detail.
  for (const Panel& p : world_.panels()) {
    Eigen::Vector2d pa, pb;
    if (!world_.PanelAt(p, t, &pa, &pb)) continue;
    const double z0 = ground + p.bottom, z1 = z0 + p.height;
    std::vector<Eigen::Vector3d> quad = {to_cam({pa.x(), pa.y(), z0}), to_cam({pb.x(), pb.y(), z0}),
                                         to_cam({pb.x(), pb.y(), z1}),
                                         to_cam({pa.x(), pa.y(), z1})};
    const Eigen::Vector3d mid = 0.25 * (quad[0] + quad[1] + quad[2] + quad[3]);
    quad = ClipNear(quad);
    if (quad.size() < 3) continue;
    std::vector<cv::Point2d> pts;
    for (const auto& q : quad) pts.push_back(pix(q));
    Drawable d;
    d.depth = mid.norm();
    const Panel* panel = &p;
    auto on_panel = [=](double s, double h) {  // s along a->b in [0,1], h in metres above bottom
      const Eigen::Vector2d g = pa + s * (pb - pa);
      return to_cam({g.x(), g.y(), z0 + h});
    };
    d.draw = [=](const Canvas& c) {
      if (panel->kind == PanelKind::kTree || panel->kind == PanelKind::kPlant) {
        // Trunk and canopy instead of a flat board.
        const Eigen::Vector3d base = on_panel(0.5, 0), crown = on_panel(0.5, 0.65 * panel->height);
        if (base.z() < kNearClipM || crown.z() < kNearClipM) return;
        const double k = camera_.fx / crown.z();
        const double width = (pb - pa).norm();
        const cv::Point2d b = pix(base), cr = pix(crown);
        c.Poly({{b.x - 0.06 * k, b.y},
                {b.x + 0.06 * k, b.y},
                {cr.x + 0.06 * k, cr.y},
                {cr.x - 0.06 * k, cr.y}},
               cv::Scalar(40, 60, 90));
        c.Ellipse(cr, 0.5 * width * k, 0.4 * panel->height * k, Colour(panel->colour));
        return;
      }
      c.Poly(pts, Colour(panel->colour));
      auto seg = [&](double s0, double h0, double s1, double h1, double shade) {
        const Eigen::Vector3d a = on_panel(s0, h0), b = on_panel(s1, h1);
        if (a.z() > kNearClipM && b.z() > kNearClipM)
          c.Line(pix(a), pix(b), Colour(panel->colour, shade), 2);
      };
      switch (panel->kind) {
        case PanelKind::kPillar:
          for (double s : {0.15, 0.5, 0.85}) seg(s, 0, s, panel->height, 0.8);
          break;
        case PanelKind::kCabinet:
        case PanelKind::kCounter:
          for (double h = 0.3; h < panel->height; h += 0.35) seg(0, h, 1, h, 0.6);
          seg(0.5, 0, 0.5, panel->height, 0.6);
          break;
        case PanelKind::kWall:
          for (double h = 0.25; h < panel->height; h += 0.25) seg(0, h, 1, h, 0.7);
          break;
        case PanelKind::kCar:
          seg(0.2, 0.95 * panel->height, 0.8, 0.95 * panel->height, 0.3);
          seg(0.25, 0.75 * panel->height, 0.75, 0.75 * panel->height, 0.3);
          seg(0.15, 0.1, 0.3, 0.1, 0.1);
          seg(0.7, 0.1, 0.85, 0.1, 0.1);
          break;
        default:
          break;
      }
    };
    items.push_back(std::move(d));
  }

  // People: camera-facing figures, sized by perspective.
  std::vector<Eigen::Vector2d> shadow_feet;  // where each drawn person stands (world)
  auto add_person = [&](const Eigen::Vector2d& feet_w, double height, double heading, double phase,
                        const Bgr& skin, const Bgr& shirt, const Bgr& trousers, bool stripes,
                        bool target, double pod_height,
                        uint32_t texture_seed) -> std::optional<FigureView> {
    const Eigen::Vector3d feet = to_cam({feet_w.x(), feet_w.y(), ground});
    const Eigen::Vector3d head = to_cam({feet_w.x(), feet_w.y(), ground + height});
    if (scene_.shadow_darkness > 0) shadow_feet.push_back(feet_w);
    if (feet.z() < 0.3 || head.z() < 0.3) return std::nullopt;
    FigureView f;
    f.feet = pix(feet);
    // Pixels per metre from the projected height (keeps the figure consistent with pitch).
    f.k = (pix(feet).y - pix(head).y) / height;
    f.height = height;
    const double view = std::atan2(-(feet_w.y() - robot.y), -(feet_w.x() - robot.x));
    f.swing = 0.13 * std::sin(phase) * std::abs(std::sin(heading - view));
    f.skin = skin;
    f.shirt = shirt;
    f.trousers = trousers;
    f.stripes = stripes;
    f.pod = target;
    f.pod_height = pod_height;
    Drawable d;
    d.depth = feet.norm();
    d.target = target;
    const double gain = ShadeGainAt(scene_, feet_w.x(), feet_w.y());
    const double amp = scene_.texture_clothing, cell = scene_.texture_scale_m;
    d.draw = [f, gain, amp, cell, texture_seed](const Canvas& c) {
      DrawFigure(c, f);
      if (c.mask || (gain >= 1 && amp <= 0)) return;
      // In the shade, or textured: the silhouette just drawn, at the shade's light and with
      // the clothing's texture, fixed to the body (metres from the feet) so it moves with it.
      const cv::Rect roi =
          cv::Rect(static_cast<int>(f.feet.x - 0.5 * f.k) - 1,
                   static_cast<int>(f.feet.y - f.height * f.k) - 1, static_cast<int>(f.k) + 3,
                   static_cast<int>(f.height * f.k) + 3) &
          cv::Rect(0, 0, c.image->cols, c.image->rows);
      if (roi.area() <= 0) return;
      cv::Mat silhouette = cv::Mat::zeros(roi.size(), CV_8U);
      DrawFigure(Canvas{&silhouette, true, 255, cv::Point2d(-roi.x, -roi.y)}, f);
      if (amp <= 0) {
        cv::Mat part = (*c.image)(roi), dark;
        part.convertTo(dark, -1, gain);
        dark.copyTo(part, silhouette);
        return;
      }
      Texture texture(amp, texture_seed);
      for (int y = 0; y < roi.height; ++y) {
        const uchar* m = silhouette.ptr<uchar>(y);
        cv::Vec3b* px = c.image->ptr<cv::Vec3b>(roi.y + y) + roi.x;
        const double up = (f.feet.y - (roi.y + y + 0.5)) / f.k;
        for (int x = 0; x < roi.width; ++x) {
          if (!m[x]) continue;
          const double lateral = (roi.x + x + 0.5 - f.feet.x) / f.k;
          const double g = gain * texture.Gain(lateral / cell, up / cell);
          for (int ch = 0; ch < 3; ++ch) px[x][ch] = cv::saturate_cast<uchar>(px[x][ch] * g);
        }
      }
    };
    items.push_back(std::move(d));
    return f;
  };
  const bool striped = (static_cast<int>(scene_.shirt[0] + scene_.shirt[2]) % 2) == 0;
  uint32_t figure_index = 0;
  for (const Figure& fg : world_.figures()) {
    ++figure_index;
    if (t < fg.t_begin || t > fg.t_end) continue;
    const Eigen::Vector2d p = world_.FigurePosition(fg, t);
    add_person(p, fg.height, std::atan2(fg.velocity.y(), fg.velocity.x()),
               2 * M_PI * fg.velocity.norm() * (t - fg.t_begin) / 1.3, fg.skin, fg.shirt,
               fg.trousers, fg.dressed_like_target && striped, false, 0, 1000 + 2 * figure_index);
  }
  const PersonState me = world_.Person(t);
  const double body_h = scene_.person_height_m * me.body_scale;
  const std::optional<FigureView> target_view =
      add_person(me.pod_world.head<2>(), body_h, me.heading, me.gait_phase, scene_.skin,
                 scene_.shirt, scene_.trousers, striped, true, me.pod_world.z() - ground, 1000);

  if (draw && !shadow_feet.empty()) DrawShadows(robot, shadow_feet, bgr);

  std::stable_sort(items.begin(), items.end(),
                   [](const Drawable& a, const Drawable& b) { return a.depth > b.depth; });
  cv::Mat label = cv::Mat::zeros(camera_.height, camera_.width, CV_8U);
  bool target_drawn = false;
  for (const Drawable& d : items) {
    if (draw) d.draw(Canvas{bgr, false, 0, {0, 0}});
    if (d.target) {
      d.draw(Canvas{&label, true, 255, {0, 0}});
      target_drawn = true;
    } else if (target_drawn) {
      d.draw(Canvas{&label, true, 0, {0, 0}});
    }
  }

  *box = PixelBox{std::nan(""), std::nan(""), std::nan(""), std::nan("")};
  *visible = 0;
  if (target_view) {
    const FigureView& f = *target_view;
    const double half = (0.25 + 0.6 * std::abs(f.swing) + 0.02) * f.k;
    box->u = f.feet.x;
    box->w = 2 * half;
    box->h = f.height * f.k;
    box->v = f.feet.y - box->h / 2;
    // The whole silhouette, drawn alone on a canvas of its own box, is the denominator.
    const int bw = static_cast<int>(std::ceil(box->w)) + 4,
              bh = static_cast<int>(std::ceil(box->h)) + 4;
    if (bw > 0 && bh > 0 && bw < 8000 && bh < 8000) {
      cv::Mat alone = cv::Mat::zeros(bh, bw, CV_8U);
      DrawFigure(Canvas{&alone, true, 255, {-(box->u - half) + 2, -(f.feet.y - box->h) + 2}}, f);
      const int total = cv::countNonZero(alone);
      if (total > 0) *visible = std::min(1.0, cv::countNonZero(label) / static_cast<double>(total));
    }
    // Motion blur of the walking target.
    const PersonState later = world_.Person(t + World::kLookAheadS);
    const Eigen::Vector3d pa = to_cam(me.pod_world), pb = to_cam(later.pod_world);
    if (draw && pa.z() > 0.3 && pb.z() > 0.3) {
      const double speed_px = std::abs(pix(pb).x - pix(pa).x) / World::kLookAheadS;
      const int len = static_cast<int>(speed_px * scene_.blur_exposure_s);
      const cv::Rect roi =
          cv::Rect(static_cast<int>(box->u - half), static_cast<int>(f.feet.y - box->h),
                   static_cast<int>(box->w) + 1, static_cast<int>(box->h) + 1) &
          cv::Rect(0, 0, camera_.width, camera_.height);
      if (len >= 2 && roi.area() > 0) {
        cv::Mat part = (*bgr)(roi);
        cv::blur(part, part, cv::Size(len, 1));
      }
    }
  }

  Shake(t, bgr, box);

  if (draw) {  // camera rotation blurs the whole frame
    const Pose2 next = world_.Robot(t + World::kLookAheadS);
    const double yaw_rate =
        std::atan2(std::sin(next.yaw - robot.yaw), std::cos(next.yaw - robot.yaw)) /
        World::kLookAheadS;
    const int len = static_cast<int>(std::abs(yaw_rate) * camera_.fx * scene_.blur_exposure_s);
    if (len >= 2) cv::blur(*bgr, *bgr, cv::Size(len, 1));
  }

  if (scene_.sensor_model) {
    ApplySensor(t, bgr);
    return;
  }
  if (draw) bgr->convertTo(*bgr, -1, LightGain(t), 0);
  if (scene_.noise_sigma > 0) {
    const int i = rng_.Integer(0, static_cast<int>(noise_pos_.size()) - 1);
    if (draw) {
      cv::add(*bgr, noise_pos_[i], *bgr);
      cv::subtract(*bgr, noise_neg_[i], *bgr);
    }
  }
}

void Renderer::ApplySensor(double t, cv::Mat* bgr) {
  const double light = scene_.base_light * LightGain(t);
  // Auto-exposure: the gain that would restore full brightness, approached with a lag.
  const double wanted = std::clamp(1.0 / light, 1.0, scene_.max_gain);
  if (exposure_t_ >= 0 && t > exposure_t_) {
    const double a = scene_.auto_exposure_lag_s > 0
                         ? 1 - std::exp(-(t - exposure_t_) / scene_.auto_exposure_lag_s)
                         : 1.0;
    exposure_ += a * (wanted - exposure_);
  }
  exposure_t_ = t;
  const int i = rng_.Integer(0, static_cast<int>(unit_noise_.size()) - 1);
  if (!bgr) return;  // the truth only: the state has stepped
  cv::Mat signal;
  bgr->convertTo(signal, CV_32FC3, light);  // what reaches the sensor, in full-light grey levels
  // Noise before the gain: read noise and shot noise, sigma^2 = read^2 + shot^2 signal / 255.
  // (One channel over all three colours: a scalar added to a 3-channel matrix would reach only
  // the first.)
  cv::Mat sigma;
  cv::max(signal.reshape(1), 0.0, sigma);
  sigma.convertTo(sigma, CV_32F, scene_.shot_noise * scene_.shot_noise / 255.0,
                  scene_.read_noise * scene_.read_noise);
  cv::sqrt(sigma, sigma);
  sigma = sigma.reshape(3);
  cv::Mat noisy = signal + sigma.mul(unit_noise_[i]);
  noisy.convertTo(*bgr, CV_8UC3, exposure_);
}

void Renderer::Shake(double t, cv::Mat* bgr, PixelBox* box) const {
  if (shake_pitch_.empty()) return;
  auto angle = [t](const std::vector<Wave>& waves) {
    double a = 0;
    for (const Wave& w : waves) a += w.amplitude * std::sin(2 * M_PI * w.hz * t + w.phase);
    return a;
  };
  // Small angles: pitching the camera down by p moves the image up by fy tan(p); rolling it by
  // r turns the image by -r about the principal point.
  const double pitch = angle(shake_pitch_), roll = angle(shake_roll_);
  cv::Mat m = cv::getRotationMatrix2D(
      cv::Point2f(static_cast<float>(camera_.cx), static_cast<float>(camera_.cy)),
      -roll * 180.0 / M_PI, 1.0);
  m.at<double>(1, 2) -= camera_.fy * std::tan(pitch);
  if (bgr) cv::warpAffine(*bgr, *bgr, m, bgr->size(), cv::INTER_LINEAR, cv::BORDER_REPLICATE);
  if (std::isfinite(box->u)) {
    const double u = box->u, v = box->v;
    box->u = m.at<double>(0, 0) * u + m.at<double>(0, 1) * v + m.at<double>(0, 2);
    box->v = m.at<double>(1, 0) * u + m.at<double>(1, 1) * v + m.at<double>(1, 2);
  }
}

}  // namespace camsonar
