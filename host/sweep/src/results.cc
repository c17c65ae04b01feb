#include "clothmpc/sweep/results.h"

#include <algorithm>
#include <cstdio>
#include <map>
#include <system_error>
#include <utility>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/error.h"
#include "io.h"

namespace clothmpc::sweep {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

std::string CsvField(const std::string& s) {
  if (s.find_first_of(",\"\n\r") == std::string::npos) return s;
  std::string q = "\"";
  for (char c : s) q += c == '"' ? std::string("\"\"") : std::string(1, c);
  return q + "\"";
}

std::string CellText(const json& v) { return v.is_string() ? v.get<std::string>() : v.dump(); }

void FlattenScalars(const json& v, const std::string& prefix, std::vector<std::pair<std::string, json>>& out) {
  for (auto it = v.begin(); it != v.end(); ++it) {
    const std::string name = prefix.empty() ? it.key() : prefix + "." + it.key();
    if (it.value().is_number()) {
      out.emplace_back(name, it.value());
    } else if (it.value().is_object()) {
      FlattenScalars(it.value(), name, out);
    }
  }
}

bool HasFailure(const Run& r) {
  std::error_code ec;
  return fs::exists(r.folder / "failed.json", ec);
}

}  // namespace

bool Finished(const Run& r) {
  std::error_code ec;
  if (!fs::is_regular_file(r.folder / "kpis.json", ec)) return false;
  // A run stopped by SIGTERM (Slurm's scancel and time limit signal every process of the job)
  // writes the steps it did with "interrupted": true: it did not finish, and the resume reruns it.
  return ReadText(r.folder / "kpis.json").find("\"interrupted\": true") == std::string::npos;
}

Counts CountRuns(const std::vector<Run>& runs) {
  Counts c;
  for (const Run& r : runs) {
    if (Finished(r)) {
      ++c.done;
    } else if (HasFailure(r)) {
      ++c.failed;
    } else {
      ++c.unfinished;
    }
  }
  return c;
}

void WriteResults(const fs::path& out, const Matrix& m, const std::vector<Run>& runs) {
  std::vector<std::string> kpi_names;
  std::vector<std::map<std::string, json>> kpis(runs.size());
  std::vector<std::string> status(runs.size(), "pending");
  for (size_t i = 0; i < runs.size(); ++i) {
    if (Finished(runs[i])) {
      try {
        std::vector<std::pair<std::string, json>> flat;
        FlattenScalars(json::parse(ReadText(runs[i].folder / "kpis.json")), "", flat);
        for (auto& [name, value] : flat) {
          if (std::find(kpi_names.begin(), kpi_names.end(), name) == kpi_names.end()) kpi_names.push_back(name);
          kpis[i][name] = value;
        }
        status[i] = "ok";
      } catch (const json::exception&) {
        status[i] = "failed";  // unreadable kpis.json: never happens with atomic writes
      }
    } else if (HasFailure(runs[i])) {
      status[i] = "failed";
    }
  }
  std::string csv = "hash";
  for (const Axis& a : m.axes) csv += "," + CsvField(a.pointer);
  csv += ",seed,status";
  for (const auto& k : kpi_names) csv += "," + CsvField(k);
  csv += "\n";
  for (size_t i = 0; i < runs.size(); ++i) {
    csv += runs[i].hash;
    for (const Axis& a : m.axes) csv += "," + CsvField(CellText(runs[i].point[a.pointer]));
    csv += "," + std::to_string(runs[i].seed) + "," + status[i];
    for (const auto& k : kpi_names) {
      const auto it = kpis[i].find(k);
      csv += "," + (it == kpis[i].end() ? std::string() : it->second.dump());
    }
    csv += "\n";
  }
  WriteFileAtomically(out / "results.csv", csv);
}

json MatrixResolved(const Matrix& m, const std::vector<Run>& runs) {
  json list = json::array();
  for (const Run& r : runs) {
    list.push_back({{"index", r.index}, {"hash", r.hash}, {"point", r.point}, {"seed", r.seed}});
  }
  return {{"format", "clothmpc-sweep-resolved/1"},
          {"matrix_file", fs::absolute(m.file).lexically_normal().string()},
          {"base", m.base.string()},
          {"matrix", m.definition},
          {"runs", list}};
}

void WriteSweepFolder(const fs::path& out, const Matrix& m, const std::vector<Run>& runs) {
  std::error_code ec;
  fs::create_directories(out / "runs", ec);
  if (ec) throw RuntimeError(out.string() + ": cannot create the sweep folder (" + ec.message() + ")");
  RemoveStaleTemporaries(out);  // a killed sweep's half-written results.csv or matrix.resolved.json
  WriteFileAtomically(out / "matrix.resolved.json", MatrixResolved(m, runs).dump(2) + "\n");
}

namespace {

// A sweep killed while starting leaves an empty runs/ and perhaps the temporary file of
// matrix.resolved.json: that folder holds nothing yet, and the same command starts afresh.
bool HoldsNothingYet(const fs::path& out) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(out, ec)) {
    const std::string name = e.path().filename().string();
    if (name == "runs" && fs::is_directory(e.path(), ec) && fs::is_empty(e.path(), ec)) continue;
    if (name.rfind(".matrix.resolved.json.tmp.", 0) == 0) continue;
    return false;
  }
  return true;
}

}  // namespace

void CheckSweepFolder(const fs::path& out, const Matrix& m, bool resume) {
  // An existing DIR is resumed when it holds the same matrix; another matrix needs --resume.
  std::error_code ec;
  const fs::path resolved_file = out / "matrix.resolved.json";
  if (!fs::exists(out, ec) || resume) return;
  if (fs::exists(resolved_file, ec)) {
    json old;
    try {
      old = json::parse(ReadText(resolved_file));
    } catch (const json::exception&) {
    }
    if (!old.is_object() || old.value("matrix", json()) != m.definition) {
      throw InputError(out.string() + ": holds a sweep of another matrix (" + resolved_file.string() +
                       "); use --resume to run this matrix into it, or another --out");
    }
  } else if (!HoldsNothingYet(out)) {
    throw InputError(out.string() +
                     ": exists and is not a sweep folder (no matrix.resolved.json); choose another --out");
  }
}

int Collect(const fs::path& out, const Matrix& m, const std::vector<Run>& runs) {
  std::error_code ec;
  if (!fs::is_regular_file(out / "matrix.resolved.json", ec)) {
    throw InputError(out.string() + ": no sweep to collect (no matrix.resolved.json); give the --out of the sweep");
  }
  json old;
  try {
    old = json::parse(ReadText(out / "matrix.resolved.json"));
  } catch (const json::exception&) {
  }
  if (!old.is_object() || old.value("matrix", json()) != m.definition) {
    // Another matrix's hashes would name none of its run folders: every run "unfinished".
    const std::string file = old.is_object() ? old.value("matrix_file", "?") : "unreadable matrix.resolved.json";
    throw InputError(out.string() + ": holds a sweep of another matrix (" + file +
                     "); collect it with the matrix it was run with");
  }
  WriteResults(out, m, runs);
  const Counts c = CountRuns(runs);
  const int total = static_cast<int>(runs.size());
  std::printf("sweep %s: %d runs: %d done, %d failed, %d unfinished\n  wrote %s/results.csv\n", m.name.c_str(),
              total, c.done, c.failed, c.unfinished, out.string().c_str());
  if (c.failed > 0) {
    std::fprintf(stderr, "sweep %s: %d of %d runs failed; see %s/runs/<hash>/failed.json\n", m.name.c_str(),
                 c.failed, total, out.string().c_str());
  }
  if (c.unfinished > 0) {
    // A run folder without kpis.json or failed.json has not run, is running, or was killed
    // from outside (e.g. by the scheduler): a new submission of the same matrix reruns it.
    std::string job = ReadText(out / "slurm" / "job_id");
    job = job.substr(0, job.find('\n'));
    const std::string where = job.empty() ? "" : " (slurm job " + job + ": squeue -j " + job + ")";
    std::fprintf(stderr, "sweep %s: %d of %d runs unfinished%s\n", m.name.c_str(), c.unfinished, total,
                 where.c_str());
  }
  return c.done == total ? 0 : 1;
}

}  // namespace clothmpc::sweep
