// `clothmpc learn model --all`: the whole LUT, and its report against the authors' LUT on the
// validation session valid_2021_05_27.
#include "model_problem.h"
#include "util.h"
#include "clothmpc/learning/model.h"

#include <chrono>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>
#include <nlohmann/json.hpp>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/common/csv.h"
#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/config/config.h"
#include "clothmpc/config/schema.h"
#include "clothmpc/learn/nlopt_learner.h"
#include "clothmpc/learn/reps.h"
#include "clothmpc/loader/components.h"
#include "clothmpc/recording/pack_import.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "clothmpc/runner/horizon.h"
#include "clothmpc/runner/replay.h"

namespace clothmpc::learning {
namespace identification {
namespace {

using Clock = std::chrono::steady_clock;

// ---------------------------------------------------------------------------------------------
// --all: the whole LUT and the report against the authors' LUT on valid_2021_05_27.
// ---------------------------------------------------------------------------------------------

struct LutRow {
  int n;
  double ts;
  Eigen::VectorXd theta;  // 7 physical values
};

std::vector<LutRow> ReadLut(const fs::path& file) {
  std::vector<LutRow> rows;
  for (const auto& r : ReadNumericCsv(file, {false, 9, false}).rows) {
    rows.push_back({static_cast<int>(r[0]), r[1], Eigen::Map<const Eigen::VectorXd>(r.data() + 2, 7)});
  }
  return rows;
}

// One LUT row replayed on one validation recording: the model's lower-corner RMSE and the
// no-model baseline's on the same frames (runner::ReplayResult).
struct ValidationFit {
  double rmse_m = 0, baseline_rmse_m = 0, skill = 0;
};

ValidationFit ValidationReplay(const loader::Registry& registry, int n, double ts, const Eigen::VectorXd& theta,
                               const recording::Recording& rec) {
  const json entry = {{"plugin", "model/linear_com"}, {"n_rows", n}, {"n_cols", n}, {"local_frame", false},
                      {"stiffness_n_per_m", {theta[0], theta[1], theta[2]}},
                      {"damping_n_s_per_m", {theta[3], theta[4], theta[5]}}, {"delta_l0z_m", theta[6]}};
  auto model = loader::Create<loader::ModelComponent>(registry, CLOTHMPC_KIND_MODEL, entry, {{"ts_s", ts}});
  const runner::ReplayResult r = runner::Replay(*model, rec);
  return {r.lower_corner_rmse_m, r.rigid_lower_corner_rmse_m, r.skill_vs_rigid};
}

// The θ of a finished row folder (lut_row.csv: n, Ts, 7 values); false when not finished.
bool ReadFinishedRow(const fs::path& dir, Eigen::VectorXd* theta) {
  std::error_code ec;
  if (!fs::is_regular_file(dir / "result.json", ec) || !fs::is_regular_file(dir / "lut_row.csv", ec)) return false;
  const std::vector<LutRow> rows = ReadLut(dir / "lut_row.csv");
  if (rows.size() != 1) return false;
  *theta = rows[0].theta;
  return true;
}

// The rows to learn and what they are validated on, each checked before anything runs.
struct LutPlan {
  fs::path out;
  std::vector<Problem> problems;  // n 4, 7 x Ts 10, 15, 20, 25 ms
  std::vector<LutRow> theirs;     // the authors' LUT
  std::vector<fs::path> valid_files;
  std::vector<std::string> names;  // of the validation recordings
};

LutPlan LoadLutPlan(const std::vector<std::string>& sets, const std::string& out_flag) {
  LutPlan plan;
  plan.out = out_flag.empty() ? fs::path("runs/learn_lut") : fs::path(out_flag);
  const fs::path data = DataDir();
  if (data.empty()) throw InputError("learn model --all: the authors' data pack is not found ($CLOTHMPC_DATA, else ../shared/data next to the project)");
  const fs::path valid_dir = data / "cloth_id" / "valid_2021_05_27";
  const fs::path authors_lut = data / "model" / "ThetaMdl_LUT.csv";
  // Validate every row's config and the validation data before anything runs.
  for (int n : {4, 7}) {
    for (int ts : {10, 15, 20, 25}) {
      const fs::path config = ProjectDir() / "configs" / "learn" / ("linear_com_n" + std::to_string(n) + "_ts" + std::to_string(ts) + ".json");
      plan.problems.push_back(LoadProblem(config, sets, (plan.out / ("n" + std::to_string(n) + "_ts" + std::to_string(ts))).string()));
    }
  }
  plan.theirs = ReadLut(authors_lut);
  // The session's mesh recordings by content (the campose and joints files are not).
  std::error_code ec;
  if (!fs::is_directory(valid_dir, ec)) throw InputError(valid_dir.string() + ": the validation session is not in the data pack");
  plan.valid_files = recording::ScanPackSession(valid_dir).meshes;
  if (plan.valid_files.empty()) throw InputError(valid_dir.string() + ": no pack mesh recordings (first line rec_ns,stamp_ns,seq,n,x0,..)");
  for (const fs::path& f : plan.valid_files) plan.names.push_back(recording::PackRecordingName(f));
  return plan;
}

// Our LUT rows: learned now, or (--report) read from the row folders finished so far.
struct LearnedRows {
  std::vector<LutRow> ours;
  std::vector<bool> finished;
  long pending = 0;
  double learn_s = 0;
};

LearnedRows LearnRows(const LutPlan& plan, int threads, bool quiet, bool report_only) {
  LearnedRows rows;
  const Clock::time_point t0 = Clock::now();
  for (const Problem& p : plan.problems) {
    if (report_only) {
      // --report: the rows learned so far (a long --all may still be running elsewhere).
      Eigen::VectorXd theta;
      rows.finished.push_back(ReadFinishedRow(p.out, &theta));
      rows.ours.push_back({p.n, p.ts_s, rows.finished.back() ? theta : Eigen::VectorXd::Constant(7, NAN)});
      continue;
    }
    const Outcome o = Learn(p, threads, quiet);
    rows.ours.push_back({p.n, p.ts_s, o.theta});
    rows.finished.push_back(true);
  }
  rows.pending = std::count(rows.finished.begin(), rows.finished.end(), false);
  rows.learn_s = std::chrono::duration<double>(Clock::now() - t0).count();
  return rows;
}

// ThetaMdl_LUT.csv: the rows learned (n, Ts, θ), the format of the data pack's.
void WriteLearnedLut(const fs::path& out, const std::vector<LutRow>& ours) {
  std::string lut;
  for (const LutRow& r : ours) {
    if (!r.theta.allFinite()) continue;  // pending (--report)
    lut += std::to_string(r.n) + "," + Num(r.ts, "%.10g");
    for (Eigen::Index i = 0; i < 7; ++i) lut += "," + Num(r.theta[i]);
    lut += "\n";
  }
  std::error_code made;
  fs::create_directories(out, made);  // --report on a fresh DIR: no row folder has made it yet
  WriteFileAtomically(out / "ThetaMdl_LUT.csv", lut);
}

// The report under construction: report.csv, report.md and the table against the no-model
// baseline (vs), with the paper figure's two values.
struct LutReport {
  std::ostringstream csv, md, vs;
  double paper_ours = 0, paper_theirs = 0;
};

void ReportHeads(LutReport& r, const LutPlan& plan, const LearnedRows& rows, int threads, bool report_only) {
  r.csv << "n,ts_s,who,kx,ky,kz,bx,by,bz,dl0z,train_reward_cm2";
  for (const std::string& name : plan.names) r.csv << ",rmse_" << name << "_m";
  r.csv << ",rmse_mean_traj8_9_m,rmse_mean_all_m";
  for (const std::string& name : plan.names) r.csv << ",baseline_rmse_" << name << "_m";
  for (const std::string& name : plan.names) r.csv << ",skill_" << name;
  r.csv << ",baseline_rmse_mean_all_m,skill_mean_all,beats_baseline,recordings\n";
  r.md << "# Learned LUT vs the authors' (clothmpc learn model --all)\n\n"
       << "Training: train_2021_06_23 (configs/learn/*.json); validation: every recording of valid_2021_05_27\n"
       << "(vision 10 x 10, three-tap recipe, resampled to Ts), open loop from frame 0 at rest.\n"
       << "RMSE = open-loop lower-corner RMSE [cm]; reward = mean row-weighted training reward [cm²].\n"
       << "Baseline = the no-model baseline on the same frames (each lower corner moves rigidly with its\n"
       << "recorded upper corner from frame 0's offset); skill = 1 − RMSE / baseline RMSE (> 0: the row\n"
       << "beats the baseline), \"skill all\" the mean over the recordings and on how many it beats it.\n"
       << (report_only ? std::string("Report of the rows learned so far (--report); ") + std::to_string(rows.pending) +
                             " of 8 pending (resume them with clothmpc learn model --all).\n\n"
                       : "Learning took " + Num(rows.learn_s, "%.0f") + " s with -j " + std::to_string(threads) + ".\n\n")
       << "| n | Ts ms | who | kx | ky | kz | bx | by | bz | Δl0z m | train reward | RMSE traj 8–9 | RMSE all | baseline all | skill all |\n"
       << "|---|---|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  r.vs << "| n | Ts ms | who";
  for (const std::string& name : plan.names) r.vs << " | " << name;
  r.vs << " | all |\n|---|---|---";
  for (size_t j = 0; j <= plan.names.size(); ++j) r.vs << "|---";
  r.vs << "|\n";
}

// A skill cell: signed, ✗ when the row does not beat the baseline on that recording.
std::string SkillCell(double skill) { return Num(skill, "%+.2f") + (skill > 0 ? "" : " ✗"); }

// One LUT row (ours or the authors', `who`) replayed on every validation recording of its Ts:
// its line of report.csv, report.md and the baseline table (the baseline's own line first, once
// per (n, Ts): both rows replay the same frames).
void ReportRow(LutReport& r, const LutPlan& plan, const loader::Registry& registry, const Problem& p, Rollouts& train,
               const Eigen::VectorXd& theta, bool ours, const std::vector<recording::Recording>& valid, bool& baseline_written) {
  const int ts_ms = static_cast<int>(std::lround(p.ts_s * 1e3));
  const double train_reward = train.Reward(theta.cwiseQuotient(p.scale), 0);
  double sum89 = 0, sum_all = 0, sum_baseline = 0, sum_skill = 0;
  int c89 = 0, beats = 0;
  std::vector<ValidationFit> fits;
  r.csv << p.n << "," << p.ts_s << "," << (ours ? "clothmpc" : "authors");
  for (Eigen::Index i = 0; i < 7; ++i) r.csv << "," << Num(theta[i]);
  r.csv << "," << Num(train_reward);
  for (size_t j = 0; j < plan.valid_files.size(); ++j) {
    fits.push_back(ValidationReplay(registry, p.n, p.ts_s, theta, valid[j]));
    const double e = fits.back().rmse_m;
    r.csv << "," << Num(e, "%.6g");
    sum_all += e;
    sum_baseline += fits.back().baseline_rmse_m;
    sum_skill += fits.back().skill;
    beats += fits.back().skill > 0;
    if (plan.names[j].find("_traj8_") != std::string::npos || plan.names[j].find("_traj9_") != std::string::npos) sum89 += e, ++c89;
  }
  const size_t recordings = plan.valid_files.size();
  const double count = static_cast<double>(recordings);
  const double m89 = c89 ? sum89 / c89 : NAN, mall = sum_all / count, mbase = sum_baseline / count, mskill = sum_skill / count;
  r.csv << "," << Num(m89, "%.6g") << "," << Num(mall, "%.6g");
  for (const ValidationFit& f : fits) r.csv << "," << Num(f.baseline_rmse_m, "%.6g");
  for (const ValidationFit& f : fits) r.csv << "," << Num(f.skill, "%.6g");
  r.csv << "," << Num(mbase, "%.6g") << "," << Num(mskill, "%.6g") << "," << beats << "," << recordings << "\n";
  r.md << "| " << p.n << " | " << ts_ms << " | " << (ours ? "**clothmpc**" : "authors");
  for (Eigen::Index i = 0; i < 7; ++i) r.md << " | " << Num(theta[i], i == 6 ? "%.4f" : "%.4g");
  r.md << " | " << Num(train_reward, "%.3f") << " | " << Num(100 * m89, "%.2f") << " | " << Num(100 * mall, "%.2f") << " | "
       << Num(100 * mbase, "%.2f") << " | " << SkillCell(mskill) << " (" << beats << "/" << recordings << ") |\n";
  if (!baseline_written) {
    r.vs << "| " << p.n << " | " << ts_ms << " | baseline RMSE cm";
    for (const ValidationFit& f : fits) r.vs << " | " << Num(100 * f.baseline_rmse_m, "%.2f");
    r.vs << " | " << Num(100 * mbase, "%.2f") << " (mean) |\n";
    baseline_written = true;
  }
  r.vs << "| " << p.n << " | " << ts_ms << " | " << (ours ? "**clothmpc** skill" : "authors skill");
  for (const ValidationFit& f : fits) r.vs << " | " << SkillCell(f.skill);
  r.vs << " | " << SkillCell(mskill) << " (mean), beats " << beats << "/" << recordings << " |\n";
}

// The paper's figure (Fig. learn_model_evo): traj 8 trial 1 at 15 ms, Gaussian recipe; the RMSE
// of θ there (0 when the session lacks that recording).
double PaperFigureRmse(const LutPlan& plan, const loader::Registry& registry, const Problem& p, const Eigen::VectorXd& theta) {
  double rmse = 0;
  for (const fs::path& f : plan.valid_files) {
    if (f.filename().string() != "n10_traj8_1_mesh.csv") continue;
    recording::PackProcessing g;
    g.resample_ts_s = p.ts_s;
    g.smoothing = "gaussian";
    const recording::Recording raw = recording::ReadPackMesh(f);
    const recording::Recording rec = recording::Process(raw, recording::ReadCameraPose(recording::CameraPoseFileFor(f, raw.grid.n_rows)), g);
    rmse = ValidationReplay(registry, p.n, p.ts_s, theta, rec).rmse_m;
  }
  return rmse;
}

// Every validation recording of 2021-05-27 (vision 10 x 10), imported with the three-tap recipe
// at Ts.
std::vector<recording::Recording> ValidationRecordings(const LutPlan& plan, double ts_s) {
  std::vector<recording::Recording> valid;
  recording::PackProcessing steps;
  steps.resample_ts_s = ts_s;
  for (const fs::path& f : plan.valid_files) {
    const recording::Recording raw = recording::ReadPackMesh(f);
    valid.push_back(recording::Process(raw, recording::ReadCameraPose(recording::CameraPoseFileFor(f, raw.grid.n_rows)), steps));
  }
  return valid;
}

// Validation: every recording of 2021-05-27, replayed with both LUT rows (10 -> 4 nested,
// 10 -> 7 bilinear) at each Ts.
void ReportRows(LutReport& r, const LutPlan& plan, const LearnedRows& rows) {
  loader::Registry registry;
  registry.Scan(loader::SearchPath());
  std::map<int, std::vector<recording::Recording>> valid_by_ts;
  for (size_t k = 0; k < plan.problems.size(); ++k) {
    const Problem& p = plan.problems[k];
    const int ts_ms = static_cast<int>(std::lround(p.ts_s * 1e3));
    if (!valid_by_ts.count(ts_ms)) valid_by_ts[ts_ms] = ValidationRecordings(plan, p.ts_s);
    const LutRow* authors = nullptr;
    for (const LutRow& row : plan.theirs) {
      if (row.n == p.n && std::abs(row.ts - p.ts_s) < 1e-9) authors = &row;
    }
    Rollouts train(p, 1);
    bool baseline_written = false;
    for (int who = 0; who < 2; ++who) {
      if (who == 1 && authors == nullptr) continue;
      if (who == 0 && !rows.finished[k]) {
        r.md << "| " << p.n << " | " << ts_ms << " | **clothmpc** | pending ||||||||||||\n";
        continue;
      }
      const Eigen::VectorXd theta = who == 0 ? rows.ours[k].theta : authors->theta;
      ReportRow(r, plan, registry, p, train, theta, who == 0, valid_by_ts[ts_ms], baseline_written);
      if (p.n == 4 && ts_ms == 15) (who == 0 ? r.paper_ours : r.paper_theirs) = PaperFigureRmse(plan, registry, p, theta);
    }
  }
}

}  // namespace

int LearnAll(const std::vector<std::string>& sets, const std::string& out_flag, int threads, bool quiet, bool report_only) {
  const LutPlan plan = LoadLutPlan(sets, out_flag);
  const fs::path& out = plan.out;
  const LearnedRows rows = LearnRows(plan, threads, quiet, report_only);
  WriteLearnedLut(out, rows.ours);
  LutReport r;
  ReportHeads(r, plan, rows, threads, report_only);
  ReportRows(r, plan, rows);
  r.md << "\nThe paper's figure (n 4, Ts 15 ms, valid_2021_05_27 traj 8 trial 1, Gaussian recipe): paper 1.5 cm, "
       << "authors' LUT here " << Num(100 * r.paper_theirs, "%.2f") << " cm, clothmpc's LUT **" << Num(100 * r.paper_ours, "%.2f")
       << " cm**.\n"
       << "\n## Against the no-model baseline, per validation recording\n\n"
       << "Baseline lower-corner RMSE [cm] per (n, Ts) and each row's skill 1 − RMSE / baseline (✗: the row does not\n"
       << "beat the baseline on that recording).\n\n"
       << r.vs.str();
  WriteFileAtomically(out / "report.csv", r.csv.str());
  WriteFileAtomically(out / "report.md", r.md.str());
  if (!quiet) {
    if (rows.pending > 0) std::printf("learn model --all --report: %ld of 8 rows pending\n", rows.pending);
    if (!report_only) std::printf("learn model --all: 8 rows in %.0f s; ", rows.learn_s);
    std::printf("paper figure (n4 Ts15 traj8_1 gaussian): ours %.2f cm, authors %.2f cm, paper 1.5 cm\n", 100 * r.paper_ours,
                100 * r.paper_theirs);
    std::printf("  wrote %s/{ThetaMdl_LUT.csv, report.md, report.csv, n*_ts*/}\n", out.string().c_str());
  }
  return 0;
}

}  // namespace identification

int LearnModelLut(const std::vector<std::string>& sets, const std::string& out_flag, int threads, bool quiet,
                  bool report_only) {
  return identification::LearnAll(sets, out_flag, threads, quiet, report_only);
}

}  // namespace clothmpc::learning
