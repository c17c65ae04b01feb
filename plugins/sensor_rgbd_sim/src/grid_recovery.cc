#include "grid_recovery.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

namespace clothmpc::rgbd_sim {

RecoveredMesh RecoverGrid(const DepthImage& img, const Intrinsics& cam,
                          const RecoveryOptions& o) {
  RecoveredMesh out;
  // 1-2. The mask's extreme pixels.
  int best[4][2] = {{0, 0}, {0, 0}, {0, 0}, {0, 0}};
  long score[4] = {std::numeric_limits<long>::max(), std::numeric_limits<long>::min(),
                   std::numeric_limits<long>::max(), std::numeric_limits<long>::min()};
  for (int v = img.v0; v < img.v1; ++v) {
    for (int u = img.u0; u < img.u1; ++u) {
      if (img.label[img.index(u, v)] != kCloth) continue;
      ++out.cloth_pixels;
      const long sum = u + v, diff = u - v;
      if (sum < score[0]) { score[0] = sum; best[0][0] = u; best[0][1] = v; }   // top-left
      if (diff > score[1]) { score[1] = diff; best[1][0] = u; best[1][1] = v; } // top-right
      if (diff < score[2]) { score[2] = diff; best[2][0] = u; best[2][1] = v; } // bottom-left
      if (sum > score[3]) { score[3] = sum; best[3][0] = u; best[3][1] = v; }   // bottom-right
    }
  }
  if (out.cloth_pixels < 4) return out;
  const double su[4] = {-0.5, 0.5, -0.5, 0.5}, sv[4] = {-0.5, -0.5, 0.5, 0.5};
  for (int i = 0; i < 4; ++i) {
    out.corners_px[i] = Eigen::Vector2d(best[i][0] + su[i], best[i][1] + sv[i]);
  }
  const Eigen::Vector2d &TL = out.corners_px[0], &TR = out.corners_px[1],
                        &BL = out.corners_px[2], &BR = out.corners_px[3];
  out.n_rows = o.n_rows;
  out.n_cols = o.n_cols;
  out.p_C.resize(3, o.n_rows * o.n_cols);
  const auto is_cloth = [&](int u, int v) {
    return u >= img.u0 && u < img.u1 && v >= img.v0 && v < img.v1 &&
           img.label[img.index(u, v)] == kCloth;
  };
  const auto bilinear = [&](double s, double t) -> Eigen::Vector2d {
    return (1 - s) * (1 - t) * TL + s * (1 - t) * TR + (1 - s) * t * BL + s * t * BR;
  };
  // 3a. The four boundary curves at the nodes' parameters: the chord point moved to the
  // mask's outermost pixel on its image row (left, right edges) or column (top, bottom),
  // half a pixel outwards; the chord point itself when that row/column has no mask pixel.
  // `to_mask` moves p along image axis `axis` (0: u, 1: v), searching from the low end of the
  // image (step +1) or from the high end (step -1).
  const int lo[2] = {img.u0, img.v0}, hi[2] = {img.u1, img.v1};
  const auto to_mask = [&](Eigen::Vector2d& p, int axis, int step) {
    const int line = static_cast<int>(std::lround(p[1 - axis]));
    for (int x = step > 0 ? lo[axis] : hi[axis] - 1; lo[axis] <= x && x < hi[axis]; x += step) {
      if (axis == 0 ? is_cloth(x, line) : is_cloth(line, x)) {
        p[axis] = x - 0.5 * step;
        return;
      }
    }
  };
  // The two opposite curves that run across image axis `axis`, at their n nodes; their end
  // nodes are the corners and stay.
  const auto boundary = [&](int axis, int n, std::vector<Eigen::Vector2d>& first,
                            std::vector<Eigen::Vector2d>& last) {
    for (int k = 0; k < n; ++k) {
      const double r = static_cast<double>(k) / (n - 1);
      first[k] = axis == 0 ? bilinear(0, r) : bilinear(r, 0);
      last[k] = axis == 0 ? bilinear(1, r) : bilinear(r, 1);
      if (k == 0 || k == n - 1) continue;
      to_mask(first[k], axis, +1);
      to_mask(last[k], axis, -1);
    }
  };
  std::vector<Eigen::Vector2d> left(o.n_rows), right(o.n_rows), top(o.n_cols), bottom(o.n_cols);
  boundary(0, o.n_rows, left, right);
  boundary(1, o.n_cols, top, bottom);
  // The sampling pixel is the node's pixel pulled half a pixel towards the mesh's centre, so
  // that a boundary node (half a pixel outside its extreme mask pixel) samples that pixel.
  const Eigen::Vector2d centre = 0.25 * (TL + TR + BL + BR);
  std::vector<float> window;
  window.reserve((2 * o.window_half_px + 1) * (2 * o.window_half_px + 1));
  for (int b = 0; b < o.n_cols; ++b) {
    const double s = static_cast<double>(b) / (o.n_cols - 1);
    for (int a = 0; a < o.n_rows; ++a) {
      const double t = static_cast<double>(a) / (o.n_rows - 1);
      // 3b. Coons patch of the four boundary curves (bilinear when the edges are straight).
      const Eigen::Vector2d uv = (1 - t) * top[b] + t * bottom[b] + (1 - s) * left[a] +
                                 s * right[a] - bilinear(s, t);
      const Eigen::Vector2d toward = centre - uv;
      const Eigen::Vector2d pull(toward.x() > 0 ? 0.5 : (toward.x() < 0 ? -0.5 : 0.0),
                                 toward.y() > 0 ? 0.5 : (toward.y() < 0 ? -0.5 : 0.0));
      // 4. Median depth of the valid cloth pixels around it.
      const int uc = static_cast<int>(std::lround(uv.x() + pull.x()));
      const int vc = static_cast<int>(std::lround(uv.y() + pull.y()));
      window.clear();
      for (int v = std::max(0, vc - o.window_half_px);
           v <= std::min(img.height - 1, vc + o.window_half_px); ++v) {
        for (int u = std::max(0, uc - o.window_half_px);
             u <= std::min(img.width - 1, uc + o.window_half_px); ++u) {
          const int i = img.index(u, v);
          if (img.label[i] == kCloth && std::isfinite(img.depth_m[i])) window.push_back(img.depth_m[i]);
        }
      }
      const int k = a + b * o.n_rows;
      if (window.empty()) {
        out.p_C.col(k).setConstant(std::numeric_limits<double>::quiet_NaN());
        ++out.nan_nodes;
        continue;
      }
      const size_t mid = window.size() / 2;
      std::nth_element(window.begin(), window.begin() + mid, window.end());
      double z = window[mid];
      if (window.size() % 2 == 0) {
        z = 0.5 * (z + *std::max_element(window.begin(), window.begin() + mid));
      }
      // 5. Deproject at the sub-pixel position.
      out.p_C.col(k) = cam.Deproject(uv.x(), uv.y(), z);
    }
  }
  return out;
}

void ErodeClothMask(DepthImage& img, int k) {
  const int w = img.u1 - img.u0, h = img.v1 - img.v0;
  if (k <= 0 || w <= 0 || h <= 0) return;
  // inside[i]: the pixel and every pixel within k along the pass's axis are cloth (outside the
  // region of interest counts as not cloth). First along u, from the labels; then along v,
  // from the first pass: together the (2k+1) x (2k+1) square.
  std::vector<uint8_t> along_u(static_cast<size_t>(w) * h), both(static_cast<size_t>(w) * h);
  const auto run_count = [k](int length, const auto& is_set, const auto& write) {
    // count of set cells in the window [x - k, x + k] ∩ [0, length), kept as a running sum.
    int count = 0;
    for (int x = 0; x < std::min(k, length); ++x) count += is_set(x);
    for (int x = 0; x < length; ++x) {
      if (x + k < length) count += is_set(x + k);
      if (x - k - 1 >= 0) count -= is_set(x - k - 1);
      write(x, count == 2 * k + 1);
    }
  };
  for (int v = 0; v < h; ++v) {
    run_count(
        w, [&](int u) { return img.label[img.index(img.u0 + u, img.v0 + v)] == kCloth ? 1 : 0; },
        [&](int u, bool all) { along_u[static_cast<size_t>(v) * w + u] = all; });
  }
  for (int u = 0; u < w; ++u) {
    run_count(
        h, [&](int v) { return static_cast<int>(along_u[static_cast<size_t>(v) * w + u]); },
        [&](int v, bool all) { both[static_cast<size_t>(v) * w + u] = all; });
  }
  for (int v = 0; v < h; ++v) {
    for (int u = 0; u < w; ++u) {
      uint8_t& label = img.label[img.index(img.u0 + u, img.v0 + v)];
      if (label == kCloth && !both[static_cast<size_t>(v) * w + u]) label = kNothing;
    }
  }
}

}  // namespace clothmpc::rgbd_sim
