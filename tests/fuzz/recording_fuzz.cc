// Fuzz target: the recording loaders (core/recording): the canonical folder (sections meta.json,
// mesh.csv, grasp.csv, tcp.csv separated by "\n#--\n"; an absent section is an absent file),
// the data pack's raw mesh CSV and its camera-pose CSV. The first byte picks the loader.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <filesystem>

#include "clothmpc/recording/pack_import.h"
#include "clothmpc/recording/recording.h"
#include "fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  using namespace clothmpc;
  if (size == 0) return 0;
  const int mode = data[0] % 3;
  const std::string_view body(reinterpret_cast<const char*>(data) + 1, size - 1);
  return fuzz::Expect([&] {
    if (mode == 0) {
      const std::filesystem::path dir = fuzz::WorkDir() / "rec";
      std::filesystem::create_directories(dir);
      const auto parts = fuzz::Sections(body);
      const char* names[] = {"meta.json", "mesh.csv", "grasp.csv", "tcp.csv"};
      for (size_t i = 0; i < 4; ++i) {
        if (i < parts.size()) {
          fuzz::WriteInput(std::string("rec/") + names[i], parts[i]);
        } else {
          std::filesystem::remove(dir / names[i]);
        }
      }
      const recording::Recording r = recording::Read(dir);
      if (r.num_frames() < 2 || r.positions.rows() != 3 * r.grid.num_nodes()) std::abort();
    } else if (mode == 1) {
      const recording::Recording r = recording::ReadPackMesh(fuzz::WriteInput("1_traj1_1_mesh.csv", body));
      if (r.positions.cols() != r.num_frames()) std::abort();
    } else {
      const auto X = recording::ReadCameraPose(fuzz::WriteInput("campose.csv", body));
      if (!X.matrix().allFinite()) std::abort();
    }
  });
}
