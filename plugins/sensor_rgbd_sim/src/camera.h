// The pinhole camera of sensor/rgbd_sim and the images it produces.
#ifndef CLOTHMPC_RGBD_SIM_CAMERA_H_
#define CLOTHMPC_RGBD_SIM_CAMERA_H_

#include <cstdint>
#include <vector>

#include <Eigen/Core>

namespace clothmpc::rgbd_sim {

/// Pinhole intrinsics in pixels; pixel (u, v) has its centre at integer coordinates, u to the
/// right, v down (camera optical frame: x right, y down, z depth). Kinect v1 defaults.
struct Intrinsics {
  int width_px = 640;
  int height_px = 480;
  double fx_px = 525.0;
  double fy_px = 525.0;
  double cx_px = 319.5;
  double cy_px = 239.5;

  /// Camera point -> pixel (no rounding). @pre p.z() > 0.
  Eigen::Vector2d Project(const Eigen::Vector3d& p) const {
    return {cx_px + fx_px * p.x() / p.z(), cy_px + fy_px * p.y() / p.z()};
  }
  /// Pixel (u, v) at depth z [m] -> camera point.
  Eigen::Vector3d Deproject(double u, double v, double z) const {
    return {(u - cx_px) * z / fx_px, (v - cy_px) * z / fy_px, z};
  }
};

/// What each pixel's first hit is (the emulated colour segmentation).
enum Label : uint8_t { kNothing = 0, kCloth = 1, kOccluder = 2 };

/// A segmented depth image; only the region of interest [u0, u1) x [v0, v1) is meaningful
/// (everything outside it is kNothing / NaN).
struct DepthImage {
  int width = 0, height = 0;
  std::vector<float> depth_m;  ///< z of the first hit [m]; NaN: no hit or no depth (dropout)
  std::vector<uint8_t> label;  ///< Label of the first hit
  int u0 = 0, v0 = 0, u1 = 0, v1 = 0;
  long rays_cast = 0;
  int index(int u, int v) const { return v * width + u; }
};

}  // namespace clothmpc::rgbd_sim

#endif  // CLOTHMPC_RGBD_SIM_CAMERA_H_
