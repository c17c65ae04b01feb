// Hostile input, through the CLI as a user meets it: every loader (configs with /extends and
// --set, trajectory files, recordings, the LUT through model/linear_com, the data pack import,
// sweep matrices, plug-in files, rosbags) x every hostile class (empty, binary garbage,
// truncated, NaN/Inf, huge numbers, wrong units, cycles, a directory, no read permission,
// non-UTF-8). Each case must exit 2 with one line on stderr that names the file (or --set, or
// the JSON pointer) and says what is allowed, and must leave no output folder behind.
// Unreadable files: as root (CI) the command runs without the capabilities that let root read
// any file (setpriv).
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <functional>
#include <random>
#include <string>
#include <tuple>
#include <vector>

#include "cli_runner.h"

namespace clothmpc::testing {
namespace {

namespace fs = std::filesystem;
using ::testing::HasSubstr;

const std::string kSource = CLOTHMPC_SOURCE_DIR;
const std::string kSimLin = kSource + "/configs/sim_lin.json";
const std::string kShort = kSource + "/configs/sweeps/short_traj.json";
const fs::path kPlugins = fs::path(CLOTHMPC_BIN).parent_path().parent_path() / "lib" / "clothmpc" / "plugins";

std::string Garbage() {
  std::mt19937 rng(7);
  std::string s(512, '\0');
  for (char& c : s) c = static_cast<char>(rng() & 0xff);
  return s;
}

std::string Q(const fs::path& p) { return "'" + p.string() + "'"; }

// One hostile case: `make` writes its files into `dir` and returns the CLI arguments; the
// command must fail with exit 2 and one stderr line that contains every `names` entry.
struct Case {
  std::string loader, hostile;
  std::function<std::string(const fs::path& dir)> make;
  std::vector<std::string> names;
  bool unreadable = false;  ///< the file `target` is made unreadable (chmod 000; as root, without the DAC capabilities)
  std::string target = {};  ///< relative to dir
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.loader << "/" << c.hostile; }

std::string PrintName(const ::testing::TestParamInfo<Case>& info) {
  std::string n = info.param.loader + "_" + info.param.hostile;
  for (char& c : n) {
    if (!std::isalnum(static_cast<unsigned char>(c))) c = '_';
  }
  return n;
}

// --- payloads per loader ------------------------------------------------------------------

const std::string kConfigOk = "{\"extends\": \"" + kSimLin + "\", \"reference\": {\"trajectory\": \"" + kShort +
                              "\"}, \"solver\": {\"plugin\": \"solver/sqp\"}}";

std::string RunArgs(const fs::path& config, const fs::path& dir, const std::string& extra = "") {
  return "run " + Q(config) + " --out " + Q(dir / "out") + " --quiet " + extra;
}

// A config case: file c.json with `text`.
Case ConfigCase(const std::string& hostile, const std::string& text, std::vector<std::string> names) {
  return {"config", hostile, [text](const fs::path& dir) {
            WriteFile(dir / "c.json", text);
            return RunArgs(dir / "c.json", dir);
          }, names};
}

Case SetCase(const std::string& hostile, const std::string& assignment, std::vector<std::string> names) {
  return {"set", hostile, [assignment](const fs::path& dir) {
            WriteFile(dir / "c.json", kConfigOk);
            return RunArgs(dir / "c.json", dir, "--set " + assignment);
          }, names};
}

// A trajectory case: t.json holds `text`; the config points /reference/trajectory at it.
Case TrajectoryCase(const std::string& hostile, const std::string& text, std::vector<std::string> names) {
  return {"trajectory", hostile, [text](const fs::path& dir) {
            WriteFile(dir / "t.json", text);
            WriteFile(dir / "c.json", kConfigOk);
            return RunArgs(dir / "c.json", dir, "--set '/reference/trajectory=\"" + (dir / "t.json").string() + "\"'");
          }, names};
}

const std::string kTrajOk =
    R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [-0.15, -0.4, -0.05], "right_m": [0.15, -0.4, -0.05]},
        "segments": [{"hold": 5}, {"move_m": [0, -0.05, 0.02], "steps": 20}]})";

std::string MeshHeader() {
  std::string h = "t_s";
  for (const char* a : {"x", "y", "z"}) {
    for (int k = 0; k < 16; ++k) h += std::string(",") + a + std::to_string(k);
  }
  return h + "\n";
}

std::string MeshRow(double t, double value) {
  std::string r = std::to_string(t);
  for (int c = 0; c < 48; ++c) r += "," + std::to_string(value);
  return r + "\n";
}

const std::string kMeta = R"({"format": "clothmpc-recording/1", "n_rows": 4, "n_cols": 4, "frame": "world", "units": "m, s"})";

// A recording case: folder rec/ with meta.json and mesh.csv = `mesh`.
Case RecordingCase(const std::string& hostile, const std::string& mesh, std::vector<std::string> names,
                   const std::string& meta = kMeta) {
  return {"recording", hostile, [mesh, meta](const fs::path& dir) {
            fs::create_directories(dir / "rec");
            WriteFile(dir / "rec" / "meta.json", meta);
            WriteFile(dir / "rec" / "mesh.csv", mesh);
            return "replay " + Q(kSimLin) + " --recording " + Q(dir / "rec") + " --out " + Q(dir / "out");
          }, names};
}

// A LUT case (numeric CSV through model/linear_com): lut.csv = `text` as the COM's LUT.
Case LutCase(const std::string& hostile, const std::string& text, std::vector<std::string> names) {
  return {"lut", hostile, [text](const fs::path& dir) {
            WriteFile(dir / "lut.csv", text);
            WriteFile(dir / "c.json", kConfigOk);
            return RunArgs(dir / "c.json", dir,
                           "--set '/com={\"plugin\": \"model/linear_com\", \"n_rows\": 4, \"lut_file\": \"" +
                               (dir / "lut.csv").string() + "\"}'");
          }, names};
}

std::string PackHeader() {
  std::string h = "rec_ns,stamp_ns,seq,n";
  for (const char* a : {"x", "y", "z"}) {
    for (int k = 0; k < 16; ++k) h += std::string(",") + a + std::to_string(k);
  }
  return h + "\n";
}

std::string PackRow(int i, const std::string& value) {
  std::string r = std::to_string(1000 + i) + "," + std::to_string(5000000 + 33000000LL * i) + "," + std::to_string(i) + ",4";
  for (int c = 0; c < 48; ++c) r += "," + value;
  return r + "\n";
}

// A data-pack import case: 4_traj1_1_mesh.csv = `mesh`, campose.csv = `campose`.
Case PackCase(const std::string& hostile, const std::string& mesh, std::vector<std::string> names,
              const std::string& campose = "rec_ns,px,py,pz,qx,qy,qz,qw\n1,0.5,-1.2,0.6,0,0,0,1\n") {
  return {"pack_import", hostile, [mesh, campose](const fs::path& dir) {
            WriteFile(dir / "4_traj1_1_mesh.csv", mesh);
            WriteFile(dir / "campose.csv", campose);
            return "import " + Q(dir / "4_traj1_1_mesh.csv") + " --campose " + Q(dir / "campose.csv") +
                   " --no-trim --out " + Q(dir / "out");
          }, names};
}

std::string Matrix(const std::string& axes, const std::string& extra = "") {
  return "{\"format\": \"clothmpc-sweep/1\", \"base\": \"" + kSimLin + "\", \"set\": {\"/reference/trajectory\": \"" +
         kShort + "\"}, \"axes\": " + axes + extra + "}";
}

Case SweepCase(const std::string& hostile, const std::string& text, std::vector<std::string> names) {
  return {"sweep", hostile, [text](const fs::path& dir) {
            WriteFile(dir / "m.json", text);
            return "sweep " + Q(dir / "m.json") + " --out " + Q(dir / "out") + " -j 1";
          }, names};
}

Case PluginCase(const std::string& hostile, std::function<void(const fs::path&)> write, std::vector<std::string> names) {
  return {"plugin_file", hostile, [write](const fs::path& dir) {
            write(dir / "libclothmpc_solver_x.so");
            return "plugins --load " + Q(dir / "libclothmpc_solver_x.so");
          }, names};
}

Case BagCase(const std::string& hostile, std::function<void(const fs::path&)> write, std::vector<std::string> names) {
  return {"rosbag", hostile, [write](const fs::path& dir) {
            write(dir / "x.bag");
            return "import --rosbag " + Q(dir / "x.bag") + " --out " + Q(dir / "out");
          }, names};
}

std::string Cut(const fs::path& from, double fraction) {
  const std::string s = ReadFile(from);
  return s.substr(0, static_cast<size_t>(s.size() * fraction));
}

// Special files and sizes (bounded input): `p` becomes a FIFO (opening it would block until a
// writer comes), a link to /dev/zero (endless, with no line end), or a sparse file of `bytes`.
void MakeFifo(const fs::path& p) { ASSERT_EQ(::mkfifo(p.c_str(), 0644), 0) << p; }
void MakeZero(const fs::path& p) { fs::create_symlink("/dev/zero", p); }
void MakeSparse(const fs::path& p, std::uintmax_t bytes) {
  WriteFile(p, "");
  fs::resize_file(p, bytes);
}
constexpr std::uintmax_t kPastJson = (std::uintmax_t{64} << 20) + 1;  // one byte past the JSON bound
constexpr std::uintmax_t kPastTable = (std::uintmax_t{1} << 30) + 1;  // one byte past the CSV bound

// A config case whose c.json is made by `make` (a special file or a huge one).
Case ConfigFileCase(const std::string& hostile, std::function<void(const fs::path&)> make, std::vector<std::string> names) {
  return {"config", hostile, [make](const fs::path& dir) {
            make(dir / "c.json");
            return RunArgs(dir / "c.json", dir);
          }, names};
}

Case TrajectoryFileCase(const std::string& hostile, std::function<void(const fs::path&)> make, std::vector<std::string> names) {
  return {"trajectory", hostile, [make](const fs::path& dir) {
            make(dir / "t.json");
            WriteFile(dir / "c.json", kConfigOk);
            return RunArgs(dir / "c.json", dir, "--set '/reference/trajectory=\"" + (dir / "t.json").string() + "\"'");
          }, names};
}

Case Unreadable(Case c, const std::string& target) {
  c.hostile = "unreadable";
  c.unreadable = true;
  c.target = target;
  return c;
}

std::vector<Case> Cases() {
  const std::string g = Garbage();
  std::vector<Case> v;
  // Configs (core/config): the file itself and its /extends chain.
  v.push_back(ConfigCase("empty", "", {"c.json", "empty file"}));
  v.push_back(ConfigCase("garbage", g, {"c.json", "invalid JSON"}));
  v.push_back(ConfigCase("truncated", kConfigOk.substr(0, kConfigOk.size() / 2), {"c.json:1:", "invalid JSON"}));
  v.push_back(ConfigCase("nan", R"({"extends": ")" + kSimLin + R"(", "controller": {"ts_s": NaN}})", {"c.json:1:", "invalid JSON"}));
  v.push_back(ConfigCase("inf", R"({"extends": ")" + kSimLin + R"(", "controller": {"ts_s": 1e999}})", {"c.json", "number overflow", "expected finite numbers"}));
  v.push_back(ConfigCase("huge", R"({"extends": ")" + kSimLin + R"(", "controller": {"horizon_steps": 99999999999999999999}})",
                         {"c.json", "/controller/horizon_steps", "expected an integer"}));
  v.push_back(ConfigCase("units", R"({"extends": ")" + kSimLin + R"(", "controller": {"ts_s": 20}})",
                         {"c.json", "/controller/ts_s = 20", "[0.001, 1] [s]"}));
  v.push_back({"config", "cyclic", [](const fs::path& dir) {
                 WriteFile(dir / "a.json", R"({"extends": "b.json"})");
                 WriteFile(dir / "b.json", R"({"extends": "a.json"})");
                 return RunArgs(dir / "a.json", dir);
               }, {"/extends", "cyclic extends chain"}});
  v.push_back({"config", "directory", [](const fs::path& dir) {
                 fs::create_directories(dir / "c.json");
                 return RunArgs(dir / "c.json", dir);
               }, {"c.json", "is a directory"}});
  v.push_back({"config", "extends_directory", [](const fs::path& dir) {
                 fs::create_directories(dir / "base");
                 WriteFile(dir / "c.json", R"({"extends": "base"})");
                 return RunArgs(dir / "c.json", dir);
               }, {"c.json: /extends", "is a directory"}});
  v.push_back(Unreadable(ConfigCase("", kConfigOk, {"c.json", "Permission denied"}), "c.json"));
  v.push_back(ConfigCase("non_utf8", "{\"description\": \"\xff\xfe\", \"extends\": \"" + kSimLin + "\"}", {"c.json:1:", "invalid JSON"}));
  v.push_back(ConfigCase("not_object", "[1, 2, 3]", {"c.json", "expected a JSON object"}));
  v.push_back(ConfigCase("deep", std::string(100000, '[') + std::string(100000, ']'), {"c.json", "deeper than"}));
  // Special files and sizes: refused before anything is opened or allocated.
  v.push_back(ConfigFileCase("fifo", MakeFifo, {"c.json", "is a FIFO, not a regular file"}));
  v.push_back(ConfigFileCase("dev_zero", MakeZero, {"c.json", "is a character device, not a regular file"}));
  v.push_back(ConfigFileCase("too_large", [](const fs::path& p) { MakeSparse(p, kPastJson); },
                             {"c.json", "67108865 bytes, more than the 64 MiB allowed for a JSON file"}));
  v.push_back({"config", "extends_dev_zero", [](const fs::path& dir) {
                 MakeZero(dir / "base.json");
                 WriteFile(dir / "c.json", R"({"extends": "base.json"})");
                 return RunArgs(dir / "c.json", dir);
               }, {"c.json: /extends", "base.json", "character device"}});
  // Legal JSON, meaningless physics: a sampling time far below any model's step.
  v.push_back(ConfigCase("meaningless_ts", R"({"extends": ")" + kSimLin + R"(", "controller": {"ts_s": 1e-9}})",
                         {"c.json", "/controller/ts_s = 1e-09", "[0.001, 1] [s]"}));
  // plugin_path entries must be folders.
  v.push_back({"config", "plugin_path_file", [](const fs::path& dir) {
                 WriteFile(dir / "lib.so", "");
                 WriteFile(dir / "c.json", R"({"extends": ")" + kSimLin + R"(", "plugin_path": ["lib.so"]})");
                 return RunArgs(dir / "c.json", dir);
               }, {"c.json: /plugin_path/0 = \"lib.so\"", "is a file, not a folder", "expected a folder of plug-ins"}});
  v.push_back({"config", "plugin_path_missing", [](const fs::path& dir) {
                 WriteFile(dir / "c.json", R"({"extends": ")" + kSimLin + R"(", "plugin_path": ["nowhere"]})");
                 return RunArgs(dir / "c.json", dir);
               }, {"c.json: /plugin_path/0 = \"nowhere\"", "no such folder", "expected a folder of plug-ins"}});
  // --set overrides.
  v.push_back(SetCase("empty", "''", {"--set", "expected /json/pointer=value"}));
  v.push_back(SetCase("garbage", "'/controller/ts_s={{'", {"--set: /controller/ts_s", "expected a number"}));
  v.push_back(SetCase("nan", "/controller/ts_s=NaN", {"--set: /controller/ts_s", "expected a number"}));
  v.push_back(SetCase("huge", "/controller/horizon_steps=1e300", {"--set: /controller/horizon_steps", "expected an integer"}));
  v.push_back(SetCase("units", "/controller/ts_s=20", {"--set: /controller/ts_s = 20", "[0.001, 1] [s]"}));
  v.push_back(SetCase("non_utf8", "\"$(printf '/description=\\377\\376')\"", {"--set", "UTF-8"}));
  v.push_back(SetCase("bad_pointer", "'/controller/~2=1'", {"--set", "/controller/~2"}));
  // Trajectory files (core/reference).
  v.push_back(TrajectoryCase("empty", "", {"t.json", "/reference/trajectory"}));
  v.push_back(TrajectoryCase("garbage", g, {"t.json", "invalid JSON"}));
  v.push_back(TrajectoryCase("truncated", kTrajOk.substr(0, kTrajOk.size() - 20), {"t.json", "invalid JSON"}));
  v.push_back(TrajectoryCase("inf", R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [1e999, 0, 0], "right_m": [0.3, 0, 0]}, "segments": []})",
                             {"t.json", "number overflow"}));
  v.push_back(TrajectoryCase("huge", R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [0, 0, 0], "right_m": [0.3, 0, 0]},
      "segments": [{"hold": 1500000}, {"hold": 1500000}]})", {"t.json", "/segments/1/hold", "rows"}));
  v.push_back(TrajectoryCase("huge_steps", R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [0, 0, 0], "right_m": [0.3, 0, 0]},
      "segments": [{"hold": 100000000000}]})", {"t.json", "/segments/0/hold", "rows"}));
  v.push_back(TrajectoryCase("overflow", R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [0, 0, 0], "right_m": [0.3, 0, 0]},
      "segments": [{"arc": {"plane": "xy", "radius_m": 1e308, "from_deg": 0, "to_deg": 90}, "steps": 10}]})", {"t.json", "/segments/0", "finite positions"}));
  v.push_back(TrajectoryCase("units", R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [-150, -400, -50], "right_m": [150, -400, -50]}, "segments": [{"hold": 5}]})",
                             {"t.json", "/start", "within 10 m"}));
  v.push_back(TrajectoryCase("cyclic", R"({"format": "clothmpc-trajectory/1", "decimate": {"file": "t.json", "factor": 2}})",
                             {"t.json", "/decimate/file", "cyclic"}));
  v.push_back(TrajectoryCase("wrong_type", R"({"format": "clothmpc-trajectory/1", "name": 5, "start": {"left_m": [0, 0, 0], "right_m": [0.3, 0, 0]}, "segments": []})",
                             {"t.json", "/name = 5", "expected a string"}));
  v.push_back(TrajectoryCase("wrong_type_ramp", R"({"format": "clothmpc-trajectory/1", "start": {"left_m": [0, 0, 0], "right_m": [0.3, 0, 0]},
      "segments": [{"ramps": [{"axis": "x", "start": "a", "steps": 3, "delta_m": 0.1}], "steps": 5}]})", {"t.json", "/segments/0/ramps/0/start"}));
  v.push_back({"trajectory", "directory", [](const fs::path& dir) {
                 fs::create_directories(dir / "t.json");
                 WriteFile(dir / "c.json", kConfigOk);
                 return RunArgs(dir / "c.json", dir, "--set '/reference/trajectory=\"" + (dir / "t.json").string() + "\"'");
               }, {"t.json", "is a directory"}});
  v.push_back(Unreadable(TrajectoryCase("", kTrajOk, {"t.json", "Permission denied"}), "t.json"));
  v.push_back(TrajectoryCase("non_utf8", "{\"format\": \"clothmpc-trajectory/1\", \"name\": \"\xff\"}", {"t.json", "invalid JSON"}));
  v.push_back(TrajectoryFileCase("fifo", MakeFifo, {"t.json", "is a FIFO"}));
  v.push_back(TrajectoryFileCase("dev_zero", MakeZero, {"t.json", "is a character device"}));
  v.push_back(TrajectoryFileCase("too_large", [](const fs::path& p) { MakeSparse(p, kPastJson); },
                                 {"t.json", "more than the 64 MiB allowed for a trajectory file"}));
  // Recordings (core/recording): mesh.csv and meta.json of a 4 x 4 recording.
  const std::string mesh_ok = MeshHeader() + MeshRow(0, 0.1) + MeshRow(0.02, 0.1) + MeshRow(0.04, 0.1);
  v.push_back(RecordingCase("empty", "", {"mesh.csv", "no data rows"}));
  v.push_back(RecordingCase("garbage", g, {"mesh.csv"}));
  v.push_back(RecordingCase("truncated", mesh_ok.substr(0, mesh_ok.size() - 30), {"mesh.csv:4:", "columns, expected 49"}));
  std::string nan_row = "0.02,nan";
  for (int c = 1; c < 48; ++c) nan_row += ",0.1";
  v.push_back(RecordingCase("nan", MeshHeader() + MeshRow(0, 0.1) + nan_row + "\n", {"mesh.csv:3:", "finite number"}));
  v.push_back(RecordingCase("huge", MeshHeader() + MeshRow(0, 0.1) + MeshRow(0.02, 1e300), {"mesh.csv:3:", "within 10 m"}));
  v.push_back(RecordingCase("units", MeshHeader() + MeshRow(0, 150) + MeshRow(20, 150), {"mesh.csv:2:", "within 10 m"}));
  v.push_back(RecordingCase("time_units", MeshHeader() + MeshRow(0, 0.1) + MeshRow(20, 0.1) + MeshRow(40, 0.1), {"mesh.csv:3:", "expected seconds"}));
  v.push_back(RecordingCase("huge_meta", mesh_ok, {"meta.json", "/n_rows", "expected an integer in [2, 1000]"},
                            R"({"format": "clothmpc-recording/1", "n_rows": 4000000000, "n_cols": 4000000000})"));
  v.push_back(RecordingCase("meta_not_object", mesh_ok, {"meta.json", "expected a JSON object"}, "[1]"));
  v.push_back(RecordingCase("meta_non_utf8", mesh_ok, {"meta.json", "invalid JSON"}, "{\"format\": \"\xff\"}"));
  v.push_back(RecordingCase("non_utf8", "t_s,\xff\xfe\n0,1\n0.1,2\n", {"mesh.csv:1:", "columns, expected 49"}));
  v.push_back({"recording", "directory", [](const fs::path& dir) {
                 fs::create_directories(dir / "rec" / "mesh.csv");
                 WriteFile(dir / "rec" / "meta.json", kMeta);
                 return "replay " + Q(kSimLin) + " --recording " + Q(dir / "rec") + " --out " + Q(dir / "out");
               }, {"mesh.csv", "is a directory"}});
  v.push_back(Unreadable(RecordingCase("", mesh_ok, {"mesh.csv", "Permission denied"}), "rec/mesh.csv"));
  for (const auto& [name, make, says] :
       std::vector<std::tuple<std::string, std::function<void(const fs::path&)>, std::string>>{
           {"fifo", MakeFifo, "is a FIFO"},
           {"dev_zero", MakeZero, "is a character device"},
           {"too_large", [](const fs::path& p) { MakeSparse(p, kPastTable); }, "more than the 1 GiB allowed for a CSV file"}}) {
    v.push_back({"recording", name, [make = make](const fs::path& dir) {
                   fs::create_directories(dir / "rec");
                   WriteFile(dir / "rec" / "meta.json", kMeta);
                   make(dir / "rec" / "mesh.csv");
                   return "replay " + Q(kSimLin) + " --recording " + Q(dir / "rec") + " --out " + Q(dir / "out");
                 }, {"mesh.csv", says}});
  }
  v.push_back({"recording", "meta_dev_zero", [](const fs::path& dir) {
                 fs::create_directories(dir / "rec");
                 MakeZero(dir / "rec" / "meta.json");
                 return "replay " + Q(kSimLin) + " --recording " + Q(dir / "rec") + " --out " + Q(dir / "out");
               }, {"meta.json", "is a character device"}});
  // The LUT (numeric CSV, core/common/csv.cc, through model/linear_com).
  v.push_back(LutCase("empty", "", {"lut.csv", "no data rows"}));
  v.push_back(LutCase("garbage", g, {"lut.csv:1:"}));
  v.push_back(LutCase("truncated", "4,0.02,-41.8,-39.2,-91.5,-1.7,-1.3,-2.3,0.07\n4,0.01,-41", {"lut.csv:2:", "3 columns, expected 9"}));
  v.push_back(LutCase("nan", "4,0.02,nan,-39.2,-91.5,-1.7,-1.3,-2.3,0.07\n", {"lut.csv:1:", "finite number"}));
  v.push_back(LutCase("huge", "4,0.02,-1e999,-39.2,-91.5,-1.7,-1.3,-2.3,0.07\n", {"lut.csv:1:", "finite number"}));
  v.push_back(LutCase("units", "4,20,-41.8,-39.2,-91.5,-1.7,-1.3,-2.3,0.07\n", {"lut.csv", "no row for n = 4, Ts = 0.02 s"}));
  v.push_back(LutCase("non_utf8", "4,0.02,\xff\xfe,-39.2,-91.5,-1.7,-1.3,-2.3,0.07\n", {"lut.csv:1:", "expected a number"}));
  v.push_back({"lut", "directory", [](const fs::path& dir) {
                 fs::create_directories(dir / "lut.csv");
                 WriteFile(dir / "c.json", kConfigOk);
                 return RunArgs(dir / "c.json", dir, "--set '/com={\"plugin\": \"model/linear_com\", \"n_rows\": 4, \"lut_file\": \"" +
                                                         (dir / "lut.csv").string() + "\"}'");
               }, {"lut.csv", "is not a file"}});
  v.push_back(Unreadable(LutCase("", "4,0.02,-41.8,-39.2,-91.5,-1.7,-1.3,-2.3,0.07\n", {"lut.csv", "Permission denied"}), "lut.csv"));
  v.push_back({"lut", "dev_zero", [](const fs::path& dir) {
                 MakeZero(dir / "lut.csv");
                 WriteFile(dir / "c.json", kConfigOk);
                 return RunArgs(dir / "c.json", dir, "--set '/com={\"plugin\": \"model/linear_com\", \"n_rows\": 4, \"lut_file\": \"" +
                                                         (dir / "lut.csv").string() + "\"}'");
               }, {"lut.csv", "is not a file"}});
  // The data-pack import (core/recording pack_import).
  const std::string pack_ok = PackHeader() + PackRow(0, "0.1") + PackRow(1, "0.1") + PackRow(2, "0.1");
  v.push_back(PackCase("empty", "", {"4_traj1_1_mesh.csv", "empty file"}));
  v.push_back(PackCase("garbage", g, {"4_traj1_1_mesh.csv:1:", "expected the columns"}));
  v.push_back(PackCase("truncated", pack_ok.substr(0, pack_ok.size() - 30), {"4_traj1_1_mesh.csv:4:", "columns, expected 52"}));
  v.push_back(PackCase("inf", PackHeader() + PackRow(0, "0.1") + PackRow(1, "inf"), {"4_traj1_1_mesh.csv:3:", "finite number or nan"}));
  v.push_back(PackCase("huge", PackHeader() + PackRow(0, "0.1") + PackRow(1, "1e300"), {"4_traj1_1_mesh.csv:3:", "within 10 m"}));
  v.push_back(PackCase("huge_stamp", PackHeader() + "1,-9000000000000000000,0,4" + PackRow(0, "0.1").substr(PackRow(0, "0.1").find(",4,") + 2) +
                                         "2,9000000000000000000,1,4" + PackRow(0, "0.1").substr(PackRow(0, "0.1").find(",4,") + 2),
                       {"4_traj1_1_mesh.csv:2:", "stamp_ns", "non-negative"}));
  v.push_back(PackCase("units", PackHeader() + PackRow(0, "150") + PackRow(1, "150"), {"4_traj1_1_mesh.csv:2:", "within 10 m"}));
  v.push_back(PackCase("campose_nan", pack_ok, {"campose.csv:2:", "finite number"}, "rec_ns,px,py,pz,qx,qy,qz,qw\n1,nan,0,0,0,0,0,1\n"));
  v.push_back(PackCase("non_utf8", "rec_ns,\xff\xfe\n", {"4_traj1_1_mesh.csv:1:", "expected the columns"}));
  v.push_back({"pack_import", "directory", [](const fs::path& dir) {
                 // A session folder whose mesh file is a folder.
                 fs::create_directories(dir / "session" / "4_traj1_1_mesh.csv");
                 WriteFile(dir / "campose.csv", "rec_ns,px,py,pz,qx,qy,qz,qw\n1,0.5,-1.2,0.6,0,0,0,1\n");
                 return "import " + Q(dir / "session") + " --campose " + Q(dir / "campose.csv") + " --no-trim --out " + Q(dir / "out");
               }, {"4_traj1_1_mesh.csv", "is a directory"}});
  v.push_back(Unreadable(PackCase("", pack_ok, {"4_traj1_1_mesh.csv", "Permission denied"}), "4_traj1_1_mesh.csv"));
  v.push_back({"pack_import", "fifo", [](const fs::path& dir) {
                 MakeFifo(dir / "4_traj1_1_mesh.csv");
                 WriteFile(dir / "campose.csv", "rec_ns,px,py,pz,qx,qy,qz,qw\n1,0.5,-1.2,0.6,0,0,0,1\n");
                 return "import " + Q(dir / "4_traj1_1_mesh.csv") + " --campose " + Q(dir / "campose.csv") + " --no-trim --out " + Q(dir / "out");
               }, {"4_traj1_1_mesh.csv", "is a FIFO"}});
  v.push_back({"pack_import", "campose_dev_zero", [pack_ok](const fs::path& dir) {
                 WriteFile(dir / "4_traj1_1_mesh.csv", pack_ok);
                 MakeZero(dir / "campose.csv");
                 return "import " + Q(dir / "4_traj1_1_mesh.csv") + " --campose " + Q(dir / "campose.csv") + " --no-trim --out " + Q(dir / "out");
               }, {"campose.csv", "is a character device"}});
  // Sweep matrices (host/sweep/src/matrix.cc).
  const std::string m_ok = Matrix(R"([{"pointer": "/controller/horizon_steps", "values": [5, 6]}])");
  v.push_back(SweepCase("empty", "", {"m.json", "empty file"}));
  v.push_back(SweepCase("garbage", g, {"m.json", "invalid JSON"}));
  v.push_back(SweepCase("truncated", m_ok.substr(0, m_ok.size() / 2), {"m.json:1:", "invalid JSON"}));
  v.push_back(SweepCase("inf", Matrix(R"([{"pointer": "/controller/ts_s", "values": [1e999]}])"), {"m.json", "number overflow"}));
  v.push_back(SweepCase("huge", Matrix(R"([{"pointer": "/controller/horizon_steps", "values": [5]}])", R"(, "repetitions": 1000000000000)"),
                        {"m.json", "/repetitions"}));
  v.push_back(SweepCase("units", Matrix(R"([{"pointer": "/controller/ts_s", "values": [20]}])"), {"/controller/ts_s = 20", "[0.001, 1] [s]"}));
  v.push_back({"sweep", "cyclic", [](const fs::path& dir) {
                 WriteFile(dir / "a.json", R"({"extends": "b.json"})");
                 WriteFile(dir / "b.json", R"({"extends": "a.json"})");
                 WriteFile(dir / "m.json", R"({"format": "clothmpc-sweep/1", "base": "a.json", "axes": [{"pointer": "/seed", "values": [0]}]})");
                 return "sweep " + Q(dir / "m.json") + " --out " + Q(dir / "out");
               }, {"cyclic extends chain"}});
  v.push_back({"sweep", "directory", [](const fs::path& dir) {
                 fs::create_directories(dir / "m.json");
                 return "sweep " + Q(dir / "m.json") + " --out " + Q(dir / "out");
               }, {"m.json", "is a directory"}});
  v.push_back(Unreadable(SweepCase("", m_ok, {"m.json", "Permission denied"}), "m.json"));
  v.push_back(SweepCase("non_utf8", "{\"format\": \"\xff\"}", {"m.json", "invalid JSON"}));
  v.push_back({"sweep", "dev_zero", [](const fs::path& dir) {
                 MakeZero(dir / "m.json");
                 return "sweep " + Q(dir / "m.json") + " --out " + Q(dir / "out");
               }, {"m.json", "is a character device"}});
  {
    // A million points: refused from the axes alone, before one run config is resolved.
    std::string thousand = "[";
    for (int i = 0; i < 1000; ++i) thousand += (i ? ", " : "") + std::to_string(i);
    thousand += "]";
    v.push_back(SweepCase("million_points",
                          Matrix(R"([{"pointer": "/seed", "values": )" + thousand +
                                 R"(}, {"pointer": "/controller/horizon_steps", "values": )" + thousand + "}]"),
                          {"m.json: /axes = 1000 x 1000 values crossed, more than 10000 points",
                           "expected at most 10000 runs per matrix"}));
  }
  // Plug-in files (host/loader).
  v.push_back(PluginCase("empty", [](const fs::path& p) { WriteFile(p, ""); }, {"libclothmpc_solver_x.so"}));
  v.push_back(PluginCase("garbage", [g](const fs::path& p) { WriteFile(p, g); }, {"libclothmpc_solver_x.so"}));
  v.push_back(PluginCase("truncated", [](const fs::path& p) { WriteFile(p, Cut(kPlugins / "libclothmpc_solver_sqp.so", 0.3)); },
                         {"libclothmpc_solver_x.so", "truncated shared library"}));
  v.push_back(PluginCase("directory", [](const fs::path& p) { fs::create_directories(p); }, {"libclothmpc_solver_x.so"}));
  v.push_back(Unreadable(PluginCase("", [](const fs::path& p) { fs::copy_file(kPlugins / "libclothmpc_solver_sqp.so", p); },
                                    {"libclothmpc_solver_x.so", "Permission denied"}),
                         "libclothmpc_solver_x.so"));
  v.push_back(PluginCase("fifo", MakeFifo, {"libclothmpc_solver_x.so", "is a FIFO"}));
  v.push_back(PluginCase("dev_zero", MakeZero, {"libclothmpc_solver_x.so", "is a character device"}));
  v.push_back(PluginCase("too_large", [](const fs::path& p) { MakeSparse(p, kPastTable); },
                         {"libclothmpc_solver_x.so", "more than the 1 GiB allowed for a shared library"}));
  // Rosbags (core/rosbag_io, clothmpc import --rosbag).
  v.push_back(BagCase("empty", [](const fs::path& p) { WriteFile(p, ""); }, {"x.bag"}));
  v.push_back(BagCase("garbage", [g](const fs::path& p) { WriteFile(p, g); }, {"x.bag"}));
  v.push_back(BagCase("truncated", [g](const fs::path& p) { WriteFile(p, "#ROSBAG V2.0\n" + g.substr(0, 64)); }, {"x.bag"}));
  v.push_back(BagCase("directory", [](const fs::path& p) { fs::create_directories(p); }, {"x.bag", "directory"}));
  v.push_back(Unreadable(BagCase("", [](const fs::path& p) { WriteFile(p, "#ROSBAG V2.0\n"); }, {"x.bag"}), "x.bag"));
  v.push_back(BagCase("fifo", MakeFifo, {"x.bag", "is a FIFO"}));
  v.push_back(BagCase("dev_zero", MakeZero, {"x.bag", "is a character device"}));
  return v;
}

class HostileInput : public ::testing::TestWithParam<Case> {};

TEST_P(HostileInput, ExitsTwoWithOneClearLineAndWritesNothing) {
  const Case& c = GetParam();
  const fs::path dir = FreshDir("hostile_" + PrintName({c, 0}));
  const std::string args = c.make(dir);
  std::string env;
  if (c.unreadable) {
    fs::permissions(dir / c.target, fs::perms::none);
    // Root reads any file through CAP_DAC_OVERRIDE: run the command as root without it (and
    // without CAP_DAC_READ_SEARCH), so the mode bits apply as to any user.
    if (::geteuid() == 0) env = "setpriv --bounding-set -dac_override,-dac_read_search";
  }
  const CliResult r = RunCli(args, env);
  if (c.unreadable) fs::permissions(dir / c.target, fs::perms::owner_all);
  EXPECT_EQ(r.exit_code, 2) << args << "\n" << r.err;
  // One line: the message and its newline, nothing before or after.
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
  // No control bytes (a carriage return or vertical tab would break the line on a terminal).
  EXPECT_EQ(std::count_if(r.err.begin(), r.err.end(), [](char ch) { return ch != '\n' && static_cast<unsigned char>(ch) < 0x20; }), 0)
      << r.err;
  for (const std::string& n : c.names) EXPECT_THAT(r.err, HasSubstr(n)) << args;
  EXPECT_FALSE(fs::exists(dir / "out")) << "output written for " << args;
  fs::remove_all(dir);
}

INSTANTIATE_TEST_SUITE_P(Loaders, HostileInput, ::testing::ValuesIn(Cases()), PrintName);

}  // namespace
}  // namespace clothmpc::testing
