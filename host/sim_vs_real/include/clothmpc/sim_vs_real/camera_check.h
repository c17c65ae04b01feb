// What a real camera does to the cloth it sees, measured on recordings (`clothmpc
// camera-check`, docs/recordings.md "The camera's own properties"): how much of the cloth's
// outline its segmentation loses, how old its meshes are at their stamps and how much they
// wander, the three properties that `sensor/rgbd_sim` can be given to simulate that camera.
#ifndef CLOTHMPC_SIM_VS_REAL_CAMERA_CHECK_H_
#define CLOTHMPC_SIM_VS_REAL_CAMERA_CHECK_H_

#include <filesystem>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace clothmpc::sim_vs_real {

/// One recording: the band always; the age and the wander when the measured TCP is beside it.
struct CameraCheckRow {
  std::string recording;
  double band_px = 0;            ///< the outline lost per side at rest
  bool has_tcp = false;          ///< <name>_tcp.csv beside <name>_mesh.csv, and 20 frames over it
  double age_s = 0;              ///< how old the grasp the mesh shows is at its stamp
  double wander_m[3] = {0, 0, 0};  ///< RMS along the camera's x, y, z once the age is out
  double wander_correlation_s = 0;
};

struct CameraCheck {
  std::vector<CameraCheckRow> rows;
  double band_px = 0;  ///< medians over the rows (the age and wander over those with a TCP)
  int with_tcp = 0;
  double age_s = 0, wander_m[3] = {0, 0, 0}, wander_correlation_s = 0;
  /// The medians and the rows, with the sensor/rgbd_sim settings they give.
  nlohmann::json ToJson() const;
};

/// Measures every pack mesh recording of `session` (a folder, read by content as `clothmpc
/// import` reads one; the camera pose n<n>_calibration_campose.csv beside each): the band at
/// a cloth `cloth_width_m` wide seen at `fx_px`. @throws InputError for a folder without mesh
/// recordings, a missing camera pose or a malformed file (FILE:LINE).
CameraCheck MeasureCamera(const std::filesystem::path& session, double cloth_width_m, double fx_px);

}  // namespace clothmpc::sim_vs_real

#endif  // CLOTHMPC_SIM_VS_REAL_CAMERA_CHECK_H_
