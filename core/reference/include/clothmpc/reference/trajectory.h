// Reference trajectories of the two lower corners (paper Fig. "trajectory tracking problem";
// docs/method.md §5). Row k is the target at control step k (t = k Ts): there is no intrinsic
// time base, as in the authors' files.
//
// The project's own format, `clothmpc-trajectory/1` (JSON; docs/recordings.md "Trajectory format"):
//   {"format": "clothmpc-trajectory/1", "name": ..., "frame": "world",
//    "start": {"left_m": [x, y, z], "right_m": [x, y, z]},
//    "segments": [ ... ]}            (each segment appends rows after the last one)
// or a decimated copy of another trajectory file:
//   {"format": "clothmpc-trajectory/1", "decimate": {"file": "traj10.json", "factor": 2,
//    "round_m": 1e-5}}
// Segment types (both corners move together unless the segment says otherwise):
//   {"hold": N}                                   N copies of the last row
//   {"move_m": [dx, dy, dz], "steps": M [, "first_offset_m": [..]]}
//        offsets linspace(s, S, M) per axis (s = S/M by default: constant speed)
//   {"ramps": [{"axis": "x"|"y"|"z", "start": a, "steps": n, "delta_m": d}, ...], "steps": M}
//        overlapping per-axis ramps: row r = 1..M gets d * clamp((r - a)/n, 0, 1)
//   {"arc": {"plane": "xy"|"xz"|"yz", "radius_m": r, "from_deg": a, "to_deg": b}, "steps": M}
//        offsets r (cos a - cos θ), r (sin θ - sin a) in the plane's two axes, θ on a linspace
//   {"yaw_deg": ψ, "about": "centre"|"left"|"right", "steps": M}
//        rotation of the corner pair about a vertical axis, constant angular speed
//   {"sine": {"axis": "x", "amplitude_m": A, "periods": p}, "move_m": [..], "steps": M}
//        a sinusoid along one axis on top of an optional straight move (error analysis, V-F)
#ifndef CLOTHMPC_REFERENCE_TRAJECTORY_H_
#define CLOTHMPC_REFERENCE_TRAJECTORY_H_

#include <filesystem>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace clothmpc::reference {

/// Interleaved [xL, xR, yL, yR, zL, zR] (world frame, metres).
using Row = Eigen::Matrix<double, 6, 1>;

struct Trajectory {
  std::string name;
  std::string source;  ///< the file(s) it came from
  std::vector<Row> rows;
  int size() const { return static_cast<int>(rows.size()); }
};

/// Reads a `clothmpc-trajectory/1` JSON file. @throws InputError "FILE: /segments/3/steps =
/// 0; expected an integer >= 1" and the like.
Trajectory LoadTrajectoryFile(const std::filesystem::path& path);

/// Reads the authors' pair ref_<k>L.csv / ref_<k>R.csv (no header, x,y,z per row).
/// @throws InputError "FILE:LINE: ..." for bad rows, or when the two files differ in length.
Trajectory LoadCsvPair(const std::filesystem::path& left_csv,
                       const std::filesystem::path& right_csv);

/// Where the trajectory number `k` is found: "project" (<project>/configs/trajectories/
/// traj<k>.json), "data_pack" (<data>/trajectories/ref_<k>{L,R}.csv), or "auto" (project
/// first). @throws InputError naming every place looked at.
Trajectory ResolveNumbered(int k, const std::string& source,
                           const std::filesystem::path& project_dir,
                           const std::filesystem::path& data_dir);

/// Rows k..k+count-1, holding the last row past the end (mpc_rt_node; docs/method.md §2.2).
std::vector<Row> Window(const Trajectory& t, int k, int count);

}  // namespace clothmpc::reference

#endif  // CLOTHMPC_REFERENCE_TRAJECTORY_H_
