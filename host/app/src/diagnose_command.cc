#include "commands.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <string>
#include <vector>

#include "clothmpc/common/error.h"
#include "clothmpc/common/paths.h"
#include "clothmpc/diagnose/candidates.h"
#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/name.h"
#include "clothmpc/diagnose/report.h"
#include "clothmpc/diagnose/synth.h"
#include "clothmpc/recording/recording.h"
#include "clothmpc/runner/experiment.h"
#include "learn_util.h"
#include "python_script.h"

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;



double NumberArg(const std::string& flag, const std::string& v, double lo, double hi) {
  char* end = nullptr;
  const double x = std::strtod(v.c_str(), &end);
  if (v.empty() || *end != '\0' || !(x >= lo && x <= hi)) {
    throw InputError(flag + " " + v + ": expected a number in [" + Num(lo, "%g") + ", " + Num(hi, "%g") + "]");
  }
  return x;
}

bool NonEmptyDir(const fs::path& p) {
  std::error_code ec;
  return fs::is_directory(p, ec) && !fs::is_empty(p, ec);
}

// Runs tools/plot/diagnose_plot.py on DIR; "" on success, else the one-line reason.
std::string Plot(const fs::path& dir) {
  const fs::path script = ProjectDir() / "tools" / "plot" / "diagnose_plot.py";
  return RunPythonScript(script, {dir.string()});
}

// The recordings of --recording, each named by its folder.
std::vector<recording::Recording> ReadRecordings(const std::vector<std::string>& recordings, std::vector<std::string>& names) {
  std::vector<recording::Recording> recs;
  for (const std::string& r : recordings) {
    try {
      recs.push_back(recording::Read(r));
    } catch (const InputError& e) {
      if (std::string(e.what()).rfind(r, 0) == 0) throw;
      throw InputError(r + ": ", e);
    }
    names.push_back(fs::path(r).filename().string());
    if (names.back().empty()) names.back() = fs::path(r).parent_path().filename().string();
  }
  return recs;
}

// The model parameters fitted with the base and every candidate: --refit's, else the library's
// default for the model plug-in (those the model has), none with --no-refit.
void ChooseRefit(diagnose::Library& lib, const loader::ModelComponent& probe, const json& entry, const std::vector<std::string>& refit,
                 bool no_refit, const fs::path& lib_file) {
  if (refit.empty() && !no_refit) {
    // The library's default for this model plug-in, those the model has.
    const auto it = lib.refit_by_model.find(entry.value("plugin", ""));
    const std::vector<std::string> params = probe.ParamNames();
    if (it != lib.refit_by_model.end()) {
      for (const std::string& r : it->second) {
        if (std::find(params.begin(), params.end(), r) != params.end()) lib.refit_model.push_back(r);
      }
    }
  }
  for (const std::string& r : refit) {
    bool known = false;
    for (const diagnose::FreeParameter& p : lib.model_parameters) known = known || p.name == r;
    const std::vector<std::string> params = probe.ParamNames();
    if (!known || std::find(params.begin(), params.end(), r) == params.end()) {
      throw InputError("--refit " + r + ": expected a parameter of " + probe.name() + " with bounds in " + lib_file.string() +
                       " /model_parameters");
    }
    lib.refit_model.push_back(r);
  }
}

}  // namespace

const CommandSpec& SynthSpec() {
  static const CommandSpec spec = {
      "synth",
      "a synthetic recording from the config's /som (with hidden effects)",
      {{"CONFIG --out DIR",
        {"--set", "--seed", "--duration-s", "--with-tcp", "--node-noise-m", "--frame-interval-s", "--drop-fraction", "--force"},
        true}},
      "Makes a canonical recording from the config's /som (with any \"effects\" in its entry) driven\n"
      "open loop: the upper corners follow the /reference trajectory's motion (its lower-corner rows\n"
      "shifted up to the upper corners), one step per /controller/ts_s, from the cloth hanging flat.\n"
      "The cloth is seen by /sensor: sensor/rgbd_sim at one frame per step without latency, then the\n"
      "vision chain at the true camera pose (depth noise, dropouts, grid recovery); sensor/ideal as\n"
      "is. --node-noise-m adds white noise per node coordinate (the segmentation's).\n"
      "--frame-interval-s LO:HI writes camera-like frames instead of one per step: intervals drawn\n"
      "uniformly in [LO, HI] s, the cloth interpolated between steps, --drop-fraction F of them lost\n"
      "(grasp.csv and tcp.csv stay at one row per step). DIR gets\n"
      "meta.json (source and seed only: nothing names the effect), mesh.csv, grasp.csv (the command)\n"
      "and with --with-tcp tcp.csv (the arm's path after the robot-side effect/actuation_delay).\n"
      "--seed sets /seed (the sensor's noise). An existing non-empty DIR is refused unless --force.\n",
      {{"--out", "DIR", "the recording folder"},
       kSetFlag,
       {"--seed", "N", "sets /seed (the sensor's noise)"},
       {"--duration-s", "T", "the recording's length [s] (default: the reference's)"},
       {"--with-tcp", "", "also write tcp.csv (the arm's path)"},
       {"--node-noise-m", "S", "white noise per node coordinate [m]"},
       {"--frame-interval-s", "LO:HI", "camera-like frames at intervals drawn uniformly in [LO, HI] s"},
       {"--drop-fraction", "F", "the fraction of those frames lost"},
       {"--force", "", "write into an existing non-empty DIR"}},
      ""};
  return spec;
}

int SynthCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  std::vector<std::string> sets = args.All("--set");
  const std::string out = args.Get("--out");
  diagnose::SynthOptions o;
  const bool force = args.Has("--force"), seed_given = args.Has("--seed");
  if (seed_given) o.seed = static_cast<uint64_t>(NumberArg("--seed", args.Get("--seed"), 0, 1e15));
  if (args.Has("--duration-s")) o.duration_s = NumberArg("--duration-s", args.Get("--duration-s"), 0, 3600);
  if (args.Has("--node-noise-m")) o.node_noise_m = NumberArg("--node-noise-m", args.Get("--node-noise-m"), 0, 0.1);
  if (args.Has("--frame-interval-s")) {
    const std::string s = "--frame-interval-s", v = args.Get(s);
    const size_t colon = v.find(':');
    if (colon == std::string::npos) throw InputError("--frame-interval-s " + v + ": expected LO:HI in seconds, e.g. 0.08:0.125");
    o.frame_interval_min_s = NumberArg(s, v.substr(0, colon), 1e-3, 10);
    o.frame_interval_max_s = NumberArg(s, v.substr(colon + 1), 1e-3, 10);
    if (o.frame_interval_max_s < o.frame_interval_min_s) {
      throw InputError("--frame-interval-s " + v + ": expected LO <= HI");
    }
  }
  if (args.Has("--drop-fraction")) o.drop_fraction = NumberArg("--drop-fraction", args.Get("--drop-fraction"), 0, 0.5);
  o.with_tcp = args.Has("--with-tcp");
  if (positional.size() != 1 || out.empty()) throw InputError("clothmpc synth takes one CONFIG and --out DIR; see --help");
  if (NonEmptyDir(out) && !force) throw InputError(out + ": exists and is not empty; choose another --out or give --force");
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) throw InputError(out + ": exists and is not a folder");
  if (seed_given) sets.push_back("/seed=" + std::to_string(o.seed));
  runner::ValidatedConfig cfg = runner::LoadAndValidate(positional[0], sets);
  if (!seed_given) o.seed = runner::ParseExperimentSpec(cfg.doc).seed;
  const diagnose::SynthSummary s = diagnose::Synthesize(std::move(cfg), o, out);
  std::printf("clothmpc synth %s: %s %dx%d seen by %s -> %d frames %dx%d at Ts %.0f ms%s\n", positional[0].c_str(), s.som.c_str(),
              s.grid.n_rows, s.grid.n_cols, s.sensor.c_str(), s.frames, s.grid.n_rows, s.grid.n_cols, s.ts_s * 1e3,
              s.vision_unusable ? (", " + std::to_string(s.vision_unusable) + " unusable vision samples (previous kept)").c_str() : "");
  std::printf("  wrote %s/{meta.json, mesh.csv, grasp.csv%s}\n", out.c_str(), o.with_tcp ? ", tcp.csv" : "");
  return 0;
}

// The model's step: the frames' own when every recording is uniform at one step (one model
// step per frame, as before), else the config's /controller/ts_s.
double ModelStep(const std::vector<recording::Recording>& recs, const runner::ValidatedConfig& cfg) {
  const double first = recs[0].UniformStep();
  bool same = first > 0;
  for (const recording::Recording& r : recs) same = same && std::abs(r.UniformStep() - first) <= 1e-9;
  if (same) return first;
  return runner::ParseExperimentSpec(cfg.doc).controller.ts_s;
}

const CommandSpec& DiagnoseSpec() {
  static const CommandSpec spec = {
      "diagnose",
      "name the effect a model misses, from recordings",
      {{"CONFIG --recording DIR [--recording DIR]... --out DIR",
        {"--model", "--candidates", "--max-effects", "--holdout", "--block-s", "--drive", "--start", "--align-command",
         "--refit", "--no-refit", "--max-evaluations", "--noise-m", "--model-ts", "-j", "--set", "--no-plot", "--quiet"},
        true}},
      "The discrepancy workflow: replays the model entry --model (default /som) open loop on each\n"
      "recording (driven by grasp.csv when present), splits the frames into alternating fitting and\n"
      "held-out blocks of --block-s (default 0.4 s; or holds out every second recording), locates\n"
      "where model and measurement disagree (per node, axis, motion phase, swing frequency and\n"
      "damping, lag, velocity correlation), fits every candidate effect of the library (default\n"
      "configs/diagnose/candidates.json) with BOBYQA on the fitting blocks, scores it on the held-out\n"
      "blocks, names the significant one (Wilcoxon over held-out blocks, minimum improvement above the\n"
      "noise floor, complexity penalty, agreement with the located features) or \"no significant\n"
      "missing effect\", adds it and repeats up to --max-effects (default 3); an effect found earlier\n"
      "is dropped again when it is no longer significant given the later ones. The base fits before\n"
      "it accuses: the library's refit_by_model parameters of the model (its damping, stiffness) are\n"
      "fitted with the base and every candidate; --refit NAME (repeatable) replaces that list,\n"
      "--no-refit fits none. Recordings may have any frame times (a camera's jitter and gaps): the\n"
      "model steps at its own Ts (--model-ts S, default the config's /controller/ts_s, or the\n"
      "frames' step when they are uniform) and is compared at each frame's time. --noise-m S gives\n"
      "the white vision noise per coordinate (default: estimated from 4th divided differences).\n"
      "--start: replays start from the cloth hanging flat from the driving corners (default: a noisy\n"
      "frame 0 would be an inextensible model's rest shape) or from frame 0 (the authors').\n"
      "--align-command shifts the driving path (the command, or the TCP with --drive tcp) to start at\n"
      "frame 0's upper corners (a camera calibration offset). Driven by the TCP, a lag is named the\n"
      "sensing's (the cloth cannot lag the arm that holds it). DIR gets augmented_config.json (the config with the effects, for clothmpc run),\n"
      "diagnosis.json, fits.csv, rmse.csv, round<k>_{heatmap,spectra,lag}.csv and diagnosis.png/pdf\n"
      "(tools/plot/diagnose_plot.py). -j N fits N candidates at once. --max-evaluations N: BOBYQA's\n"
      "budget per candidate after a coarse scan (default: the library's settings).\n",
      {{"--recording", "DIR", "a recording (canonical folder)", true},
       {"--out", "DIR", "the diagnosis folder"},
       {"--model", "/som|/com|/bsom", "the config entry of the model (default /som)"},
       {"--candidates", "FILE", "the effect library (default configs/diagnose/candidates.json)"},
       {"--max-effects", "N", "at most N effects added (default 3)"},
       {"--holdout", "windows|recordings", "alternating blocks of --block-s (default), or every second recording"},
       {"--block-s", "S", "the length of the fitting and held-out blocks [s] (default 0.4)"},
       {"--drive", "auto|mesh|command|tcp", "what drives the model (default auto: grasp.csv when present)"},
       {"--start", "flat|frame0", "the replays' start (default flat)"},
       {"--align-command", "", "shift the command (or the TCP) to start at frame 0's upper corners"},
       {"--refit", "NAME", "a model parameter fitted with the base and every candidate (replaces the library's list)",
        true},
       {"--no-refit", "", "fit no model parameter"},
       {"--max-evaluations", "N", "BOBYQA's budget per candidate after a coarse scan"},
       {"--noise-m", "S", "the white vision noise per coordinate [m] (default: estimated)"},
       {"--model-ts", "S", "the model's step [s]"},
       {"-j", "N", "N candidates fitted at once"},
       kSetFlag,
       {"--no-plot", "", "no diagnosis.png / .pdf"},
       {"--quiet", "", "print nothing", false, {"-q"}}},
      ""};
  return spec;
}

int DiagnoseCommand(const ParsedArgs& args) {
  const std::vector<std::string>& positional = args.positional();
  const std::vector<std::string> sets = args.All("--set"), recordings = args.All("--recording"), refit = args.All("--refit");
  const std::string out = args.Get("--out"), candidates = args.Get("--candidates"), pointer = args.Get("--model", "/som"),
                    holdout = args.Get("--holdout", "windows"), drive = args.Get("--drive", "auto");
  diagnose::AlignOptions align;
  diagnose::DiagnoseOptions opt;
  const bool plot = !args.Has("--no-plot"), quiet = args.Has("--quiet"), no_refit = args.Has("--no-refit");
  long max_evaluations = 0;
  double model_ts = 0;
  if (pointer != "/som" && pointer != "/com" && pointer != "/bsom") {
    throw InputError("--model " + pointer + ": expected /som, /com or /bsom");
  }
  if (args.Has("--max-effects")) opt.max_effects = static_cast<int>(NumberArg("--max-effects", args.Get("--max-effects"), 0, 9));
  if (holdout != "windows" && holdout != "recordings") throw InputError("--holdout " + holdout + ": expected windows or recordings");
  if (args.Has("--block-s")) align.block_s = NumberArg("--block-s", args.Get("--block-s"), 1e-3, 60);
  if (args.Has("--start")) {
    const std::string v = args.Get("--start");
    if (v != "flat" && v != "frame0") throw InputError("--start " + v + ": expected flat or frame0");
    align.start = v == "flat" ? runner::Start::kFlat : runner::Start::kFrame0;
  }
  align.align_command_offset = args.Has("--align-command");
  if (args.Has("--noise-m")) align.noise_sigma_m = NumberArg("--noise-m", args.Get("--noise-m"), 1e-6, 0.1);
  if (args.Has("--model-ts")) model_ts = NumberArg("--model-ts", args.Get("--model-ts"), 0.001, 1);
  if (args.Has("--max-evaluations")) {
    max_evaluations = static_cast<long>(NumberArg("--max-evaluations", args.Get("--max-evaluations"), 5, 1e6));
  }
  if (args.Has("-j")) opt.threads = static_cast<int>(NumberArg("-j", args.Get("-j"), 1, 64));
  if (positional.size() != 1 || out.empty() || recordings.empty()) {
    throw InputError("clothmpc diagnose takes one CONFIG, at least one --recording DIR and --out DIR; see --help");
  }
  align.drive = runner::ParseDrive(drive);
  align.holdout = holdout == "windows" ? diagnose::Holdout::kWindows : diagnose::Holdout::kRecordings;
  // Everything is read and checked before anything is written.
  std::vector<std::string> names;
  const std::vector<recording::Recording> recs = ReadRecordings(recordings, names);
  if (no_refit && !refit.empty()) throw InputError("--no-refit and --refit " + refit[0] + ": give one of them");
  runner::ValidatedConfig cfg = runner::LoadAndValidate(positional[0], sets, false);
  const runner::ExperimentSpec spec = runner::ParseExperimentSpec(cfg.doc);
  const double ts = model_ts > 0 ? model_ts : ModelStep(recs, cfg);
  const json& model_entry = spec.components.At(pointer);
  if (!model_entry.is_object()) {
    throw InputError(positional[0] + ": " + pointer + " is not a model entry; --model names /som, /com or /bsom of the config");
  }
  const std::unique_ptr<loader::ModelComponent> probe = runner::CreateModel(cfg, spec, pointer, ts);
  const fs::path lib_file = candidates.empty() ? ProjectDir() / "configs" / "diagnose" / "candidates.json" : fs::path(candidates);
  diagnose::Library lib = diagnose::LoadLibrary(lib_file, cfg.registry);
  if (max_evaluations > 0) lib.settings.max_evaluations = max_evaluations;
  ChooseRefit(lib, *probe, model_entry, refit, no_refit, lib_file);
  const diagnose::Dataset data = diagnose::Align(names, recs, {probe->n_rows(), probe->n_cols()}, ts, align);
  const int held = data.num_heldout_blocks();
  if (std::pow(0.5, held) >= lib.settings.alpha) {
    throw InputError("only " + std::to_string(held) + " held-out blocks: the one-sided Wilcoxon test cannot reach p < " +
                     Num(lib.settings.alpha, "%g") + " with fewer than " +
                     std::to_string(static_cast<int>(std::ceil(std::log2(1 / lib.settings.alpha)))) +
                     "; give longer or more recordings, or a smaller --block-s");
  }
  opt.pointer = pointer;
  opt.cloth_mass_kg = diagnose::ClothMassKg(model_entry, data);
  // Boxes relative to the cloth: its mass, its width (frame 0's top edge), the model's mesh.
  diagnose::ClothScales scales;
  scales.mass_kg = opt.cloth_mass_kg;
  scales.width_m = diagnose::ClothWidthM(data);
  scales.cells = probe->n_cols() - 1;
  if (!(scales.mass_kg > 0) || !(scales.width_m > 0)) {
    throw InputError(positional[0] + ": " + pointer + ": the cloth's mass (" + Num(scales.mass_kg, "%g") + " kg) and width (" +
                     Num(scales.width_m, "%g") + " m) must be > 0 for the library's relative boxes");
  }
  lib = diagnose::Scaled(lib, scales);
  opt.scales = scales;
  opt.progress = quiet ? nullptr : &std::cerr;
  const diagnose::Diagnosis d = diagnose::Diagnose(cfg, data, lib, opt);
  diagnose::ReportInputs in;
  in.config_path = positional[0];
  in.pointer = pointer;
  in.holdout = holdout;
  in.block_s = align.block_s;
  in.candidates_file = lib_file;
  diagnose::WriteDiagnosis(out, d, data, cfg, in);
  std::cout << diagnose::DiagnosisText(d, data, in, out);
  std::string files = "diagnosis.json, augmented_config.json, fits.csv, rmse.csv, round<k>_*.csv";
  if (plot) {
    const std::string why = Plot(out);
    if (why.empty()) {
      files += ", diagnosis.png, diagnosis.pdf";
    } else {
      std::cerr << "clothmpc diagnose: " << why << "\n";
    }
  }
  std::cout << "  wrote " << out << "/{" << files << "}\n";
  return 0;
}

}  // namespace clothmpc::app
