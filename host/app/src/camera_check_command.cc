// `clothmpc camera-check SESSION`: what a real camera does to the cloth, measured on its
// recordings (host/sim_vs_real camera_check.h, docs/recordings.md "The camera's own
// properties"), and the sensor/rgbd_sim settings that simulate it.
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "clothmpc/sim_vs_real/camera_check.h"
#include "commands.h"

namespace clothmpc::app {

namespace fs = std::filesystem;

const CommandSpec& CameraCheckSpec() {
  static const CommandSpec spec = {
      "camera-check",
      "what a real camera does to the cloth it sees, measured on its recordings",
      {{"SESSION"}},
      "Measures, on every pack mesh recording of the SESSION folder (the data pack's layout: raw\n"
      "meshes rec_ns,stamp_ns,seq,n,x0..,y0..,z0.. in the camera frame, n<n>_calibration_campose.csv\n"
      "beside them, and <name>_tcp.csv beside <name>_mesh.csv where the arm was measured):\n"
      "the band of the cloth's outline its segmentation loses, in pixels per side (the mesh's sides\n"
      "at rest against the cloth's width); with the measured TCP, how old the grasp a mesh shows is\n"
      "at its stamp (the shift that best aligns the mesh's grasped corners with the TCP) and how\n"
      "much it still wanders once that age is out (RMS along the camera's x, y, z and its\n"
      "correlation time). Prints one row per recording, the medians, and the sensor/rgbd_sim\n"
      "settings that simulate that camera (segmentation_erosion_px, latency_s with stamp\n"
      "\"publish\", segmentation_wander_m, segmentation_wander_correlation_s); --out FILE writes\n"
      "them as JSON (atomically). On the pack's 2021-06-23 session: 6.1 px, 0.29 s, (12, 9, 6) mm,\n"
      "0.12 s (docs/recordings.md).\n",
      {{"--cloth-width-m", "W", "the cloth's width [m] (default 0.30, the paper's)"},
       {"--fx-px", "F", "the camera's focal length [px] (default 525, Kinect v1)"},
       {"--out", "FILE", "also the medians, the rows and the settings as JSON"}},
      ""};
  return spec;
}

namespace {

double Positive(const ParsedArgs& args, const std::string& flag, double fallback) {
  if (!args.Has(flag)) return fallback;
  const std::string v = args.Get(flag);
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !(x > 0) || x > 1e4) throw InputError(flag + " " + v + ": expected a number > 0");
  return x;
}

}  // namespace

int CameraCheckCommand(const ParsedArgs& args) {
  if (args.positional().size() != 1) throw InputError("clothmpc camera-check takes one SESSION folder; see --help");
  const fs::path session = args.positional()[0];
  std::error_code ec;
  if (!fs::is_directory(session, ec)) throw InputError(session.string() + ": not a folder; expected a session of pack mesh recordings");
  const double width = Positive(args, "--cloth-width-m", 0.30), fx = Positive(args, "--fx-px", 525.0);
  const sim_vs_real::CameraCheck c = sim_vs_real::MeasureCamera(session, width, fx);
  std::printf("%-28s %9s %8s %24s %10s\n", "recording", "band px", "age s", "wander x, y, z mm", "wander s");
  for (const sim_vs_real::CameraCheckRow& r : c.rows) {
    if (r.has_tcp) {
      std::printf("%-28s %9.2f %8.3f %8.1f %7.1f %7.1f %10.3f\n", r.recording.c_str(), r.band_px, r.age_s, 1e3 * r.wander_m[0],
                  1e3 * r.wander_m[1], 1e3 * r.wander_m[2], r.wander_correlation_s);
    } else {
      std::printf("%-28s %9.2f %8s %24s %10s\n", r.recording.c_str(), r.band_px, "-", "- (no usable tcp)", "-");
    }
  }
  std::printf("median over %zu recordings: band %.2f px", c.rows.size(), c.band_px);
  if (c.with_tcp > 0) {
    std::printf("; over the %d with a TCP: age %.3f s, wander (%.1f, %.1f, %.1f) mm over %.3f s", c.with_tcp, c.age_s, 1e3 * c.wander_m[0],
                1e3 * c.wander_m[1], 1e3 * c.wander_m[2], c.wander_correlation_s);
  }
  const nlohmann::json j = c.ToJson();
  std::printf("\nsensor: %s\n", j["sensor"].dump().c_str());
  if (args.Has("--out")) {
    const fs::path out = args.Get("--out");
    WriteFileAtomically(out, j.dump(2) + "\n");
    std::printf("wrote %s\n", out.string().c_str());
  }
  return 0;
}

}  // namespace clothmpc::app
