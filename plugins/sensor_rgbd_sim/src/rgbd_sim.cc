#include "rgbd_sim.h"

#include <cmath>
#include <cstdio>
#include <set>
#include <string>

#include "clothmpc/sdk/plugin.h"

namespace clothmpc::rgbd_sim {
namespace {

constexpr const char* kName = "sensor/rgbd_sim";
constexpr double kEps = 1e-9;  // slack of the clock comparisons [s]

// The component entry's schema. Defaults equal Options{}.
constexpr const char* kSchema = R"json({
  "type": "object",
  "description": "A simulated Kinect (pinhole depth camera ray-cast with Embree) and the cloth segmentation node: publishes the raw vision mesh (camera optical frame, column-major over the image, NaN where no depth) as the paper's Vision Node (Sec. IV, method-notes 2.5). The host's vision chain reorders, fills, calibrates and changes the base.",
  "additionalProperties": false,
  "properties": {
    "width_px": {"type": "integer", "minimum": 16, "maximum": 8192, "default": 640, "unit": "px", "description": "image width (Kinect v1: 640)"},
    "height_px": {"type": "integer", "minimum": 16, "maximum": 8192, "default": 480, "unit": "px", "description": "image height (Kinect v1: 480)"},
    "fx_px": {"type": "number", "exclusiveMinimum": 0, "default": 525.0, "unit": "px", "description": "focal length along u (Kinect v1 depth/RGB: 525)"},
    "fy_px": {"type": "number", "exclusiveMinimum": 0, "default": 525.0, "unit": "px", "description": "focal length along v"},
    "cx_px": {"type": "number", "default": 319.5, "unit": "px", "description": "principal point u (pixel centres at integers)"},
    "cy_px": {"type": "number", "default": 239.5, "unit": "px", "description": "principal point v"},
    "camera_position_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "default": [0.1, -1.4, 0.2], "unit": "m", "description": "origin of the camera optical frame in world (X_WC translation); default the authors' T_RC"},
    "camera_rotation_rows": {"type": "array", "items": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3}, "minItems": 3, "maxItems": 3, "default": [[1, 0, 0], [0, 0, 1], [0, -1, 0]], "description": "R_WC by rows (columns: the camera x right, y down, z depth axes in world); a rotation (orthonormal to 1e-6, det +1); default the authors' T_RC (looking along world +y)"},
    "frame_rate_hz": {"type": "number", "exclusiveMinimum": 0, "maximum": 1000, "default": 30.0, "unit": "Hz", "description": "camera frame rate: frame m is acquired at frame_phase_s + m / frame_rate_hz"},
    "frame_phase_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "s", "description": "acquisition time of camera frame 0"},
    "publish_rate_hz": {"type": "number", "exclusiveMinimum": 0, "maximum": 1000, "default": 10.0, "unit": "Hz", "description": "the segmentation node takes the newest frame every 1/publish_rate_hz; <= frame_rate_hz"},
    "publish_phase_s": {"type": "number", "minimum": 0, "default": 0.0, "unit": "s", "description": "time of the segmentation node's first wake-up"},
    "latency_s": {"type": "number", "minimum": 0, "maximum": 60, "default": 0.1, "unit": "s", "description": "delivery_time_s = capture_time_s + latency_s (the paper's Vision Node: about 0.1 s)"},
    "noise": {"type": "boolean", "default": true, "description": "false: the noiseless camera (no depth noise, no dropouts)"},
    "depth_sigma_a_m": {"type": "number", "minimum": 0, "default": 0.0, "unit": "m", "description": "depth noise sigma(z) = a + b z^2: the constant a"},
    "depth_sigma_b_per_m": {"type": "number", "minimum": 0, "default": 0.00142, "unit": "1/m", "description": "depth noise sigma(z) = a + b z^2: b (Kinect v1, Khoshelham & Elberink 2012: 1.42e-3 1/m, 1.4 mm at 1 m, 3.6 cm at 5 m); Gaussian, per pixel"},
    "dropout_probability": {"type": "number", "minimum": 0, "maximum": 1, "default": 0.0, "description": "probability that a cloth pixel has no depth (independent per pixel and frame)"},
    "n_rows": {"type": "integer", "minimum": 0, "maximum": 200, "default": 0, "description": "nodes of the published mesh along the image vertical; 0 = the cloth's n_rows; else >= 2"},
    "n_cols": {"type": "integer", "minimum": 0, "maximum": 200, "default": 0, "description": "nodes along the image horizontal; 0 = n_rows (the cloth's n_cols when both are 0); else >= 2"},
    "depth_window_half_px": {"type": "integer", "minimum": 0, "maximum": 50, "default": 2, "unit": "px", "description": "a node's depth is the median of the valid cloth pixels in the (2h+1) x (2h+1) window around it"},
    "roi_margin_px": {"type": "integer", "minimum": 0, "maximum": 10000, "default": 4, "unit": "px", "description": "rays are cast only inside the projected bounding box of the cloth grown by this margin"},
    "ray_packet": {"type": "integer", "enum": [1, 4, 8, 16], "default": 16, "description": "Embree ray query: 1 = rtcIntersect1 per pixel, 4/8/16 = rtcIntersect4/8/16 over 2x2/4x2/4x4 pixel tiles (the same image; 16 measured fastest here: 1.5 ms CPU per capture at n 10 vs 3.5 ms for 1, see the benchmark)"},
    "occluders": {"type": "array", "default": [], "description": "boxes that block the camera (paper Sec. V-E): each an axis-aligned box in world moving linearly over its window, absent outside it",
      "items": {"type": "object", "additionalProperties": false,
        "required": ["t_start_s", "t_end_s", "size_m", "center_start_m", "center_end_m"],
        "properties": {
          "t_start_s": {"type": "number", "minimum": 0, "unit": "s", "description": "appears at"},
          "t_end_s": {"type": "number", "minimum": 0, "unit": "s", "description": "disappears after; >= t_start_s"},
          "size_m": {"type": "array", "items": {"type": "number", "exclusiveMinimum": 0}, "minItems": 3, "maxItems": 3, "unit": "m", "description": "edge lengths along world x, y, z"},
          "center_start_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "unit": "m", "description": "centre at t_start_s (world)"},
          "center_end_m": {"type": "array", "items": {"type": "number"}, "minItems": 3, "maxItems": 3, "unit": "m", "description": "centre at t_end_s (world)"}}}}
  }
})json";

std::string Num(double v) {
  char b[64];
  std::snprintf(b, sizeof(b), "%.12g", v);
  return b;
}

[[noreturn]] void Fail(const std::string& key, const nlohmann::json& value,
                       const std::string& allowed) {
  throw sdk::Error(std::string(kName) + ": /" + key + " = " + value.dump() + "; expected " +
                   allowed);
}

struct Reader {
  const nlohmann::json& entry;
  std::string prefix;  // JSON pointer of `entry` relative to the component entry

  const nlohmann::json* Find(const std::string& key) const {
    const auto it = entry.find(key);
    return it == entry.end() ? nullptr : &*it;
  }
  std::string Key(const std::string& key) const { return prefix + key; }

  void OnlyKnown(const std::set<std::string>& known) const {
    for (auto it = entry.begin(); it != entry.end(); ++it) {
      if (known.count(it.key())) continue;
      std::string list;
      for (const std::string& k : known) {
        if (k != "plugin") list += (list.empty() ? "" : ", ") + k;
      }
      throw sdk::Error(std::string(kName) + ": /" + Key(it.key()) +
                       " is not a known key; known: " + list);
    }
  }
  int Integer(const std::string& key, int fallback, int lo, int hi) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    const std::string allowed = "an integer in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
    if (!v->is_number_integer()) Fail(Key(key), *v, allowed);
    const long long i = v->get<long long>();
    if (i < lo || i > hi) Fail(Key(key), *v, allowed);
    return static_cast<int>(i);
  }
  double Number(const std::string& key, double fallback, double lo, bool exclusive,
                double hi = HUGE_VAL) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    std::string allowed = "a finite number";
    if (std::isfinite(lo) && std::isfinite(hi)) {
      allowed = std::string("a number in ") + (exclusive ? "(" : "[") + Num(lo) + ", " + Num(hi) + "]";
    } else if (std::isfinite(lo)) {
      allowed = std::string("a number ") + (exclusive ? "> " : ">= ") + Num(lo);
    }
    if (!v->is_number()) Fail(Key(key), *v, allowed);
    const double x = v->get<double>();
    if (!std::isfinite(x) || (exclusive ? !(x > lo) : !(x >= lo)) || x > hi) Fail(Key(key), *v, allowed);
    return x;
  }
  bool Boolean(const std::string& key, bool fallback) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    if (!v->is_boolean()) Fail(Key(key), *v, "true or false");
    return v->get<bool>();
  }
  Eigen::Vector3d Vec3(const std::string& key, const Eigen::Vector3d& fallback,
                       bool positive = false) const {
    const nlohmann::json* v = Find(key);
    if (v == nullptr) return fallback;
    const std::string allowed =
        positive ? "an array of 3 numbers > 0" : "an array of 3 finite numbers";
    if (!v->is_array() || v->size() != 3) Fail(Key(key), *v, allowed);
    Eigen::Vector3d out;
    for (int i = 0; i < 3; ++i) {
      if (!(*v)[i].is_number()) Fail(Key(key), *v, allowed);
      out[i] = (*v)[i].get<double>();
      if (!std::isfinite(out[i]) || (positive && !(out[i] > 0))) Fail(Key(key), *v, allowed);
    }
    return out;
  }
};

}  // namespace

Eigen::Vector3d Occluder::CenterAt(double t_s) const {
  const double span = t_end_s - t_start_s;
  const double f = span > 0 ? std::clamp((t_s - t_start_s) / span, 0.0, 1.0) : 0.0;
  return center_start_m + f * (center_end_m - center_start_m);
}

Eigen::Isometry3d Options::X_WC() const {
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = camera_rotation;
  X.translation() = camera_position_m;
  return X;
}

const char* Schema() { return kSchema; }

Options ParseOptions(const nlohmann::json& entry) {
  if (!entry.is_object()) {
    throw sdk::Error(std::string(kName) + ": the component entry is " + entry.dump() +
                     "; expected a JSON object");
  }
  const Reader read{entry, ""};
  read.OnlyKnown({"plugin", "width_px", "height_px", "fx_px", "fy_px", "cx_px", "cy_px",
                  "camera_position_m", "camera_rotation_rows", "frame_rate_hz", "frame_phase_s",
                  "publish_rate_hz", "publish_phase_s", "latency_s", "noise", "depth_sigma_a_m",
                  "depth_sigma_b_per_m", "dropout_probability", "n_rows", "n_cols",
                  "depth_window_half_px", "roi_margin_px", "ray_packet", "occluders"});
  const Options d;
  Options o;
  o.camera.width_px = read.Integer("width_px", d.camera.width_px, 16, 8192);
  o.camera.height_px = read.Integer("height_px", d.camera.height_px, 16, 8192);
  o.camera.fx_px = read.Number("fx_px", d.camera.fx_px, 0.0, true);
  o.camera.fy_px = read.Number("fy_px", d.camera.fy_px, 0.0, true);
  o.camera.cx_px = read.Number("cx_px", d.camera.cx_px, -HUGE_VAL, false);
  o.camera.cy_px = read.Number("cy_px", d.camera.cy_px, -HUGE_VAL, false);
  o.camera_position_m = read.Vec3("camera_position_m", d.camera_position_m);
  if (const nlohmann::json* v = read.Find("camera_rotation_rows")) {
    const std::string allowed =
        "3 rows of 3 numbers forming a rotation (orthonormal to 1e-6, determinant +1)";
    if (!v->is_array() || v->size() != 3) Fail("camera_rotation_rows", *v, allowed);
    for (int r = 0; r < 3; ++r) {
      const nlohmann::json& row = (*v)[r];
      if (!row.is_array() || row.size() != 3) Fail("camera_rotation_rows", *v, allowed);
      for (int c = 0; c < 3; ++c) {
        if (!row[c].is_number()) Fail("camera_rotation_rows", *v, allowed);
        o.camera_rotation(r, c) = row[c].get<double>();
      }
    }
    const double orth = (o.camera_rotation * o.camera_rotation.transpose() -
                         Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!o.camera_rotation.allFinite() || !(orth < 1e-6) || o.camera_rotation.determinant() < 0) {
      Fail("camera_rotation_rows", *v, allowed);
    }
  }
  o.frame_rate_hz = read.Number("frame_rate_hz", d.frame_rate_hz, 0.0, true, 1000.0);
  o.frame_phase_s = read.Number("frame_phase_s", d.frame_phase_s, 0.0, false);
  o.publish_rate_hz = read.Number("publish_rate_hz", d.publish_rate_hz, 0.0, true, 1000.0);
  if (o.publish_rate_hz > o.frame_rate_hz * (1 + 1e-12)) {
    Fail("publish_rate_hz", entry.at("publish_rate_hz"),
         "a number in (0, frame_rate_hz = " + Num(o.frame_rate_hz) +
             "]: the node cannot publish more frames than the camera takes");
  }
  o.publish_phase_s = read.Number("publish_phase_s", d.publish_phase_s, 0.0, false);
  o.latency_s = read.Number("latency_s", d.latency_s, 0.0, false, 60.0);
  o.noise = read.Boolean("noise", d.noise);
  o.depth_sigma_a_m = read.Number("depth_sigma_a_m", d.depth_sigma_a_m, 0.0, false);
  o.depth_sigma_b_per_m = read.Number("depth_sigma_b_per_m", d.depth_sigma_b_per_m, 0.0, false);
  o.dropout_probability =
      read.Number("dropout_probability", d.dropout_probability, 0.0, false, 1.0);
  for (const char* key : {"n_rows", "n_cols"}) {
    const int n = read.Integer(key, 0, 0, 200);
    if (n == 1) Fail(key, entry.at(key), "0 (the cloth's size) or an integer in [2, 200]");
    (std::string(key) == "n_rows" ? o.n_rows : o.n_cols) = n;
  }
  o.depth_window_half_px = read.Integer("depth_window_half_px", d.depth_window_half_px, 0, 50);
  o.roi_margin_px = read.Integer("roi_margin_px", d.roi_margin_px, 0, 10000);
  o.ray_packet = read.Integer("ray_packet", d.ray_packet, 1, 16);
  if (o.ray_packet != 1 && o.ray_packet != 4 && o.ray_packet != 8 && o.ray_packet != 16) {
    Fail("ray_packet", entry.at("ray_packet"), "one of 1, 4, 8, 16");
  }
  if (const nlohmann::json* v = read.Find("occluders")) {
    if (!v->is_array()) Fail("occluders", *v, "an array of occluder objects");
    for (size_t i = 0; i < v->size(); ++i) {
      const nlohmann::json& item = (*v)[i];
      const std::string where = "occluders/" + std::to_string(i);
      if (!item.is_object()) Fail(where, item, "an object {t_start_s, t_end_s, size_m, center_start_m, center_end_m}");
      const Reader r{item, where + "/"};
      r.OnlyKnown({"t_start_s", "t_end_s", "size_m", "center_start_m", "center_end_m"});
      for (const char* key : {"t_start_s", "t_end_s", "size_m", "center_start_m", "center_end_m"}) {
        if (!item.contains(key)) {
          throw sdk::Error(std::string(kName) + ": /" + where + "/" + key + " is required");
        }
      }
      Occluder oc;
      oc.t_start_s = r.Number("t_start_s", 0.0, 0.0, false);
      oc.t_end_s = r.Number("t_end_s", 0.0, oc.t_start_s, false);
      oc.size_m = r.Vec3("size_m", Eigen::Vector3d::Zero(), true);
      oc.center_start_m = r.Vec3("center_start_m", Eigen::Vector3d::Zero());
      oc.center_end_m = r.Vec3("center_end_m", Eigen::Vector3d::Zero());
      o.occluders.push_back(oc);
    }
  }
  return o;
}

RgbdSim::RgbdSim(const Options& options, uint64_t seed)
    : options_(options), X_WC_(options.X_WC()), X_CW_(X_WC_.inverse()), rng_(seed) {}

double RgbdSim::FrameTime(long m) const {
  return options_.frame_phase_s + static_cast<double>(m) / options_.frame_rate_hz;
}

bool RgbdSim::IsPublished(long m) const {
  const double t_m = FrameTime(m);
  // The first wake-up at or after t_m; frame m is published iff frame m+1 comes after it.
  const double l = std::ceil((t_m - kEps - options_.publish_phase_s) * options_.publish_rate_hz);
  const double t_l = options_.publish_phase_s + std::max(0.0, l) / options_.publish_rate_hz;
  return FrameTime(m + 1) > t_l + kEps;
}

RecoveredMesh RgbdSim::Capture(const mesh::Grid& grid, const Eigen::Matrix3Xd& p_W, double t_s) {
  if (!renderer_ || !(renderer_grid_ == grid)) {
    renderer_ = std::make_unique<EmbreeRenderer>(grid, static_cast<int>(options_.occluders.size()),
                                                 options_.ray_packet);
    renderer_grid_ = grid;
  }
  const Eigen::Matrix3Xd p_C = (X_CW_.linear() * p_W).colwise() + X_CW_.translation();
  std::vector<BoxCorners> boxes(options_.occluders.size());
  std::vector<bool> active(options_.occluders.size(), false);
  for (size_t i = 0; i < options_.occluders.size(); ++i) {
    const Occluder& oc = options_.occluders[i];
    active[i] = oc.ActiveAt(t_s);
    const Eigen::Vector3d c = oc.CenterAt(t_s);
    for (int k = 0; k < 8; ++k) {
      const Eigen::Vector3d corner(k & 1 ? 0.5 : -0.5, k & 2 ? 0.5 : -0.5, k & 4 ? 0.5 : -0.5);
      boxes[i][k] = X_CW_ * (c + corner.cwiseProduct(oc.size_m));
    }
  }
  renderer_->Render(p_C, boxes, active, options_.camera, options_.roi_margin_px, image_);
  // Depth noise sigma(z) = a + b z^2 and dropouts, on the cloth pixels (the only ones the
  // segmentation node reads), in row-major order over the ROI from one seeded generator.
  if (options_.noise &&
      (options_.depth_sigma_a_m > 0 || options_.depth_sigma_b_per_m > 0 ||
       options_.dropout_probability > 0)) {
    std::normal_distribution<double> gauss(0.0, 1.0);
    std::uniform_real_distribution<double> uniform(0.0, 1.0);
    for (int v = image_.v0; v < image_.v1; ++v) {
      for (int u = image_.u0; u < image_.u1; ++u) {
        const int i = image_.index(u, v);
        if (image_.label[i] != kCloth) continue;
        if (options_.dropout_probability > 0 && uniform(rng_) < options_.dropout_probability) {
          image_.depth_m[i] = std::numeric_limits<float>::quiet_NaN();
          continue;
        }
        const double z = image_.depth_m[i];
        const double sigma = options_.depth_sigma_a_m + options_.depth_sigma_b_per_m * z * z;
        image_.depth_m[i] = static_cast<float>(z + sigma * gauss(rng_));
      }
    }
  }
  RecoveryOptions ro;
  ro.n_rows = options_.n_rows > 0 ? options_.n_rows : grid.n_rows;
  ro.n_cols = options_.n_cols > 0 ? options_.n_cols : (options_.n_rows > 0 ? options_.n_rows : grid.n_cols);
  ro.window_half_px = options_.depth_window_half_px;
  return RecoverGrid(image_, options_.camera, ro);
}

void RgbdSim::Sense(const mesh::Grid& grid, const double* state, double t_s) {
  mesh::CheckGrid(grid);
  const int n = grid.num_nodes();
  Eigen::Matrix3Xd p_W(3, n);
  for (int k = 0; k < n; ++k) {
    for (int a = 0; a < 3; ++a) p_W(a, k) = state[a * n + k];
  }
  const bool bracket = have_previous_ && previous_grid_ == grid && t_s > previous_t_s_;
  if (!bracket) {
    // The camera starts now: skip the frames before this truth.
    const double m = std::ceil((t_s - kEps - options_.frame_phase_s) * options_.frame_rate_hz);
    next_frame_ = std::max(next_frame_, static_cast<long>(std::max(0.0, m)));
  }
  for (; FrameTime(next_frame_) <= t_s + kEps; ++next_frame_) {
    if (!IsPublished(next_frame_)) continue;
    const double t_m = FrameTime(next_frame_);
    Eigen::Matrix3Xd p_m = p_W;
    if (bracket && t_m < t_s - kEps) {
      const double f = (t_m - previous_t_s_) / (t_s - previous_t_s_);
      p_m = previous_p_W_ + f * (p_W - previous_p_W_);
    }
    Frame frame;
    frame.capture_time_s = t_m;
    frame.delivery_time_s = t_m + options_.latency_s;
    frame.mesh = Capture(grid, p_m, t_m);
    queue_.push_back(std::move(frame));
  }
  have_previous_ = true;
  previous_t_s_ = t_s;
  previous_grid_ = grid;
  previous_p_W_ = std::move(p_W);
}

bool RgbdSim::Poll(double t_now_s, Frame& frame) {
  if (queue_.empty() || queue_.front().delivery_time_s > t_now_s + kEps) return false;
  frame = std::move(queue_.front());
  queue_.pop_front();
  return true;
}

}  // namespace clothmpc::rgbd_sim
