// Ray casting of the cloth (and occluder boxes) with Embree 3.
#ifndef CLOTHMPC_RGBD_SIM_EMBREE_RENDERER_H_
#define CLOTHMPC_RGBD_SIM_EMBREE_RENDERER_H_

#include <array>
#include <memory>
#include <vector>

#include <Eigen/Core>

#include "camera.h"
#include "clothmpc/mesh/mesh.h"

namespace clothmpc::rgbd_sim {

/// The 8 corners of a box in camera frame (any order of the axis-aligned box's corners
/// (i, j, k) in {0,1}^3 at index i + 2j + 4k).
using BoxCorners = std::array<Eigen::Vector3d, 8>;

/// One Embree device and scene, built once: the cloth as 2 triangles per quad of its grid
/// (refit when the vertices move; the topology never changes) and one 12-triangle geometry per
/// occluder (enabled while it is active). Rays are cast in the camera frame from the origin.
/// Not thread-safe.
class EmbreeRenderer {
 public:
  /// packet: 1 (rtcIntersect1), 4, 8 or 16 (rtcIntersect4/8/16 over 2x2, 4x2, 4x4 tiles).
  /// @throws std::runtime_error when Embree cannot create the device.
  EmbreeRenderer(const mesh::Grid& cloth, int num_occluders, int packet);
  ~EmbreeRenderer();
  EmbreeRenderer(const EmbreeRenderer&) = delete;
  EmbreeRenderer& operator=(const EmbreeRenderer&) = delete;

  /// Renders the cloth (3 x N camera-frame nodes) and the active occluders into `image`
  /// (resized on first use). Only the pixels inside the projected bounding box of the cloth
  /// plus `margin_px` are cast: a triangle whose vertices are all in front of the camera
  /// projects inside the convex hull of their projections, so no cloth pixel lies outside
  /// that box (the margin covers float rounding); occluders matter only where they hide the
  /// cloth. When a cloth node is not in front of the camera (z <= 1 mm) the whole image is cast.
  void Render(const Eigen::Matrix3Xd& cloth_C, const std::vector<BoxCorners>& occluders_C,
              const std::vector<bool>& active, const Intrinsics& camera, int margin_px,
              DepthImage& image);

  int packet() const { return packet_; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
  int packet_;
};

}  // namespace clothmpc::rgbd_sim

#endif  // CLOTHMPC_RGBD_SIM_EMBREE_RENDERER_H_
