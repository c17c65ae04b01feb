#include "clothmpc/recording/pack_import.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"

namespace clothmpc::recording {
namespace fs = std::filesystem;

namespace {

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> f;
  std::stringstream in(line);
  for (std::string s; std::getline(in, s, ',');) f.push_back(s);
  return f;
}

std::string Trimmed(std::string s) {
  while (!s.empty() && (s.back() == '\r' || s.back() == ' ')) s.pop_back();
  return s;
}

// Uses the enum of branches: bit 0 transposed, bit 1 rows reversed, bit 2 columns reversed.
constexpr int kTransposed = 1, kRowsReversed = 2, kColsReversed = 4;

}  // namespace

Eigen::Isometry3d ReadCameraPose(const fs::path& campose_csv) {
  CsvOptions o;
  o.has_header = true;
  const NumericTable t = ReadNumericCsv(campose_csv, o);
  const std::vector<std::string> want{"rec_ns", "px", "py", "pz", "qx", "qy", "qz", "qw"};
  if (t.header != want) {
    throw InputError(campose_csv.string() + ":1: expected the columns rec_ns,px,py,pz,qx,qy,qz,qw");
  }
  const std::vector<double>& r = t.rows.back();  // the calibration's final average (data README)
  Eigen::Quaterniond q(r[7], r[4], r[5], r[6]);
  if (!(q.norm() > 0.5)) {
    throw InputError(campose_csv.string() + ":" + std::to_string(t.rows.size() + 1) +
                     ": quaternion of norm " + std::to_string(q.norm()) + "; expected about 1");
  }
  q.normalize();
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = q.toRotationMatrix();
  X.translation() = Eigen::Vector3d(r[1], r[2], r[3]);
  return X;
}

Recording ReadPackMesh(const fs::path& mesh_csv) {
  CheckInputFile(mesh_csv, kMaxTableFileBytes, "a data-pack mesh CSV file");
  std::ifstream in(mesh_csv);
  if (!in) throw InputError(mesh_csv.string() + ": cannot open (" + std::strerror(errno) + ")");
  std::string line;
  if (!std::getline(in, line)) throw InputError(mesh_csv.string() + ": empty file");
  const std::vector<std::string> header = Split(Trimmed(line));
  if (header.size() < 4 + 12 || header[0] != "rec_ns" || header[1] != "stamp_ns" ||
      header[2] != "seq" || header[3] != "n" || (header.size() - 4) % 3 != 0) {
    throw InputError(mesh_csv.string() + ":1: expected the columns rec_ns,stamp_ns,seq,n,x0..,y0..,z0..");
  }
  const int N = static_cast<int>(header.size() - 4) / 3;
  const int n = static_cast<int>(std::lround(std::sqrt(N)));
  if (n * n != N) {
    throw InputError(mesh_csv.string() + ":1: " + std::to_string(N) + " nodes is not a square mesh");
  }
  Recording r;
  r.grid = {n, n};
  std::vector<std::vector<double>> frames;
  long long first_stamp = 0, last_stamp = 0;
  size_t line_no = 1;
  while (std::getline(in, line)) {
    ++line_no;
    line = Trimmed(line);
    if (line.empty()) continue;
    const std::vector<std::string> f = Split(line);
    const std::string where = mesh_csv.string() + ":" + std::to_string(line_no) + ": ";
    if (f.size() != header.size()) {
      throw InputError(where + std::to_string(f.size()) + " columns, expected " +
                       std::to_string(header.size()) + " (4 + " + std::to_string(N) + " nodes x 3)");
    }
    char* end = nullptr;
    errno = 0;
    const long long stamp = std::strtoll(f[1].c_str(), &end, 10);
    // Non-negative (times since the epoch): differences of two then never overflow.
    if (f[1].empty() || *end != '\0' || errno != 0 || stamp < 0) {
      throw InputError(where + "stamp_ns = \"" + f[1].substr(0, 40) + "\"; expected a non-negative integer [ns]");
    }
    const long size = std::strtol(f[3].c_str(), &end, 10);
    if (*end != '\0' || size != n) {
      throw InputError(where + "n = " + f[3] + ", but the header has " + std::to_string(N) + " nodes (n = " + std::to_string(n) + ")");
    }
    if (!frames.empty() && stamp <= last_stamp) {
      throw InputError(where + "stamp_ns = " + f[1] + " is not after the previous sample; time must increase strictly");
    }
    if (frames.empty()) first_stamp = stamp;
    last_stamp = stamp;
    std::vector<double> values(3 * N);
    for (int c = 0; c < 3 * N; ++c) {
      const std::string& s = f[4 + c];
      values[c] = std::strtod(s.c_str(), &end);
      if (s.empty() || *end != '\0') {
        throw InputError(where + header[4 + c] + " = \"" + s + "\"; expected a number or nan");
      }
      if (std::isinf(values[c])) throw InputError(where + header[4 + c] + " = " + s + "; expected a finite number or nan");
      // Camera-frame metres: a Kinect sees no farther; larger is another unit or garbage.
      if (std::abs(values[c]) > 10.0) {
        throw InputError(where + header[4 + c] + " = " + s.substr(0, 40) + "; expected a position within 10 m of the camera [m] (or nan)");
      }
    }
    frames.push_back(std::move(values));
    r.t_s.push_back(static_cast<double>(stamp - first_stamp) * 1e-9);
  }
  if (frames.size() < 2) throw InputError(mesh_csv.string() + ": fewer than 2 frames");
  r.positions.resize(3 * N, static_cast<Eigen::Index>(frames.size()));
  for (size_t t = 0; t < frames.size(); ++t) {
    r.positions.col(static_cast<Eigen::Index>(t)) = Eigen::Map<const Eigen::VectorXd>(frames[t].data(), 3 * N);
  }
  r.meta["source"] = mesh_csv.string();
  r.meta["frame"] = "camera (raw vision order)";
  return r;
}


namespace {

// The authors' rule (update_som.cpp, ConvertVisionTrajData.m; data README): returns the branch.
int Reorder(Eigen::Ref<Eigen::VectorXd> frame, int n) {
  const int N = n * n;
  Eigen::MatrixXd X(n, n), Y(n, n), Z(n, n);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      X(i, j) = frame[j * n + i];
      Y(i, j) = frame[N + j * n + i];
      Z(i, j) = frame[2 * N + j * n + i];
    }
  }
  int branch = 0;
  const double range_all = X.maxCoeff() - X.minCoeff();
  if (X.col(0).maxCoeff() - X.col(0).minCoeff() < 0.4 * range_all) {
    X.transposeInPlace();
    Y.transposeInPlace();
    Z.transposeInPlace();
    branch |= kTransposed;
  }
  if (X(n - 1, 0) < X(0, 0)) {
    X = X.colwise().reverse().eval();
    Y = Y.colwise().reverse().eval();
    Z = Z.colwise().reverse().eval();
    branch |= kRowsReversed;
  }
  if (Y(0, n - 1) > Y(0, 0)) {
    X = X.rowwise().reverse().eval();
    Y = Y.rowwise().reverse().eval();
    Z = Z.rowwise().reverse().eval();
    branch |= kColsReversed;
  }
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      frame[j * n + i] = X(i, j);
      frame[N + j * n + i] = Y(i, j);
      frame[2 * N + j * n + i] = Z(i, j);
    }
  }
  return branch;
}

void FillNan(Eigen::Ref<Eigen::VectorXd> frame, int n) {
  const int N = n * n;
  for (int pass = 0; pass < n; ++pass) {
    bool any = false;
    for (int a = 0; a < 3; ++a) {
      for (int k = 0; k < N; ++k) {
        if (!std::isnan(frame[a * N + k])) continue;
        const int r = k / n, c = k % n;
        double sum = 0;
        int count = 0;
        for (auto [dr, dc] : {std::pair{-1, 0}, {1, 0}, {0, -1}, {0, 1}}) {
          const int rr = r + dr, cc = c + dc;
          if (rr < 0 || rr >= n || cc < 0 || cc >= n) continue;
          const double v = frame[a * N + rr * n + cc];
          if (!std::isnan(v)) {
            sum += v;
            ++count;
          }
        }
        if (count > 0) {
          frame[a * N + k] = sum / count;
        } else {
          any = true;
        }
      }
    }
    if (!any) return;
  }
}

Eigen::MatrixXd SmoothTime(const Eigen::MatrixXd& p, const std::vector<double>& kernel) {
  const int half = static_cast<int>(kernel.size() / 2);
  const Eigen::Index T = p.cols();
  Eigen::MatrixXd out = Eigen::MatrixXd::Zero(p.rows(), T);
  double norm = 0;
  for (double k : kernel) norm += k;
  for (Eigen::Index t = 0; t < T; ++t) {
    for (int j = -half; j <= half; ++j) {
      const Eigen::Index s = std::clamp<Eigen::Index>(t + j, 0, T - 1);  // edges padded by repetition
      out.col(t) += kernel[j + half] / norm * p.col(s);
    }
  }
  return out;
}

}  // namespace

bool ReorderFrame(Eigen::Ref<Eigen::VectorXd> frame, int n) {
  return Reorder(frame, n) != (kTransposed | kColsReversed);
}

Recording Process(const Recording& raw, const Eigen::Isometry3d& X_WC, const PackProcessing& s) {
  Recording r = raw;
  const int n = r.grid.n_rows;
  const int N = r.grid.num_nodes();
  nlohmann::json steps = nlohmann::json::array();
  if (s.reorder) {
    std::vector<int> branch(r.num_frames());
    std::map<int, int> count;
    for (int t = 0; t < r.num_frames(); ++t) count[branch[t] = Reorder(r.positions.col(t), n)]++;
    int usual = 0, most = -1;
    for (auto [b, c] : count) {
      if (c > most) {
        usual = b;
        most = c;
      }
    }
    int odd = 0;
    for (int b : branch) odd += b != usual;
    steps.push_back({{"step", "reorder"}, {"frames_with_another_branch", odd}});
    if (s.drop_swapped && odd > 0) {
      Recording kept = r;
      kept.t_s.clear();
      std::vector<int> keep;
      for (int t = 0; t < r.num_frames(); ++t) {
        if (branch[t] == usual) keep.push_back(t);
      }
      kept.positions.resize(3 * N, static_cast<Eigen::Index>(keep.size()));
      for (size_t i = 0; i < keep.size(); ++i) {
        kept.positions.col(static_cast<Eigen::Index>(i)) = r.positions.col(keep[i]);
        kept.t_s.push_back(r.t_s[keep[i]]);
      }
      r = std::move(kept);
      steps.push_back({{"step", "drop_swapped"}, {"dropped", odd}});
    }
  }
  if (s.nan_fill) {
    int filled = 0;
    for (int t = 0; t < r.num_frames(); ++t) {
      filled += static_cast<int>(r.positions.col(t).array().isNaN().count());
      FillNan(r.positions.col(t), n);
    }
    steps.push_back({{"step", "nan_fill"}, {"values_filled", filled}});
  }
  if (r.positions.array().isNaN().any()) {
    throw InputError(raw.meta.value("source", std::string("recording")) +
                     ": NaN positions remain (enable nan_fill, or the frame has no valid neighbours)");
  }
  if (s.transform) {
    for (int t = 0; t < r.num_frames(); ++t) {
      for (int k = 0; k < N; ++k) {
        const Eigen::Vector3d p(r.positions(k, t), r.positions(N + k, t), r.positions(2 * N + k, t));
        const Eigen::Vector3d w = X_WC * p;
        r.positions(k, t) = w.x();
        r.positions(N + k, t) = w.y();
        r.positions(2 * N + k, t) = w.z();
      }
    }
    steps.push_back({{"step", "transform"}, {"p_W", "R p_C + t (last calibration row)"}});
  }
  if (s.outliers) {
    int replaced = 0;
    for (int t = 1; t + 1 < r.num_frames(); ++t) {
      for (int k = 0; k < N; ++k) {
        const Eigen::Vector3d prev(r.positions(k, t - 1), r.positions(N + k, t - 1), r.positions(2 * N + k, t - 1));
        const Eigen::Vector3d cur(r.positions(k, t), r.positions(N + k, t), r.positions(2 * N + k, t));
        if ((cur - prev).norm() >= s.outlier_threshold_m) {
          for (int a = 0; a < 3; ++a) {
            r.positions(a * N + k, t) = 0.5 * (r.positions(a * N + k, t - 1) + r.positions(a * N + k, t + 1));
          }
          ++replaced;
        }
      }
    }
    // Frames 1..T-2 are examined (the first and last have no pair of neighbours).
    const long total = static_cast<long>(std::max(0, r.num_frames() - 2)) * N;
    steps.push_back({{"step", "outliers"}, {"threshold_m", s.outlier_threshold_m}, {"replaced", replaced},
                     {"total", total}, {"fraction", total > 0 ? static_cast<double>(replaced) / static_cast<double>(total) : 0.0}});
  }
  if (s.smoothing == "three_tap") {
    r.positions = SmoothTime(r.positions, {0.6, 1.0, 0.6});
    steps.push_back({{"step", "smoothing"}, {"kernel", "(0.6, 1, 0.6)/2.2"}});
  } else if (s.smoothing == "gaussian") {
    std::vector<double> k;
    for (int j = -5; j <= 5; ++j) k.push_back(std::exp(-j * j / (2.0 * 2.0 * 2.0)));
    r.positions = SmoothTime(r.positions, k);
    steps.push_back({{"step", "smoothing"}, {"kernel", "gaussian sigma 2 samples, +-5 taps"}});
  } else if (s.smoothing != "none") {
    throw InputError("smoothing = \"" + s.smoothing + "\"; expected one of \"three_tap\", \"gaussian\", \"none\"");
  }
  if (s.resample_ts_s > 0) {
    r = Resample(r, s.resample_ts_s, 0.0, r.t_s.back());
    steps.push_back({{"step", "resample"}, {"ts_s", s.resample_ts_s}});
  }
  if (s.resize_n > 0 && s.resize_n != n) {
    r = ToGrid(r, {s.resize_n, s.resize_n});
    steps.push_back({{"step", "resize"}, {"n", s.resize_n}, {"method", "bilinear over (row, col)"}});
  }
  if (s.trim) {
    const double dt = r.UniformStep();
    if (dt <= 0) throw InputError("trim needs uniform samples: set a resampling step (resample_ts_s)");
    const int n3 = 3 * r.grid.num_nodes(), nodes = r.grid.num_nodes();
    int first = -1, last = -1;
    for (int t = 1; t < r.num_frames(); ++t) {
      double mean = 0;
      for (int k = 0; k < nodes; ++k) {
        mean += Eigen::Vector3d(r.positions(k, t) - r.positions(k, t - 1),
                                r.positions(nodes + k, t) - r.positions(nodes + k, t - 1),
                                r.positions(2 * nodes + k, t) - r.positions(2 * nodes + k, t - 1)).norm();
      }
      mean /= nodes;
      if (mean > s.trim_threshold_m) {
        if (first < 0) first = t;
        last = t;
      }
    }
    if (first < 0) throw InputError("trim: the cloth never moves more than trim_threshold_m per sample");
    const int start = first - 1, stop = last;  // keep the last still frame before the motion
    const int kept = stop - start + 1, T = kept + 2 * s.trim_pad;
    Eigen::MatrixXd p(n3, T);
    for (int i = 0; i < T; ++i) {
      const int src = std::clamp(i - s.trim_pad, 0, kept - 1) + start;
      p.col(i) = r.positions.col(src);
    }
    r.positions = std::move(p);
    r.t_s.resize(T);
    for (int i = 0; i < T; ++i) r.t_s[i] = i * dt;
    steps.push_back({{"step", "trim"}, {"threshold_m", s.trim_threshold_m}, {"pad", s.trim_pad},
                     {"kept_from_s", start * dt}, {"kept_to_s", stop * dt}});
  }
  r.meta["processing"] = steps;
  r.meta["frame"] = s.transform ? "world" : "camera";
  return r;
}

fs::path PackTcpFileFor(const fs::path& mesh_csv) {
  const std::string name = mesh_csv.filename().string();
  const std::string suffix = "_mesh.csv";
  if (name.size() <= suffix.size() || name.compare(name.size() - suffix.size(), suffix.size(), suffix) != 0) return {};
  return mesh_csv.parent_path() / (name.substr(0, name.size() - suffix.size()) + "_tcp.csv");
}

Track ReadPackTcp(const fs::path& tcp_csv, const fs::path& mesh_csv, const Recording& processed) {
  // The mesh's first stamp: the origin of its frame times (ReadPackMesh).
  long long mesh_t0 = 0;
  {
    CheckInputFile(mesh_csv, kMaxTableFileBytes, "a data-pack mesh CSV file");
    std::ifstream in(mesh_csv);
    std::string line;
    std::getline(in, line);
    if (!std::getline(in, line)) throw InputError(mesh_csv.string() + ":2: no frames");
    const std::vector<std::string> f = Split(Trimmed(line));
    if (f.size() < 2) throw InputError(mesh_csv.string() + ":2: expected rec_ns,stamp_ns,...");
    mesh_t0 = std::strtoll(f[1].c_str(), nullptr, 10);
  }
  CsvOptions o;
  o.has_header = true;
  const NumericTable t = ReadNumericCsv(tcp_csv, o);
  const std::vector<std::string> want{"rec_ns", "stamp_ns", "seq", "px", "py", "pz", "qx", "qy", "qz", "qw"};
  if (t.header != want) throw InputError(tcp_csv.string() + ":1: expected the columns rec_ns,stamp_ns,seq,px,py,pz,qx,qy,qz,qw");
  // The frames' times after Process: a trim kept [kept_from_s, kept_to_s] and padded `pad`
  // still samples before it, so a time t of the raw frames is now t - kept_from_s + pad dt.
  const double first = processed.t_s.front(), last = processed.t_s.back();
  double shift = 0, recorded_first = first, recorded_last = last;  // the frames that are not padding
  for (const nlohmann::json& step : processed.meta.value("processing", nlohmann::json::array())) {
    if (step.value("step", "") == "trim") {
      const double from = step["kept_from_s"].get<double>(), to = step["kept_to_s"].get<double>();
      shift = -from + step["pad"].get<double>() * processed.UniformStep();
      recorded_first = from + shift, recorded_last = to + shift;
    }
  }
  std::vector<double> times;
  std::vector<Eigen::Matrix<double, 1, 7>> rows;
  double period = 0;
  for (size_t r = 0; r < t.rows.size(); ++r) {
    const std::vector<double>& v = t.rows[r];
    // stamp_ns as read (a double: sub-microsecond rounding at 1.6e18 ns, far below a TCP period)
    const double at = (v[1] - static_cast<double>(mesh_t0)) * 1e-9 + shift;
    Eigen::Matrix<double, 1, 7> pose;
    pose << v[3], v[4], v[5], v[6], v[7], v[8], v[9];
    if (!pose.allFinite()) throw InputError(tcp_csv.string() + ":" + std::to_string(r + 2) + ": a pose value is not a finite number");
    if (!times.empty() && !(at > times.back())) continue;
    if (!times.empty()) period = std::max(period, at - times.back());
    times.push_back(at);
    rows.push_back(pose);
  }
  if (times.size() < 2) throw InputError(tcp_csv.string() + ": fewer than 2 poses");
  // The recorded frames must be covered (to a TCP period or two); a trim's padding, still
  // samples outside the recorded span, gets the held first and last poses.
  if (times.front() > recorded_first + 2 * period || times.back() < recorded_last - 2 * period) {
    throw InputError(tcp_csv.string() + ": covers " + std::to_string(times.front()) + " s to " + std::to_string(times.back()) +
                     " s of " + mesh_csv.filename().string() + "'s frames, which run from " + std::to_string(recorded_first) +
                     " s to " + std::to_string(recorded_last) + " s; expected a TCP over every frame");
  }
  Track track;
  if (times.front() > first) {
    times.insert(times.begin(), first);
    rows.insert(rows.begin(), rows.front());
  }
  if (times.back() < last) {
    times.push_back(last);
    rows.push_back(rows.back());
  }
  track.t_s = times;
  track.values.resize(static_cast<Eigen::Index>(rows.size()), 7);
  for (size_t i = 0; i < rows.size(); ++i) track.values.row(static_cast<Eigen::Index>(i)) = rows[i];
  return track;
}

fs::path CameraPoseFileFor(const fs::path& mesh_csv, int n) {
  const fs::path campose = mesh_csv.parent_path() / ("n" + std::to_string(n) + "_calibration_campose.csv");
  std::error_code ec;
  if (!fs::exists(campose, ec)) {
    throw InputError(mesh_csv.string() + ": no camera pose for this " + std::to_string(n) + "x" + std::to_string(n) +
                     " mesh recording: " + campose.string() + " does not exist (the pack keeps one calibration per mesh size, "
                     "n<n>_calibration_campose.csv, beside its recordings)");
  }
  return campose;
}

bool IsPackMeshHeader(const std::string& first_line) {
  const std::vector<std::string> h = Split(Trimmed(first_line));
  if (h.size() < 4 + 3 || (h.size() - 4) % 3 != 0) return false;
  if (h[0] != "rec_ns" || h[1] != "stamp_ns" || h[2] != "seq" || h[3] != "n") return false;
  const size_t N = (h.size() - 4) / 3;
  const char* axes[] = {"x", "y", "z"};
  for (size_t a = 0; a < 3; ++a) {
    for (size_t k = 0; k < N; ++k) {
      if (h[4 + a * N + k] != axes[a] + std::to_string(k)) return false;
    }
  }
  return true;
}

namespace {

// The first line of a regular file, at most `limit` bytes (a header of a 100 x 100 mesh is
// about 200 kB); false when it cannot be read.
bool FirstLine(const fs::path& file, std::string* line, std::string* why) {
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    *why = std::string("cannot be read (") + std::strerror(errno) + ")";
    return false;
  }
  constexpr size_t kLimit = size_t{4} << 20;
  line->clear();
  for (char c; line->size() < kLimit && in.get(c) && c != '\n';) line->push_back(c);
  return true;
}

std::string ColumnsText(const std::string& line) {
  const std::vector<std::string> f = Split(Trimmed(line));
  std::string s;
  for (size_t i = 0; i < f.size() && i < 4; ++i) s += (i ? "," : "") + f[i].substr(0, 24);
  return OneLine(s + (f.size() > 4 ? ",..." : ""));
}

}  // namespace

bool IsPackMeshFile(const fs::path& file, std::string* why) {
  std::string reason, line;
  std::error_code ec;
  const fs::file_status st = fs::status(file, ec);
  bool mesh = false;
  if (ec || !fs::exists(st)) {
    reason = "does not exist";
  } else if (fs::is_directory(st)) {
    reason = "is a directory";
  } else if (!fs::is_regular_file(st)) {
    reason = "is not a regular file";  // a FIFO would block the reader
  } else if (FirstLine(file, &line, &reason)) {
    mesh = IsPackMeshHeader(line);
    if (!mesh) reason = Trimmed(line).empty() ? std::string("empty") : "columns " + ColumnsText(line);
  }
  if (why != nullptr) *why = reason;
  return mesh;
}

PackSession ScanPackSession(const fs::path& dir) {
  PackSession s;
  std::error_code ec;
  fs::directory_iterator it(dir, ec);
  if (ec) throw InputError(dir.string() + ": cannot list the folder (" + ec.message() + ")");
  std::vector<fs::path> entries;
  for (const auto& e : it) entries.push_back(e.path());
  std::sort(entries.begin(), entries.end());
  for (const fs::path& e : entries) {
    std::string why;
    if (IsPackMeshFile(e, &why)) {
      s.meshes.push_back(e);
    } else {
      s.skipped.emplace_back(e, why);
    }
  }
  return s;
}

std::string SkippedText(const PackSession& session) {
  if (session.skipped.empty()) return "";
  std::string s = "skipped " + std::to_string(session.skipped.size()) +
                  (session.skipped.size() == 1 ? " file that is not a pack mesh recording: " : " files that are not pack mesh recordings: ");
  for (size_t i = 0; i < session.skipped.size(); ++i) {
    s += (i ? ", " : "") + OneLine(session.skipped[i].first.filename().string()) + " (" + session.skipped[i].second + ")";
  }
  return s;
}

std::string PackRecordingName(const fs::path& mesh_csv) {
  std::string stem = mesh_csv.stem().string();
  if (stem.size() > 5 && stem.substr(stem.size() - 5) == "_mesh") stem.resize(stem.size() - 5);
  return stem;
}

std::optional<std::string> OutlierReport(const nlohmann::json& processing) {
  if (!processing.is_array()) return std::nullopt;
  for (const nlohmann::json& step : processing) {
    if (!step.is_object() || step.value("step", std::string()) != "outliers") continue;
    const long replaced = step.value("replaced", 0L), total = step.value("total", 0L);
    const double fraction = step.value("fraction", 0.0), threshold = step.value("threshold_m", 0.04);
    char text[512];
    std::snprintf(text, sizeof(text), "outliers: replaced %ld of %ld node samples (%.1f %%) that moved >= %g cm from the previous frame",
                  replaced, total, 100 * fraction, 100 * threshold);
    std::string line = text;
    // A few per cent are dropouts and jumps of the vision; beyond that the threshold is cutting
    // real motion: a node of a fast trajectory moves more than 4 cm in one camera frame (10 Hz).
    if (fraction > kOutlierFractionWarning) {
      std::snprintf(text, sizeof(text), "; more than %.0f %% is more than outliers: %g cm between frames is less than a fast motion "
                    "moves in one frame, so real motion was replaced; import without --outliers", 100 * kOutlierFractionWarning,
                    100 * threshold);
      line += text;
    }
    return line;
  }
  return std::nullopt;
}

}  // namespace clothmpc::recording
