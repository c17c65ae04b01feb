// `clothmpc learn model CONFIG` and `clothmpc learn model --all`: reads the flags and runs the
// model identification of host/learning (clothmpc/learning/model.h, docs/method.md §4.2).
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/learning/model.h"
#include "commands.h"
#include "learn_util.h"

namespace clothmpc::app {

const CommandSpec& LearnModelSpec() {
  static const CommandSpec spec = {
      "learn model",
      "identify a model's parameters from recordings (REPS, NLopt)",
      {{"CONFIG", {"--set", "-j", "--out", "--per-recording", "--quiet"}, true},
       {"--all", {"--report", "--set", "-j", "--out", "--quiet"}, true}},
      "Identifies the parameters of a model plug-in from real recordings (docs/method.md §4.2): each\n"
      "candidate θ is replayed open loop on every recording (frame 0 at rest, driven by the\n"
      "recorded upper corners) and scored by the authors' row-weighted reward, averaged over the\n"
      "recordings. Learners (/learner): reps (the authors' episodic REPS, §4.1), bobyqa, subplex\n"
      "(NLopt local) and crs2 (NLopt global). -j N rolls out N samples in parallel (REPS); the\n"
      "NLopt learners ask for one θ at a time, and -j N replays its recordings in parallel.\n"
      "DIR (default /output_dir, else runs/learn_<config name>) receives config.resolved.json,\n"
      "epochs/ (REPS: every epoch's samples, rewards, mean and covariance) or evaluations.csv,\n"
      "lut_row.csv (n, Ts, θ: the format of the data pack's model/ThetaMdl_LUT.csv) and\n"
      "result.json, each written atomically. A killed REPS run resumes from its last complete\n"
      "epoch when started again with the same config and DIR.\n"
      "--all learns the whole LUT (configs/learn/linear_com_n{4,7}_ts{10,15,20,25}.json; --set\n"
      "applies to each) into DIR (default runs/learn_lut) and writes ThetaMdl_LUT.csv and\n"
      "report.{md,csv}: per row the parameters and the open-loop lower-corner RMSE of ours and of\n"
      "the authors' LUT on every mesh recording of the validation session valid_2021_05_27 (never\n"
      "used for fitting), beside the no-model baseline's RMSE (each lower corner rigid with its upper\n"
      "corner) and the row's skill 1 - RMSE / baseline per recording and pooled.\n"
      "--all --report writes the report of the rows finished so far, learning nothing.\n"
      "--per-recording is the authors' own procedure: one run per recording (DIR/per_recording/),\n"
      "then the REPS-weighted mean (ε 0.5, rewards clipped at −1200) of the learned θ.\n"
      "/parameters/free names the parameters to learn (the others stay fixed), and\n"
      "/validation_recordings are replayed with the initial and the learned θ (result.json).\n",
      {kSetFlag,
       {"-j", "N", "N samples rolled out in parallel (REPS)", false, {"--jobs"}},
       {"--out", "DIR", "the learning folder (default /output_dir, else runs/learn_<config name>)"},
       {"--per-recording", "", "the authors' procedure: one run per recording, then the REPS-weighted mean"},
       {"--all", "", "the whole LUT (configs/learn/linear_com_n{4,7}_ts{10,15,20,25}.json)"},
       {"--report", "", "with --all: the report of the rows finished so far, learning nothing"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int LearnModelCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  const std::vector<std::string> sets = args.All("--set");
  const std::string out = args.Get("--out");
  const int threads = JobsArg(args);
  const bool all = args.Has("--all"), quiet = args.Has("--quiet"), per_recording = args.Has("--per-recording"),
             report_only = args.Has("--report");
  if (all) {
    if (!positional.empty()) throw InputError("clothmpc learn model --all takes no CONFIG; see --help");
    return learning::LearnModelLut(sets, out, threads, quiet, report_only);
  }
  if (positional.size() != 1) throw InputError("clothmpc learn model takes exactly one CONFIG (or --all); see --help");
  learning::LearnModel(positional[0], sets, out, threads, quiet, per_recording);
  return 0;
}

}  // namespace clothmpc::app
