#include "clothmpc/sim_vs_real/closed_loop_index.h"

#include <algorithm>
#include <fstream>

#include "clothmpc/common/error.h"
#include "clothmpc/common/input_file.h"

namespace clothmpc::sim_vs_real {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> f;
  std::string cur;
  bool quoted = false;
  for (char c : line) {
    if (c == '"') {
      quoted = !quoted;
    } else if (c == ',' && !quoted) {
      f.push_back(cur);
      cur.clear();
    } else if (c != '\r') {
      cur += c;
    }
  }
  f.push_back(cur);
  return f;
}

}  // namespace

std::vector<ClosedLoopIndexRow> ReadClosedLoopIndex(const std::filesystem::path& file) {
  CheckInputFile(file, kMaxTableFileBytes, "the closed-loop index (a CSV file)");
  std::ifstream in(file);
  if (!in) throw InputError(file.string() + ": cannot read the closed-loop index");
  std::string line;
  std::getline(in, line);
  const std::vector<std::string> header = SplitCsv(line);
  auto find = [&](const char* name) { return static_cast<size_t>(std::find(header.begin(), header.end(), name) - header.begin()); };
  auto col = [&](const char* name) {
    const size_t c = find(name);
    if (c == header.size()) throw InputError(file.string() + ":1: no column " + name);
    return c;
  };
  const size_t cs = col("session"), ce = col("experiment"), ct = col("traj"), cts = col("Ts_s"), ch = col("Hp"), cw = col("W_V");
  const size_t ck = find("naive_KPI1_m");
  std::vector<ClosedLoopIndexRow> rows;
  int n = 1;
  while (std::getline(in, line)) {
    ++n;
    if (line.empty()) continue;
    const std::vector<std::string> f = SplitCsv(line);
    ClosedLoopIndexRow r;
    try {
      r.session = f.at(cs);
      r.experiment = f.at(ce);
      r.traj = std::stoi(f.at(ct));
      r.hp = std::stoi(f.at(ch));
      r.ts_s = std::stod(f.at(cts));
      r.w_v = std::stod(f.at(cw));
    } catch (const std::exception&) {
      throw InputError(file.string() + ":" + std::to_string(n) + ": expected session, experiment, traj, Ts_s, Hp, W_V");
    }
    if (ck < f.size() && !f[ck].empty()) {
      try {
        r.naive_kpi1_m = std::stod(f[ck]);
      } catch (const std::exception&) {
        throw InputError(file.string() + ":" + std::to_string(n) + ": naive_KPI1_m = \"" + f[ck] + "\"; expected a number in m");
      }
    }
    r.line = n;
    rows.push_back(std::move(r));
  }
  return rows;
}

}  // namespace clothmpc::sim_vs_real
