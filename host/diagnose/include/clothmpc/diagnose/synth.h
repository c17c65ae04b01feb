// `clothmpc synth`: recordings with hidden effects (docs/discrepancy.md: data in which
// the effect is hidden). The config's /som (with any effects in its entry) is driven open loop: the grasp
// follows the /reference trajectory's motion (its lower-corner rows shifted up to the upper
// corners), one step per /controller/ts_s, from the cloth hanging flat at the first row. The
// cloth goes through the configured /sensor: sensor/rgbd_sim (ray-cast Kinect depth noise and
// dropouts, grid recovery from the mask) at one frame per step without latency, then the
// host's vision chain (core/vision) at the true camera pose; sensor/ideal as is. Optional white
// noise per node coordinate on top (the segmentation's, which rgbd_sim does not model). The
// output is a canonical recording (meta.json, mesh.csv, grasp.csv = the command; with tcp also
// tcp.csv = the arm's actual path, after the robot-side effect/actuation_delay) and nothing in
// it names the effect: meta.json holds only "source" and "seed".
#ifndef CLOTHMPC_DIAGNOSE_SYNTH_H_
#define CLOTHMPC_DIAGNOSE_SYNTH_H_

#include <cstdint>
#include <filesystem>
#include <string>

#include "clothmpc/mesh/mesh.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::diagnose {

struct SynthOptions {
  uint64_t seed = 1;
  double duration_s = 0;     ///< 0: the trajectory's length
  bool with_tcp = false;
  double node_noise_m = 0;   ///< σ of extra white noise per node coordinate [m]
  double tcp_offset_m = 0.09;
  /// Camera-like frame times: 0 (default) writes one frame per step; else each interval
  /// between frames is drawn uniformly in [frame_interval_min_s, frame_interval_max_s] and the
  /// cloth is interpolated linearly between the two steps around each frame time (the model
  /// stepped at Ts, the camera running on its own clock). grasp.csv and tcp.csv stay at Ts.
  double frame_interval_min_s = 0, frame_interval_max_s = 0;
  double drop_fraction = 0;  ///< frames dropped at random (a camera's lost frames), [0, 0.5]
};

struct SynthSummary {
  int frames = 0;
  mesh::Grid grid;
  double ts_s = 0;
  std::string som, sensor;
  int vision_unusable = 0;  ///< frames whose vision sample was unusable (previous frame kept)
  int dropped = 0;          ///< camera frames dropped (drop_fraction)
};

/// Runs the synthesis and writes the recording into `out` atomically (a temporary sibling
/// folder renamed into place; an existing `out` is replaced). @pre `out` was checked by the
/// caller. @throws InputError for a config it cannot use; RuntimeError on I/O failure.
SynthSummary Synthesize(runner::ValidatedConfig cfg, const SynthOptions& options, const std::filesystem::path& out);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_SYNTH_H_
