#include "clothmpc/recording/recording.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"
#include "clothmpc/common/json_limits.h"

namespace clothmpc::recording {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string Num(double v) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  // Shortest text that reads back the same.
  for (int p = 9; p < 17; ++p) {
    char t[32];
    std::snprintf(t, sizeof(t), "%.*g", p, v);
    if (std::strtod(t, nullptr) == v) return t;
  }
  return buf;
}

std::vector<std::string> MeshHeader(int n) {
  std::vector<std::string> h{"t_s"};
  for (const char* a : {"x", "y", "z"}) {
    for (int k = 0; k < n; ++k) h.push_back(a + std::to_string(k));
  }
  return h;
}

// Checks a table's time column: finite, strictly increasing. Line numbers count the header.
void CheckTimes(const fs::path& file, const NumericTable& t) {
  for (size_t i = 0; i < t.rows.size(); ++i) {
    if (i > 0 && !(t.rows[i][0] > t.rows[i - 1][0])) {
      throw InputError(file.string() + ":" + std::to_string(i + 2) + ": t_s = " +
                       Num(t.rows[i][0]) + " is not after the previous sample (" +
                       Num(t.rows[i - 1][0]) + "); time must increase strictly");
    }
  }
}

std::optional<Track> ReadTrack(const fs::path& file, const std::vector<std::string>& columns) {
  std::error_code ec;
  if (!fs::exists(file, ec)) return std::nullopt;
  CsvOptions o;
  o.has_header = true;
  const NumericTable t = ReadNumericCsv(file, o);
  if (t.header != columns) {
    std::string want;
    for (const std::string& c : columns) want += (want.empty() ? "" : ",") + c;
    throw InputError(file.string() + ":1: header does not match; expected " + want);
  }
  CheckTimes(file, t);
  Track track;
  track.values.resize(static_cast<Eigen::Index>(t.rows.size()), static_cast<Eigen::Index>(columns.size() - 1));
  for (size_t i = 0; i < t.rows.size(); ++i) {
    track.t_s.push_back(t.rows[i][0]);
    for (size_t c = 1; c < columns.size(); ++c) track.values(i, c - 1) = t.rows[i][c];
  }
  return track;
}

std::string TrackCsv(const std::vector<std::string>& columns, const Track& t) {
  std::ostringstream out;
  for (size_t c = 0; c < columns.size(); ++c) out << (c ? "," : "") << columns[c];
  out << "\n";
  for (size_t i = 0; i < t.t_s.size(); ++i) {
    out << Num(t.t_s[i]);
    for (Eigen::Index c = 0; c < t.values.cols(); ++c) out << "," << Num(t.values(i, c));
    out << "\n";
  }
  return out.str();
}

const std::vector<std::string> kGraspColumns{"t_s", "xL", "yL", "zL", "xR", "yR", "zR"};
const std::vector<std::string> kTcpColumns{"t_s", "x", "y", "z", "qx", "qy", "qz", "qw"};

}  // namespace

double Recording::UniformStep() const {
  if (t_s.size() < 2) return 0.0;
  const double dt = (t_s.back() - t_s.front()) / (t_s.size() - 1);
  for (size_t i = 1; i < t_s.size(); ++i) {
    if (std::abs(t_s[i] - t_s[i - 1] - dt) > std::max(1e-9, 1e-6 * dt)) return 0.0;
  }
  return dt;
}

Eigen::VectorXd Recording::State(int t) const {
  const int n3 = 3 * grid.num_nodes();
  Eigen::VectorXd x(2 * n3);
  x.head(n3) = positions.col(t);
  if (t == 0) {
    x.tail(n3).setZero();
  } else {
    x.tail(n3) = (positions.col(t) - positions.col(t - 1)) / (t_s[t] - t_s[t - 1]);
  }
  return x;
}

Recording Read(const fs::path& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) {
    throw InputError(dir.string() + ": not a recording folder (expected meta.json and mesh.csv)");
  }
  Recording r;
  const fs::path meta_file = dir / "meta.json";
  {
    if (!fs::exists(meta_file, ec)) throw InputError(meta_file.string() + ": no such file; a recording needs meta.json");
    const std::string text = ReadInputFile(meta_file, kMaxJsonFileBytes, "a JSON file");
    try {
      r.meta = ParseJsonBounded(text, meta_file.string());
    } catch (const json::exception& e) {
      throw InputError(meta_file.string() + ": invalid JSON: " + e.what());
    }
    if (!r.meta.is_object()) {
      throw InputError(meta_file.string() + ": top level is " + std::string(r.meta.type_name()) + "; expected a JSON object");
    }
  }
  auto text = [](const json& v) { return v.dump(-1, ' ', false, json::error_handler_t::replace).substr(0, 60); };
  // A mesh side of more than kMaxSide nodes is no cloth of this project (the vision delivers
  // 10 x 10): a hostile meta.json must not size a table of billions of columns.
  constexpr long long kMaxSide = 1000;
  auto meta_int = [&](const char* key) {
    if (!r.meta.contains(key) || !r.meta[key].is_number_integer() || r.meta[key].get<long long>() < 2 ||
        r.meta[key].get<long long>() > kMaxSide) {
      throw InputError(meta_file.string() + ": /" + key + " = " +
                       (r.meta.contains(key) ? text(r.meta[key]) : std::string("(missing)")) +
                       "; expected an integer in [2, " + std::to_string(kMaxSide) + "]");
    }
    return r.meta[key].get<int>();
  };
  if (!r.meta.contains("format") || r.meta["format"] != "clothmpc-recording/1") {
    throw InputError(meta_file.string() + ": /format = " + (r.meta.contains("format") ? text(r.meta["format"]) : "(missing)") +
                     "; expected \"clothmpc-recording/1\"");
  }
  if (r.meta.contains("frame") && r.meta["frame"] != "world") {
    throw InputError(meta_file.string() + ": /frame = " + text(r.meta["frame"]) + "; expected \"world\"");
  }
  r.grid = {meta_int("n_rows"), meta_int("n_cols")};
  const int n = r.grid.num_nodes();
  const fs::path mesh_file = dir / "mesh.csv";
  CsvOptions o;
  o.has_header = true;
  const NumericTable t = ReadNumericCsv(mesh_file, o);
  const std::vector<std::string> want = MeshHeader(n);
  if (t.header.size() != want.size()) {
    throw InputError(mesh_file.string() + ":1: " + std::to_string(t.header.size()) +
                     " columns, expected " + std::to_string(want.size()) + " (t_s + " +
                     std::to_string(n) + " nodes x 3 for the " + std::to_string(r.grid.n_rows) +
                     "x" + std::to_string(r.grid.n_cols) + " mesh of meta.json)");
  }
  for (size_t c = 0; c < want.size(); ++c) {
    if (t.header[c] != want[c]) {
      throw InputError(mesh_file.string() + ":1: column " + std::to_string(c + 1) + " is \"" +
                       t.header[c] + "\", expected \"" + want[c] + "\"");
    }
  }
  CheckTimes(mesh_file, t);
  r.positions.resize(3 * n, static_cast<Eigen::Index>(t.rows.size()));
  for (size_t i = 0; i < t.rows.size(); ++i) {
    r.t_s.push_back(t.rows[i][0]);
    for (int c = 0; c < 3 * n; ++c) r.positions(c, static_cast<Eigen::Index>(i)) = t.rows[i][c + 1];
  }
  if (r.num_frames() < 2) throw InputError(mesh_file.string() + ": fewer than 2 frames");
  for (int i = 0; i < r.num_frames(); ++i) {
    // A node position of a cloth in metres, not a unit error or an overflow (State() divides
    // differences by the time step).
    const double m = r.positions.col(i).cwiseAbs().maxCoeff();
    if (!(m <= 10.0)) {
      throw InputError(mesh_file.string() + ":" + std::to_string(i + 2) + ": a position of " + Num(m) +
                       " m; expected node positions within 10 m of the base [m]");
    }
  }
  // Times in seconds: a recording of a cloth moves at camera rate, never a sample per second.
  const double mean_step = (r.t_s.back() - r.t_s.front()) / (r.num_frames() - 1);
  if (!(mean_step <= 1.0)) {
    throw InputError(mesh_file.string() + ":3: t_s steps of " + Num(mean_step) + " on average; expected seconds (steps <= 1 s)");
  }
  r.grasp = ReadTrack(dir / "grasp.csv", kGraspColumns);
  r.tcp = ReadTrack(dir / "tcp.csv", kTcpColumns);
  return r;
}

void Write(const fs::path& dir, const Recording& r) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) throw RuntimeError(dir.string() + ": cannot create folder: " + ec.message());
  const int n = r.grid.num_nodes();
  std::ostringstream mesh;
  const std::vector<std::string> header = MeshHeader(n);
  for (size_t c = 0; c < header.size(); ++c) mesh << (c ? "," : "") << header[c];
  mesh << "\n";
  for (int t = 0; t < r.num_frames(); ++t) {
    mesh << Num(r.t_s[t]);
    for (int c = 0; c < 3 * n; ++c) mesh << "," << Num(r.positions(c, t));
    mesh << "\n";
  }
  WriteFileAtomically(dir / "mesh.csv", mesh.str());
  if (r.grasp) WriteFileAtomically(dir / "grasp.csv", TrackCsv(kGraspColumns, *r.grasp));
  if (r.tcp) WriteFileAtomically(dir / "tcp.csv", TrackCsv(kTcpColumns, *r.tcp));
  json meta = r.meta;
  meta["format"] = "clothmpc-recording/1";
  meta["n_rows"] = r.grid.n_rows;
  meta["n_cols"] = r.grid.n_cols;
  meta["frame"] = "world";
  meta["units"] = "m, s";
  meta["frames"] = r.num_frames();
  WriteFileAtomically(dir / "meta.json", meta.dump(2) + "\n");
}

Recording Resample(const Recording& r, double ts_s, double t_begin_s, double t_end_s) {
  if (!(ts_s > 0) || r.t_s.size() < 2 || !(t_end_s >= t_begin_s)) {
    throw InputError("resampling needs a step > 0, at least 2 frames and an end after the start");
  }
  Recording out = r;
  const int T = static_cast<int>(std::floor((t_end_s - t_begin_s) / ts_s + 1e-9)) + 1;
  out.positions.resize(r.positions.rows(), T);
  out.t_s.assign(static_cast<size_t>(T), 0.0);
  size_t seg = 0;
  for (int i = 0; i < T; ++i) {
    const double t = t_begin_s + i * ts_s;
    while (seg + 2 < r.t_s.size() && r.t_s[seg + 1] < t) ++seg;
    const double a = std::clamp((t - r.t_s[seg]) / (r.t_s[seg + 1] - r.t_s[seg]), 0.0, 1.0);
    out.positions.col(i) = (1 - a) * r.positions.col(static_cast<Eigen::Index>(seg)) +
                           a * r.positions.col(static_cast<Eigen::Index>(seg + 1));
    out.t_s[static_cast<size_t>(i)] = t;
  }
  return out;
}

Recording ToGrid(const Recording& r, const mesh::Grid& to) {
  if (r.grid == to) return r;
  Recording out = r;
  out.grid = to;
  const int nf = r.grid.num_nodes(), nt = to.num_nodes();
  out.positions.resize(3 * nt, r.num_frames());
  Eigen::VectorXd state(6 * nf);
  for (int t = 0; t < r.num_frames(); ++t) {
    state.head(3 * nf) = r.positions.col(t);
    state.tail(3 * nf).setZero();
    out.positions.col(t) = mesh::ToGrid(state, r.grid, to).head(3 * nt);
  }
  return out;
}

}  // namespace clothmpc::recording
