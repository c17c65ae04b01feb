#include "clothmpc/sim_vs_real/camera_check.h"

#include <algorithm>
#include <cmath>

#include "clothmpc/common/error.h"
#include "clothmpc/recording/pack_import.h"
#include "samples.h"

namespace clothmpc::sim_vs_real {
namespace {

// The upper median (as the tests of the measured constants state it); 0 when empty.
double Median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

CameraCheck MeasureCamera(const fs::path& session, double cloth_width_m, double fx_px) {
  const recording::PackSession s = recording::ScanPackSession(session);
  if (s.meshes.empty()) {
    throw InputError(session.string() + ": no pack mesh recordings in this folder (a mesh recording's first line is "
                     "rec_ns,stamp_ns,seq,n,x0,..,y0,..,z0,..)");
  }
  CameraCheck out;
  std::vector<double> band, age, wx, wy, wz, tau;
  for (const fs::path& mesh : s.meshes) {
    CameraCheckRow row;
    row.recording = recording::PackRecordingName(mesh);
    const recording::Recording raw = recording::ReadPackMesh(mesh);
    row.band_px = SeenBandPx(raw, cloth_width_m, fx_px);  // NaN: no frame with the four corners seen
    if (std::isfinite(row.band_px)) band.push_back(row.band_px);
    const fs::path tcp = recording::PackTcpFileFor(mesh);
    std::error_code ec;
    if (!tcp.empty() && fs::is_regular_file(tcp, ec)) {
      const Eigen::Isometry3d X_WC = recording::ReadCameraPose(recording::CameraPoseFileFor(mesh, raw.grid.n_rows));
      const VisionTiming v = VisionAgeAndWander(mesh, tcp, X_WC);
      row.age_s = v.age_s;
      // Too few frames with the four corners seen over the TCP's span: no age, no wander.
      if (std::isfinite(row.age_s)) {
        row.has_tcp = true;
        for (int i = 0; i < 3; ++i) row.wander_m[i] = v.wander.sigma_m[i];
        row.wander_correlation_s = v.wander.correlation_s;
        age.push_back(row.age_s), wx.push_back(v.wander.sigma_m.x()), wy.push_back(v.wander.sigma_m.y());
        wz.push_back(v.wander.sigma_m.z()), tau.push_back(v.wander.correlation_s);
        ++out.with_tcp;
      }
    }
    out.rows.push_back(row);
  }
  out.band_px = Median(band);
  out.age_s = Median(age);
  out.wander_m[0] = Median(wx), out.wander_m[1] = Median(wy), out.wander_m[2] = Median(wz);
  out.wander_correlation_s = Median(tau);
  return out;
}

nlohmann::json CameraCheck::ToJson() const {
  nlohmann::json rows_json = nlohmann::json::array();
  for (const CameraCheckRow& r : rows) {
    nlohmann::json j = {{"recording", r.recording}, {"band_px", r.band_px}};
    if (r.has_tcp) {
      j["age_s"] = r.age_s;
      j["wander_m"] = {r.wander_m[0], r.wander_m[1], r.wander_m[2]};
      j["wander_correlation_s"] = r.wander_correlation_s;
    }
    rows_json.push_back(j);
  }
  nlohmann::json sensor = {{"plugin", "sensor/rgbd_sim"}, {"segmentation_erosion_px", static_cast<int>(std::lround(band_px))}};
  if (with_tcp > 0) {
    // The mesh's age is its latency when it is stamped at publication, as the pack's are.
    sensor["latency_s"] = std::round(age_s * 100) / 100;
    sensor["stamp"] = "publish";
    sensor["segmentation_wander_m"] = {std::round(wander_m[0] * 1e3) / 1e3, std::round(wander_m[1] * 1e3) / 1e3,
                                       std::round(wander_m[2] * 1e3) / 1e3};
    sensor["segmentation_wander_correlation_s"] = std::round(wander_correlation_s * 100) / 100;
  }
  return {{"format", "clothmpc-camera-check/1"},
          {"median", {{"band_px", band_px}, {"age_s", with_tcp > 0 ? nlohmann::json(age_s) : nlohmann::json(nullptr)},
                      {"wander_m", with_tcp > 0 ? nlohmann::json({wander_m[0], wander_m[1], wander_m[2]}) : nlohmann::json(nullptr)},
                      {"wander_correlation_s", with_tcp > 0 ? nlohmann::json(wander_correlation_s) : nlohmann::json(nullptr)},
                      {"recordings", rows.size()}, {"with_tcp", with_tcp}}},
          {"sensor", sensor},
          {"recordings", rows_json}};
}

}  // namespace clothmpc::sim_vs_real
