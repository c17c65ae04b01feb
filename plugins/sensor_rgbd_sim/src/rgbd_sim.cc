#include "rgbd_sim.h"

#include <cmath>
#include <string>

#include "clothmpc/sdk/options.h"
#include "clothmpc/sdk/plugin.h"

namespace clothmpc::rgbd_sim {
namespace {

constexpr const char* kName = "sensor/rgbd_sim";
constexpr double kEps = 1e-9;  // slack of the clock comparisons [s]

nlohmann::json Json3(const Eigen::Vector3d& v) { return nlohmann::json::array({v[0], v[1], v[2]}); }

// R_WC by rows; the default's entries are integers (an axis permutation), written as such.
nlohmann::json RotationRows(const Eigen::Matrix3d& R) {
  nlohmann::json rows = nlohmann::json::array();
  for (int r = 0; r < 3; ++r) {
    nlohmann::json row = nlohmann::json::array();
    for (int c = 0; c < 3; ++c) {
      if (R(r, c) == std::floor(R(r, c))) {
        row.push_back(static_cast<int>(R(r, c)));
      } else {
        row.push_back(R(r, c));
      }
    }
    rows.push_back(row);
  }
  return rows;
}

// One occluder of /occluders.
sdk::OptionTable OccluderTable() {
  return sdk::OptionTable(kName)
      .Closed()
      .Keywords({{"required", {"t_start_s", "t_end_s", "size_m", "center_start_m", "center_end_m"}}})
      .Number("t_start_s", sdk::kNoDefault, "s", "appears at").Min(0)
      .Number("t_end_s", sdk::kNoDefault, "s", "disappears after; >= t_start_s").Min(0)
      .Numbers("size_m", sdk::kNoDefault, "m", "edge lengths along world x, y, z")
      .Items(3, 3).Above(0)
      .Numbers("center_start_m", sdk::kNoDefault, "m", "centre at t_start_s (world)").Items(3, 3)
      .Numbers("center_end_m", sdk::kNoDefault, "m", "centre at t_end_s (world)").Items(3, 3);
}

// The options of the component entry; the defaults are Options{}.
const sdk::OptionTable& Table() {
  static const Options d;
  static const sdk::OptionTable table =
      sdk::OptionTable(kName,
                       "A simulated Kinect (pinhole depth camera ray-cast with Embree) and the "
                       "cloth segmentation node: publishes the raw vision mesh (camera optical "
                       "frame, column-major over the image, NaN where no depth) as the paper's "
                       "Vision Node (Sec. IV, docs/method.md 2.5). The host's vision chain "
                       "reorders, fills, calibrates and changes the base.")
          .Closed()
          .Numbers("camera_position_m", Json3(d.camera_position_m), "m",
                   "origin of the camera optical frame in world (X_WC translation); default the "
                   "authors' T_RC")
          .Items(3, 3)
          .Custom("camera_rotation_rows", RotationRows(d.camera_rotation),
                  "R_WC by rows (columns: the camera x right, y down, z depth axes in world); a "
                  "rotation (orthonormal to 1e-6, det +1); default the authors' T_RC (looking "
                  "along world +y)")
          .Schema({{"type", "array"},
                   {"items", {{"type", "array"}, {"items", {{"type", "number"}}},
                              {"minItems", 3}, {"maxItems", 3}}},
                   {"minItems", 3},
                   {"maxItems", 3}})
          .Number("cx_px", d.camera.cx_px, "px", "principal point u (pixel centres at integers)")
          .Expect("a finite number")
          .Number("cy_px", d.camera.cy_px, "px", "principal point v")
          .Expect("a finite number")
          .Number("depth_sigma_a_m", d.depth_sigma_a_m, "m",
                  "depth noise sigma(z) = a + b z^2: the constant a")
          .Min(0)
          .Number("depth_sigma_b_per_m", d.depth_sigma_b_per_m, "1/m",
                  "depth noise sigma(z) = a + b z^2: b (Kinect v1, Khoshelham & Elberink 2012: "
                  "1.42e-3 1/m, 1.4 mm at 1 m, 3.6 cm at 5 m); Gaussian, per pixel")
          .Min(0)
          .Integer("depth_window_half_px", d.depth_window_half_px,
                   "a node's depth is the median of the valid cloth pixels in the (2h+1) x (2h+1) "
                   "window around it")
          .Min(0).Max(50).Unit("px")
          .Number("dropout_probability", d.dropout_probability, "",
                  "probability that a cloth pixel has no depth (independent per pixel and frame)")
          .Min(0).Max(1)
          .Number("frame_phase_s", d.frame_phase_s, "s", "acquisition time of camera frame 0")
          .Min(0)
          .Number("frame_rate_hz", d.frame_rate_hz, "Hz",
                  "camera frame rate: frame m is acquired at frame_phase_s + m / frame_rate_hz")
          .Above(0).Max(1000)
          .Number("fx_px", d.camera.fx_px, "px", "focal length along u (Kinect v1 depth/RGB: 525)")
          .Above(0)
          .Number("fy_px", d.camera.fy_px, "px", "focal length along v")
          .Above(0)
          .Integer("height_px", d.camera.height_px, "image height (Kinect v1: 480)")
          .Min(16).Max(8192).Unit("px")
          .Number("latency_s", d.latency_s, "s",
                  "delivery_time_s = capture_time_s + latency_s (the paper's Vision Node: about "
                  "0.1 s)")
          .Min(0).Max(60)
          .Integer("n_cols", d.n_cols,
                   "nodes along the image horizontal; 0 = n_rows (the cloth's n_cols when both "
                   "are 0); else >= 2")
          .Range(2, 200).OrZero("the cloth's size")
          .Integer("n_rows", d.n_rows,
                   "nodes of the published mesh along the image vertical; 0 = the cloth's n_rows; "
                   "else >= 2")
          .Range(2, 200).OrZero("the cloth's size")
          .Boolean("noise", d.noise, "false: the noiseless camera (no depth noise, no dropouts)")
          .List("occluders", OccluderTable(), nlohmann::json::array(),
                "boxes that block the camera (paper Sec. V-E): each an axis-aligned box in world "
                "moving linearly over its window, absent outside it")
          .Expect("an array of occluder objects",
                  "an object {t_start_s, t_end_s, size_m, center_start_m, center_end_m}")
          .Number("publish_phase_s", d.publish_phase_s, "s",
                  "time of the segmentation node's first wake-up")
          .Min(0)
          .Number("publish_rate_hz", d.publish_rate_hz, "Hz",
                  "the segmentation node takes the newest frame every 1/publish_rate_hz; <= "
                  "frame_rate_hz")
          .Above(0).Max(1000)
          .Integer("ray_packet", d.ray_packet,
                   "Embree ray query: 1 = rtcIntersect1 per pixel, 4/8/16 = rtcIntersect4/8/16 "
                   "over 2x2/4x2/4x4 pixel tiles (the same image; 16 measured fastest here: 1.5 "
                   "ms CPU per capture at n 10 vs 3.5 ms for 1, see the benchmark)")
          // The schema lists the sizes; the plug-in checks the range first, then the size.
          .Range(1, 16).Schema({{"enum", {1, 4, 8, 16}}, {"minimum", nullptr}, {"maximum", nullptr}})
          .Integer("roi_margin_px", d.roi_margin_px,
                   "rays are cast only inside the projected bounding box of the cloth grown by "
                   "this margin")
          .Min(0).Max(10000).Unit("px")
          .Integer("segmentation_erosion_px", d.segmentation_erosion_px,
                   "the segmentation misses the cloth's outline: cloth pixels within this many "
                   "pixels (along u or v) of a non-cloth pixel are not cloth, so the mesh comes "
                   "out smaller than the cloth by about that band per side (the authors' camera "
                   "saw the 0.30 m cloth 0.26-0.29 m wide; docs/simulation.md)")
          .Min(0).Max(50).Unit("px")
          .Number("segmentation_wander_correlation_s", d.segmentation_wander_correlation_s, "s",
                  "the wander's correlation time (first-order Gauss-Markov); 0 = independent per "
                  "mesh")
          .Min(0).Max(60)
          .Numbers("segmentation_wander_m", Json3(d.segmentation_wander_m), "m",
                   "the segmentation's wander: every published mesh moved as a whole by an offset "
                   "(camera frame x, y, z; sigma per axis) that drifts with "
                   "segmentation_wander_correlation_s (the authors' meshes against the measured "
                   "TCP; docs/simulation.md)")
          .Items(3, 3)
          .Enum("stamp", d.stamp_at_publish ? "publish" : "capture", {"capture", "publish"},
                "the mesh's header stamp, which the host takes as its capture time: capture = "
                "the acquisition time (the paper's vision node); publish = the delivery time, "
                "as the authors' recorded meshes are stamped (their B-SOM then sees no delay to "
                "make up; docs/simulation.md)")
          .Integer("width_px", d.camera.width_px, "image width (Kinect v1: 640)")
          .Min(16).Max(8192).Unit("px");
  return table;
}

// A 3-vector; a bad item is reported with the whole array, as the camera and occluder
// geometry is written as one value.
Eigen::Vector3d Vec3(const sdk::Entry& read, const std::string& key,
                     const Eigen::Vector3d& fallback, bool positive = false) {
  if (!read.Has(key)) return fallback;
  const nlohmann::json& v = read.Raw(key);
  const std::string allowed =
      positive ? "an array of 3 numbers > 0" : "an array of 3 finite numbers";
  if (!v.is_array() || v.size() != 3) read.Fail(key, v, allowed);
  Eigen::Vector3d out;
  for (int i = 0; i < 3; ++i) {
    if (!v[i].is_number()) read.Fail(key, v, allowed);
    out[i] = v[i].get<double>();
    if (!std::isfinite(out[i]) || (positive && !(out[i] > 0))) read.Fail(key, v, allowed);
  }
  return out;
}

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

const char* Schema() { return Table().schema_text(); }

Options ParseOptions(const nlohmann::json& entry) {
  const sdk::Entry read(Table(), entry);
  const Options d;
  Options o;
  o.camera.width_px = read.Integer("width_px");
  o.camera.height_px = read.Integer("height_px");
  o.camera.fx_px = read.Number("fx_px");
  o.camera.fy_px = read.Number("fy_px");
  o.camera.cx_px = read.Number("cx_px");
  o.camera.cy_px = read.Number("cy_px");
  o.camera_position_m = Vec3(read, "camera_position_m", d.camera_position_m);
  if (read.Has("camera_rotation_rows")) {
    const nlohmann::json* v = &read.Raw("camera_rotation_rows");
    const std::string allowed =
        "3 rows of 3 numbers forming a rotation (orthonormal to 1e-6, determinant +1)";
    if (!v->is_array() || v->size() != 3) read.Fail("camera_rotation_rows", *v, allowed);
    for (int r = 0; r < 3; ++r) {
      const nlohmann::json& row = (*v)[r];
      if (!row.is_array() || row.size() != 3) read.Fail("camera_rotation_rows", *v, allowed);
      for (int c = 0; c < 3; ++c) {
        if (!row[c].is_number()) read.Fail("camera_rotation_rows", *v, allowed);
        o.camera_rotation(r, c) = row[c].get<double>();
      }
    }
    const double orth = (o.camera_rotation * o.camera_rotation.transpose() -
                         Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
    if (!o.camera_rotation.allFinite() || !(orth < 1e-6) || o.camera_rotation.determinant() < 0) {
      read.Fail("camera_rotation_rows", *v, allowed);
    }
  }
  o.frame_rate_hz = read.Number("frame_rate_hz");
  o.frame_phase_s = read.Number("frame_phase_s");
  o.publish_rate_hz = read.Number("publish_rate_hz");
  if (o.publish_rate_hz > o.frame_rate_hz * (1 + 1e-12)) {
    read.Fail("publish_rate_hz", "a number in (0, frame_rate_hz = " +
                                     sdk::NumberText(o.frame_rate_hz) +
                                     "]: the node cannot publish more frames than the camera takes");
  }
  o.publish_phase_s = read.Number("publish_phase_s");
  o.latency_s = read.Number("latency_s");
  o.noise = read.Boolean("noise");
  o.depth_sigma_a_m = read.Number("depth_sigma_a_m");
  o.depth_sigma_b_per_m = read.Number("depth_sigma_b_per_m");
  o.dropout_probability = read.Number("dropout_probability");
  o.n_rows = read.Integer("n_rows");
  o.n_cols = read.Integer("n_cols");
  o.depth_window_half_px = read.Integer("depth_window_half_px");
  o.roi_margin_px = read.Integer("roi_margin_px");
  o.segmentation_erosion_px = read.Integer("segmentation_erosion_px");
  o.stamp_at_publish = read.String("stamp") == "publish";
  o.segmentation_wander_m = Vec3(read, "segmentation_wander_m", d.segmentation_wander_m);
  if ((o.segmentation_wander_m.array() < 0).any()) read.Fail("segmentation_wander_m", read.Raw("segmentation_wander_m"), "an array of 3 numbers >= 0");
  o.segmentation_wander_correlation_s = read.Number("segmentation_wander_correlation_s");
  o.ray_packet = read.Integer("ray_packet");
  if (o.ray_packet != 1 && o.ray_packet != 4 && o.ray_packet != 8 && o.ray_packet != 16) {
    read.Fail("ray_packet", "one of 1, 4, 8, 16");
  }
  const std::vector<sdk::Entry> occluders = read.List("occluders");
  for (size_t i = 0; i < occluders.size(); ++i) {
    const sdk::Entry& r = occluders[i];
    const std::string where = "occluders/" + std::to_string(i);
    for (const char* key : {"t_start_s", "t_end_s", "size_m", "center_start_m", "center_end_m"}) {
      if (!r.Has(key)) {
        throw sdk::Error(std::string(kName) + ": /" + where + "/" + key + " is required");
      }
    }
    Occluder oc;
    oc.t_start_s = r.Number("t_start_s");
    // The end's bound is the start: a check the table cannot state.
    const nlohmann::json& end = r.Raw("t_end_s");
    if (!end.is_number() || !std::isfinite(end.get<double>()) ||
        !(end.get<double>() >= oc.t_start_s)) {
      r.Fail("t_end_s", end, "a number >= " + sdk::NumberText(oc.t_start_s));
    }
    oc.t_end_s = end.get<double>();
    oc.size_m = Vec3(r, "size_m", Eigen::Vector3d::Zero(), true);
    oc.center_start_m = Vec3(r, "center_start_m", Eigen::Vector3d::Zero());
    oc.center_end_m = Vec3(r, "center_end_m", Eigen::Vector3d::Zero());
    o.occluders.push_back(oc);
  }
  return o;
}

RgbdSim::RgbdSim(const Options& options, uint64_t seed)
    : options_(options), X_WC_(options.X_WC()), X_CW_(X_WC_.inverse()), rng_(seed), wander_rng_(seed ^ 0x9e3779b97f4a7c15ULL) {}

RgbdSim::~RgbdSim() { Wait(); }

void RgbdSim::Wait() const {
  if (last_render_.valid()) last_render_.wait();
}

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
  Wait();  // the renderer, the image and the generator are the pending renders' too
  return Render(grid, p_W, t_s);
}

RecoveredMesh RgbdSim::Render(const mesh::Grid& grid, const Eigen::Matrix3Xd& p_W, double t_s) {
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
  ErodeClothMask(image_, options_.segmentation_erosion_px);
  RecoveryOptions ro;
  ro.n_rows = options_.n_rows > 0 ? options_.n_rows : grid.n_rows;
  ro.n_cols = options_.n_cols > 0 ? options_.n_cols : (options_.n_rows > 0 ? options_.n_rows : grid.n_cols);
  ro.window_half_px = options_.depth_window_half_px;
  RecoveredMesh mesh = RecoverGrid(image_, options_.camera, ro);
  const Eigen::Vector3d& sigma = options_.segmentation_wander_m;
  if (sigma.squaredNorm() > 0 && mesh.n_rows > 0) {
    // e_l = a e_{l-1} + sqrt(1 - a^2) sigma n_l, a = exp(-dt / tau): stationary at sigma.
    const double tau = options_.segmentation_wander_correlation_s;
    const double a = tau > 0 && std::isfinite(wander_t_s_) ? std::exp(-(t_s - wander_t_s_) / tau) : 0.0;
    std::normal_distribution<double> gauss(0.0, 1.0);
    for (int i = 0; i < 3; ++i) wander_[i] = a * wander_[i] + std::sqrt(1 - a * a) * sigma[i] * gauss(wander_rng_);
    wander_t_s_ = t_s;
    mesh.p_C.colwise() += wander_;
  }
  return mesh;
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
    PendingFrame frame;
    frame.capture_time_s = t_m;
    frame.delivery_time_s = t_m + options_.latency_s;
    // After the render before it: one at a time, in capture order.
    frame.mesh = std::async(std::launch::async,
                            [this, grid, p_m = std::move(p_m), t_m, before = last_render_]() {
                              if (before.valid()) before.wait();
                              return Render(grid, p_m, t_m);
                            })
                     .share();
    last_render_ = frame.mesh;
    queue_.push_back(std::move(frame));
  }
  have_previous_ = true;
  previous_t_s_ = t_s;
  previous_grid_ = grid;
  previous_p_W_ = std::move(p_W);
}

bool RgbdSim::Poll(double t_now_s, Frame& frame) {
  if (queue_.empty() || queue_.front().delivery_time_s > t_now_s + kEps) return false;
  PendingFrame& front = queue_.front();
  frame.capture_time_s = front.capture_time_s;
  frame.delivery_time_s = front.delivery_time_s;
  frame.stamp_s = options_.stamp_at_publish ? front.delivery_time_s : front.capture_time_s;
  frame.mesh = front.mesh.get();  // waits for its render; rethrows what the render threw
  queue_.pop_front();
  return true;
}

}  // namespace clothmpc::rgbd_sim
