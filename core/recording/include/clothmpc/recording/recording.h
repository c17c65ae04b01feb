// The project's canonical recording of a cloth (docs/recordings.md): a folder with
//   meta.json   {"format": "clothmpc-recording/1", "n_rows", "n_cols", "frame": "world",
//                "units": "m, s", "source": ..., "processing": [...]}
//   mesh.csv    t_s, x0..x{N-1}, y0.., z0..   (canonical node order, world frame, metres)
//   grasp.csv   optional: t_s, xL, yL, zL, xR, yR, zR (the commanded upper corners)
//   tcp.csv     optional: t_s, x, y, z, qx, qy, qz, qw (the measured TCP pose)
#ifndef CLOTHMPC_RECORDING_RECORDING_H_
#define CLOTHMPC_RECORDING_RECORDING_H_

#include <filesystem>
#include <optional>
#include <vector>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "clothmpc/mesh/mesh.h"

namespace clothmpc::recording {

/// A timed table: one row per sample, `t_s` and the values.
struct Track {
  std::vector<double> t_s;
  Eigen::MatrixXd values;  ///< rows = samples
};

struct Recording {
  mesh::Grid grid;
  std::vector<double> t_s;    ///< sample times, strictly increasing
  Eigen::MatrixXd positions;  ///< 3N x T: column t = [x..; y..; z..] of frame t
  std::optional<Track> grasp; ///< values: xL, yL, zL, xR, yR, zR
  std::optional<Track> tcp;   ///< values: x, y, z, qx, qy, qz, qw
  nlohmann::json meta = nlohmann::json::object();

  int num_frames() const { return static_cast<int>(t_s.size()); }
  /// The common step when the samples are uniform within 1e-9 s (relative 1e-6), else 0.
  double UniformStep() const;
  /// The 6N state of frame t: positions and the backward-difference velocity (0 at t = 0),
  /// as the authors' processing (docs/method.md §6 step 8).
  Eigen::VectorXd State(int t) const;
};

/// Reads a canonical recording folder. @throws InputError "FILE:LINE: ..." for missing files or
/// columns, a wrong node count, non-finite values, non-monotonic time.
Recording Read(const std::filesystem::path& dir);

/// Writes the folder (created), each file atomically; meta.json last.
void Write(const std::filesystem::path& dir, const Recording& r);

/// The frames at t_begin_s + i ts_s (i = 0, 1, ... while <= t_end_s), each linearly
/// interpolated in time between the two samples around it (held at the ends); the tracks are
/// kept as they are. The frame times are t_begin_s + i ts_s.
Recording Resample(const Recording& r, double ts_s, double t_begin_s, double t_end_s);

/// Reduces (nested) or resamples (bilinear over (row, col)) every frame to `to`.
Recording ToGrid(const Recording& r, const mesh::Grid& to);

}  // namespace clothmpc::recording

#endif  // CLOTHMPC_RECORDING_RECORDING_H_
