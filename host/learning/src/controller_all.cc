// `clothmpc learn controller --all`: every config of a folder, and the report beside the authors'
// LearntCtrl_Data.csv with the ranking check (docs/method.md §4.3).
#include "controller_problem.h"
#include "clothmpc/learning/controller.h"


#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <iostream>
#include <map>
#include <mutex>
#include <random>
#include <sstream>
#include <thread>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/learn/controller_weights.h"
#include "clothmpc/learn/reps.h"
#include "clothmpc/learn/thread_pool.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/child_process.h"
#include "util.h"

extern char** environ;

namespace clothmpc::learning {
namespace tuning {
namespace {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// --all: every config of a folder, and the report beside the authors' LearntCtrl_Data.csv.
// ---------------------------------------------------------------------------------------------

struct AuthorsRow {
  bool found = false;
  Eigen::Vector3d q, r;
  double kpi1_mm = NAN, tau_over_ts = NAN;
  int epochs = 0;
};

// The authors' row of a result: Exps 3 (REPS) or 5 (greedy), LIN, deterministic, same
// trajectory, Ts, Hp, Du, Qa, reward (fRw 1 = RwdE, 3 = RwdET) and structure (Wgh).
AuthorsRow FindAuthorsRow(const NumericTable& t, const json& res) {
  AuthorsRow a;
  auto col = [&](const char* name) {
    const auto it = std::find(t.header.begin(), t.header.end(), name);
    if (it == t.header.end()) throw InputError(std::string("LearntCtrl_Data.csv: no column ") + name);
    return static_cast<size_t>(it - t.header.begin());
  };
  const int exps = res["learner"] == "greedy" ? 5 : 3;
  const int wgh = res["structure"] == "W1" ? 1 : res["structure"] == "W2" ? 2 : 3;
  for (const std::vector<double>& row : t.rows) {
    const bool match = row[col("Exps")] == exps && row[col("Sim")] == 0 && row[col("NTraj")] == res["trajectory"].get<int>() &&
                       std::abs(row[col("Ts")] - res["ts_s"].get<double>()) < 1e-9 && row[col("Hp")] == res["horizon_steps"].get<int>() &&
                       row[col("Du")] == (res["penalty"] == "du" ? 1 : 0) && row[col("Qa")] == (res["q_mode"] == "adaptive" ? 1 : 0) &&
                       row[col("fRw")] == (res["reward"] == "RwdET" ? 3 : 1) && row[col("Wgh")] == wgh && row[col("sD")] == 0;
    if (!match) continue;
    a.found = true;
    a.q = Eigen::Vector3d(row[col("Qx")], row[col("Qy")], row[col("Qz")]);
    a.r = Eigen::Vector3d(row[col("Rx")], row[col("Ry")], row[col("Rz")]);
    a.kpi1_mm = row[col("RMSE")];
    a.tau_over_ts = row[col("TOV")];
    a.epochs = static_cast<int>(row[col("nEps")]);
  }
  return a;
}

std::string Triple(const json& a) {
  return Num(a[0].get<double>(), "%.3f") + ", " + Num(a[1].get<double>(), "%.3f") + ", " + Num(a[2].get<double>(), "%.3f");
}
std::string Triple(const Eigen::Vector3d& a) { return Triple(AxisJson(a)); }

std::string Variant(const json& res) {
  return std::string(res["q_mode"] == "adaptive" ? "Qa" : "Qk") + "_" + (res["penalty"] == "du" ? "Du" : "u");
}

// The authors' ranking (docs/method.md §4.3): within every structure × reward group, constant Q
// with Δu is best, adaptive Q worse than constant, adaptive Q with u worst.
struct Ranking {
  int groups = 0, qk_du_best = 0, qa_worse = 0, qa_u_worst = 0;
};

Ranking Rank(const std::map<std::string, std::map<std::string, double>>& groups) {
  Ranking r;
  for (const auto& [name, v] : groups) {
    if (v.size() != 4) continue;
    ++r.groups;
    double best = 1e300, worst = -1e300;
    std::string best_v, worst_v;
    for (const auto& [variant, kpi] : v) {
      if (kpi < best) best = kpi, best_v = variant;
      if (kpi > worst) worst = kpi, worst_v = variant;
    }
    r.qk_du_best += best_v == "Qk_Du";
    r.qa_u_worst += worst_v == "Qa_u";
    r.qa_worse += std::min(v.at("Qa_u"), v.at("Qa_Du")) > std::max(v.at("Qk_u"), v.at("Qk_Du"));
  }
  return r;
}

// The configs of FOLDER (*.json but base*.json), sorted.
std::vector<fs::path> ConfigFiles(const fs::path& folder) {
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) throw InputError(folder.string() + ": no such folder of learn-controller configs");
  std::vector<fs::path> files;
  for (const fs::directory_entry& e : fs::directory_iterator(folder)) {
    if (e.path().extension() == ".json" && e.path().stem().string().rfind("base", 0) != 0) files.push_back(e.path());
  }
  std::sort(files.begin(), files.end());
  if (files.empty()) throw InputError(folder.string() + ": no *.json learn-controller configs (base*.json are skipped)");
  return files;
}

// The learned configs' result.json and their files; the ones that failed, with why.
struct Learned {
  std::vector<json> results;
  std::vector<fs::path> files;
  std::vector<std::string> failures;
  double wall_s = 0;
};

Learned LearnEvery(const std::vector<CtrlProblem>& problems, const std::vector<fs::path>& files, int threads, bool quiet) {
  Learned l;
  const Clock::time_point t0 = Clock::now();
  for (size_t i = 0; i < problems.size(); ++i) {
    if (!quiet) std::fprintf(stderr, "[%zu/%zu] %s\n", i + 1, problems.size(), problems[i].config_path.c_str());
    // One config that cannot be learned does not stop the others; it is listed in the report.
    try {
      l.results.push_back(LearnOne(problems[i], threads, quiet));
      l.files.push_back(files[i]);
    } catch (const RuntimeError& e) {
      l.failures.push_back(files[i].stem().string() + ": " + e.what());
      std::fprintf(stderr, "%s: failed: %s\n", files[i].c_str(), e.what());
    }
  }
  l.wall_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return l;
}

// One learned config's line of report.csv and report.md beside the authors' row; its KPI1 (and
// the authors') into the ranking groups.
void ReportRow(std::ostream& csv, std::ostream& md, const json& r, const AuthorsRow& a, const std::string& name,
               std::map<std::string, std::map<std::string, double>>& ours,
               std::map<std::string, std::map<std::string, double>>& theirs) {
  csv << name << "," << r["learner"].get<std::string>() << "," << r["structure"].get<std::string>() << ","
      << r["reward"].get<std::string>() << "," << r["q_mode"].get<std::string>() << "," << r["penalty"].get<std::string>() << ","
      << Num(r["ts_s"].get<double>(), "%.10g") << "," << r["horizon_steps"].get<int>() << "," << r["epochs"].get<int>() << ","
      << r["rollouts"].get<long>();
  for (int k = 0; k < 3; ++k) csv << "," << Num(r["q"][k].get<double>());
  for (int k = 0; k < 3; ++k) csv << "," << Num(r["r"][k].get<double>());
  csv << "," << Num(r["kpi1_mm"].get<double>()) << "," << Num(r["tau_over_ts"].get<double>());
  if (a.found) {
    csv << "," << a.epochs;
    for (int k = 0; k < 3; ++k) csv << "," << Num(a.q[k]);
    for (int k = 0; k < 3; ++k) csv << "," << Num(a.r[k]);
    csv << "," << Num(a.kpi1_mm) << "," << Num(a.tau_over_ts) << "\n";
  } else {
    csv << ",,,,,,,,,\n";
  }
  md << "| " << name << " | " << r["epochs"].get<int>() << " | " << Triple(r["q"]) << " | " << Triple(r["r"]) << " | "
     << Num(r["kpi1_mm"].get<double>(), "%.4f") << " | " << Num(r["tau_over_ts"].get<double>(), "%.3f") << " | ";
  if (a.found) {
    md << a.epochs << " | " << Triple(a.q) << " | " << Triple(a.r) << " | " << Num(a.kpi1_mm, "%.4f") << " | "
       << Num(a.tau_over_ts, "%.3f") << " |\n";
  } else {
    md << "| | | | |\n";
  }
  const std::string group = r["structure"].get<std::string>() + "_" + r["reward"].get<std::string>();
  ours[group][Variant(r)] = r["kpi1_mm"].get<double>();
  if (a.found) theirs[group][Variant(r)] = a.kpi1_mm;
}

// The ranking check of docs/method.md §4.3, ours beside the authors'.
void ReportRanking(std::ostream& md, const std::map<std::string, std::map<std::string, double>>& ours,
                   const std::map<std::string, std::map<std::string, double>>& theirs) {
  const Ranking ro = Rank(ours), ra = Rank(theirs);
  if (ro.groups > 0) {
    md << "\n## Ranking (docs/method.md §4.3: \"Qk + Δu is best in every group, and Qa is worst\")\n\n"
       << "Groups of four (Qk/Qa × u/Δu) per structure and reward.\n\n"
       << "| claim | ours | authors' |\n|---|---|---|\n"
       << "| constant Q with Δu has the lowest KPI1 | " << ro.qk_du_best << " of " << ro.groups << " | " << ra.qk_du_best << " of "
       << ra.groups << " |\n"
       << "| both adaptive-Q variants are worse than both constant-Q ones | " << ro.qa_worse << " of " << ro.groups << " | "
       << ra.qa_worse << " of " << ra.groups << " |\n"
       << "| adaptive Q with u is the worst | " << ro.qa_u_worst << " of " << ro.groups << " | " << ra.qa_u_worst << " of "
       << ra.groups << " |\n";
  }
}

}  // namespace

int LearnAll(const fs::path& folder, const std::vector<std::string>& sets, const std::string& out_flag, int threads,
             bool quiet) {
  const std::vector<fs::path> files = ConfigFiles(folder);
  const fs::path out = !out_flag.empty() ? fs::path(out_flag) : fs::path("runs") / ("learn_ctrl_" + folder.filename().string());
  // Every config is checked before the first rollout.
  std::vector<CtrlProblem> problems;
  for (const fs::path& f : files) problems.push_back(LoadCtrlProblem(f, sets, (out / f.stem()).string()));
  const Learned learned = LearnEvery(problems, files, threads, quiet);
  const double wall_s = learned.wall_s;

  const fs::path data = DataDir();
  const fs::path authors_file = data / "model" / "LearntCtrl_Data.csv";
  NumericTable authors;
  std::error_code ec;
  const bool have_authors = !data.empty() && fs::is_regular_file(authors_file, ec);
  if (have_authors) {
    CsvOptions co;
    co.has_header = true;
    authors = ReadNumericCsv(authors_file, co);
  }
  std::ostringstream csv, md;
  csv << "config,learner,structure,reward,q_mode,penalty,ts_s,horizon_steps,epochs,rollouts,qx,qy,qz,rx,ry,rz,kpi1_mm,tau_over_ts,"
         "authors_epochs,authors_qx,authors_qy,authors_qz,authors_rx,authors_ry,authors_rz,authors_kpi1_mm,authors_tau_over_ts\n";
  md << "# Learned controller weights vs the authors' (clothmpc learn controller --all " << folder.string() << ")\n\n"
     << "Rollouts: closed-loop runs of each config's experiment; KPI1 is that of the learned weights re-simulated "
     << "(final_run/). Authors: `LearntCtrl_Data.csv` of the data pack"
     << (have_authors ? "" : " (not found: $CLOTHMPC_DATA or ../shared/data; the authors' columns are empty)")
     << ". Learning took " << Num(wall_s, "%.0f") << " s with -j " << threads << ".\n\n"
     << "| config | epochs | Q (x, y, z) | R (x, y, z) | KPI1 mm | τ̄/Ts | authors' epochs | authors' Q | authors' R | authors' KPI1 mm | authors' τ̄/Ts |\n"
     << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  std::map<std::string, std::map<std::string, double>> ours, theirs;
  for (size_t i = 0; i < learned.results.size(); ++i) {
    const json& r = learned.results[i];
    const AuthorsRow a = have_authors ? FindAuthorsRow(authors, r) : AuthorsRow{};
    ReportRow(csv, md, r, a, learned.files[i].stem().string(), ours, theirs);
  }
  ReportRanking(md, ours, theirs);
  const std::vector<std::string>& failures = learned.failures;
  if (!failures.empty()) {
    md << "\n## Failed\n\n";
    for (const std::string& f : failures) md << "- " << f << "\n";
  }
  fs::create_directories(out, ec);
  WriteFileAtomically(out / "report.csv", csv.str());
  WriteFileAtomically(out / "report.md", md.str());
  if (!quiet) std::cerr << md.str();
  std::fprintf(stderr, "wrote %s and %s\n", (out / "report.md").c_str(), (out / "report.csv").c_str());
  return failures.empty() ? 0 : 1;
}

}  // namespace tuning

int LearnControllerAll(const std::filesystem::path& folder, const std::vector<std::string>& sets,
                       const std::string& out_flag, int threads, bool quiet) {
  return tuning::LearnAll(folder, sets, out_flag, threads, quiet);
}

void LearnController(const std::filesystem::path& config, const std::vector<std::string>& sets,
                     const std::string& out_flag, int threads, bool quiet) {
  tuning::LearnOne(tuning::LoadCtrlProblem(config, sets, out_flag), threads, quiet);
}

}  // namespace clothmpc::learning
