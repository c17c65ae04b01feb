// Grid recovery from the segmented depth image: what the segmentation node (M. Arduengo's
// cloth_segmentation, docs/method.md §2.5) publishes, emulated.
#ifndef CLOTHMPC_RGBD_SIM_GRID_RECOVERY_H_
#define CLOTHMPC_RGBD_SIM_GRID_RECOVERY_H_

#include <array>

#include <Eigen/Core>

#include "camera.h"

namespace clothmpc::rgbd_sim {

struct RecoveryOptions {
  int n_rows = 10;         ///< nodes along the image's vertical
  int n_cols = 10;         ///< nodes along the image's horizontal
  int window_half_px = 2;  ///< depth window (2h+1) x (2h+1) around each node's pixel
};

/// A recovered mesh in the vision node's raw order (abi.h CAMERA_RAW): column-major over the
/// image, node (a, b) with a = 0..n_rows-1 from the top of the image and b = 0..n_cols-1 from
/// the left at index a + b n_rows; camera optical frame; NaN where no depth was found.
struct RecoveredMesh {
  int n_rows = 0, n_cols = 0;  ///< 0 x 0 when no cloth is visible
  Eigen::Matrix3Xd p_C;        ///< 3 x (n_rows n_cols)
  std::array<Eigen::Vector2d, 4> corners_px;  ///< top-left, top-right, bottom-left, bottom-right
  int cloth_pixels = 0;
  int nan_nodes = 0;
};

/// The algorithm:
///  1. mask = pixels whose first hit is the cloth (the colour segmentation), inside the ROI;
///  2. its four corners: top-left = argmin(u+v), bottom-right = argmax(u+v), top-right =
///     argmax(u-v), bottom-left = argmin(u-v) over the mask's pixel centres, each moved half a
///     pixel outwards along u and v (from the extreme pixel's centre to its outer corner);
///  3. the boundary nodes follow the mask's outline: a left/right edge node at parameter
///     t = a/(n_rows-1) sits on the image row of the chord point between its corners, at the
///     mask's outermost pixel of that row (half a pixel outwards); top/bottom likewise per
///     image column (s = b/(n_cols-1)); node (a, b) is the Coons patch of those four boundary
///     curves (plain bilinear interpolation of the corners when the edges are straight). On a
///     curved cloth the outline bows (perspective), and the chord would leave the mask;
///  4. its depth = the median of the valid depths (cloth label and a depth) in the window
///     around its pixel (pulled half a pixel towards the mesh centre, so that a boundary node
///     samples its extreme mask pixel); NaN when there is none;
///  5. deprojected at its sub-pixel (u, v) with that depth.
/// Fewer than 4 mask pixels: a 0 x 0 mesh (nothing seen).
RecoveredMesh RecoverGrid(const DepthImage& image, const Intrinsics& camera,
                          const RecoveryOptions& options);

/// A segmentation that loses the cloth's outline: every cloth pixel with a non-cloth pixel
/// (or the edge of the region of interest) within `erosion_px` along u and along v (the
/// (2k+1) x (2k+1) square around it) is relabelled kNothing. A colour segmentation misses the
/// shaded, mixed pixels along the cloth's edge, so the mesh fitted to its mask is smaller than
/// the cloth by about that band on every side (docs/simulation.md, "The lost outline"). 0: unchanged.
/// Two passes of a running count (along u, then along v): O(pixels of the ROI) for any k.
void ErodeClothMask(DepthImage& image, int erosion_px);

}  // namespace clothmpc::rgbd_sim

#endif  // CLOTHMPC_RGBD_SIM_GRID_RECOVERY_H_
