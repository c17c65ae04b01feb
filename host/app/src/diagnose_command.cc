#include "diagnose_command.h"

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

namespace clothmpc::app {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

const char* kSynthHelp =
    "usage: clothmpc synth CONFIG --out DIR [--set /json/pointer=value]... [--seed N] [--duration-s T]\n"
    "                      [--with-tcp] [--node-noise-m S] [--frame-interval-s LO:HI] [--drop-fraction F]\n"
    "                      [--force]\n"
    "\n"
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
    "--seed sets /seed (the sensor's noise). An existing non-empty DIR is refused unless --force.\n";

const char* kDiagnoseHelp =
    "usage: clothmpc diagnose CONFIG --recording DIR [--recording DIR]... --out DIR\n"
    "                         [--model /som|/com|/bsom] [--candidates FILE] [--max-effects N]\n"
    "                         [--holdout windows|recordings] [--block-s S] [--drive auto|mesh|command|tcp]\n"
    "                         [--start flat|frame0] [--align-command] [--refit NAME]... [--no-refit]\n"
    "                         [--max-evaluations N] [--noise-m S] [--model-ts S] [-j N] [--set ...]\n"
    "                         [--no-plot] [--quiet]\n"
    "\n"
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
    "--align-command shifts each command to start at frame 0's upper corners (a camera calibration\n"
    "offset). DIR gets augmented_config.json (the config with the effects, for clothmpc run),\n"
    "diagnosis.json, fits.csv, rmse.csv, round<k>_{heatmap,spectra,lag}.csv and diagnosis.png/pdf\n"
    "(tools/plot/diagnose_plot.py). -j N fits N candidates at once. --max-evaluations N: BOBYQA's\n"
    "budget per candidate after a coarse scan (default: the library's settings).\n";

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

}  // namespace

int SynthCommand(int argc, char** argv, int first) {
  std::vector<std::string> positional, sets;
  std::string out;
  diagnose::SynthOptions o;
  bool force = false, seed_given = false;
  for (int i = first; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) throw InputError(s + " needs a value; see clothmpc synth --help");
      return std::string(argv[++i]);
    };
    if (s == "--help" || s == "-h") {
      std::cout << kSynthHelp;
      return 0;
    } else if (s == "--set") {
      sets.push_back(value());
    } else if (s == "--out") {
      out = value();
    } else if (s == "--seed") {
      o.seed = static_cast<uint64_t>(NumberArg(s, value(), 0, 1e15));
      seed_given = true;
    } else if (s == "--duration-s") {
      o.duration_s = NumberArg(s, value(), 0, 3600);
    } else if (s == "--node-noise-m") {
      o.node_noise_m = NumberArg(s, value(), 0, 0.1);
    } else if (s == "--frame-interval-s") {
      const std::string v = value();
      const size_t colon = v.find(':');
      if (colon == std::string::npos) throw InputError("--frame-interval-s " + v + ": expected LO:HI in seconds, e.g. 0.08:0.125");
      o.frame_interval_min_s = NumberArg(s, v.substr(0, colon), 1e-3, 10);
      o.frame_interval_max_s = NumberArg(s, v.substr(colon + 1), 1e-3, 10);
      if (o.frame_interval_max_s < o.frame_interval_min_s) {
        throw InputError("--frame-interval-s " + v + ": expected LO <= HI");
      }
    } else if (s == "--drop-fraction") {
      o.drop_fraction = NumberArg(s, value(), 0, 0.5);
    } else if (s == "--with-tcp") {
      o.with_tcp = true;
    } else if (s == "--force") {
      force = true;
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see clothmpc synth --help");
    } else {
      positional.push_back(s);
    }
  }
  if (positional.size() != 1 || out.empty()) throw InputError("clothmpc synth takes one CONFIG and --out DIR; see --help");
  if (NonEmptyDir(out) && !force) throw InputError(out + ": exists and is not empty; choose another --out or give --force");
  std::error_code ec;
  if (fs::exists(out, ec) && !fs::is_directory(out, ec)) throw InputError(out + ": exists and is not a folder");
  if (seed_given) sets.push_back("/seed=" + std::to_string(o.seed));
  runner::ValidatedConfig cfg = runner::LoadAndValidate(positional[0], sets);
  if (!seed_given) o.seed = cfg.doc.value.value("seed", uint64_t{0});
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
  return cfg.doc.value["controller"]["ts_s"].get<double>();
}

int DiagnoseCommand(int argc, char** argv, int first) {
  std::vector<std::string> positional, sets, recordings, refit;
  std::string out, candidates, pointer = "/som", holdout = "windows", drive = "auto";
  diagnose::AlignOptions align;
  diagnose::DiagnoseOptions opt;
  bool plot = true, quiet = false, no_refit = false;
  long max_evaluations = 0;
  double model_ts = 0;
  for (int i = first; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&]() {
      if (i + 1 >= argc) throw InputError(s + " needs a value; see clothmpc diagnose --help");
      return std::string(argv[++i]);
    };
    if (s == "--help" || s == "-h") {
      std::cout << kDiagnoseHelp;
      return 0;
    } else if (s == "--set") {
      sets.push_back(value());
    } else if (s == "--out") {
      out = value();
    } else if (s == "--recording") {
      recordings.push_back(value());
    } else if (s == "--model") {
      pointer = value();
      if (pointer != "/som" && pointer != "/com" && pointer != "/bsom") {
        throw InputError("--model " + pointer + ": expected /som, /com or /bsom");
      }
    } else if (s == "--candidates") {
      candidates = value();
    } else if (s == "--max-effects") {
      opt.max_effects = static_cast<int>(NumberArg(s, value(), 0, 9));
    } else if (s == "--holdout") {
      holdout = value();
      if (holdout != "windows" && holdout != "recordings") throw InputError("--holdout " + holdout + ": expected windows or recordings");
    } else if (s == "--block-s") {
      align.block_s = NumberArg(s, value(), 1e-3, 60);
    } else if (s == "--drive") {
      drive = value();
    } else if (s == "--start") {
      const std::string v = value();
      if (v != "flat" && v != "frame0") throw InputError("--start " + v + ": expected flat or frame0");
      align.start = v == "flat" ? runner::Start::kFlat : runner::Start::kFrame0;
    } else if (s == "--align-command") {
      align.align_command_offset = true;
    } else if (s == "--refit") {
      refit.push_back(value());
    } else if (s == "--no-refit") {
      no_refit = true;
    } else if (s == "--noise-m") {
      align.noise_sigma_m = NumberArg(s, value(), 1e-6, 0.1);
    } else if (s == "--model-ts") {
      model_ts = NumberArg(s, value(), 0.001, 1);
    } else if (s == "--max-evaluations") {
      max_evaluations = static_cast<long>(NumberArg(s, value(), 5, 1e6));
    } else if (s == "-j") {
      opt.threads = static_cast<int>(NumberArg(s, value(), 1, 64));
    } else if (s == "--no-plot") {
      plot = false;
    } else if (s == "--quiet" || s == "-q") {
      quiet = true;
    } else if (!s.empty() && s[0] == '-') {
      throw InputError("unknown option " + s + "; see clothmpc diagnose --help");
    } else {
      positional.push_back(s);
    }
  }
  if (positional.size() != 1 || out.empty() || recordings.empty()) {
    throw InputError("clothmpc diagnose takes one CONFIG, at least one --recording DIR and --out DIR; see --help");
  }
  align.drive = runner::ParseDrive(drive);
  align.holdout = holdout == "windows" ? diagnose::Holdout::kWindows : diagnose::Holdout::kRecordings;
  // Everything is read and checked before anything is written.
  std::vector<recording::Recording> recs;
  std::vector<std::string> names;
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
  if (no_refit && !refit.empty()) throw InputError("--no-refit and --refit " + refit[0] + ": give one of them");
  runner::ValidatedConfig cfg = runner::LoadAndValidate(positional[0], sets, false);
  const json& v = cfg.doc.value;
  const double ts = model_ts > 0 ? model_ts : ModelStep(recs, cfg);
  if (!v.contains(json::json_pointer(pointer)) || !v[json::json_pointer(pointer)].is_object()) {
    throw InputError(positional[0] + ": " + pointer + " is not a model entry; --model names /som, /com or /bsom of the config");
  }
  const std::unique_ptr<loader::ModelComponent> probe = runner::CreateModel(cfg, pointer, ts);
  const fs::path lib_file = candidates.empty() ? ProjectDir() / "configs" / "diagnose" / "candidates.json" : fs::path(candidates);
  diagnose::Library lib = diagnose::LoadLibrary(lib_file, cfg.registry);
  if (max_evaluations > 0) lib.settings.max_evaluations = max_evaluations;
  if (refit.empty() && !no_refit) {
    // The library's default for this model plug-in, those the model has.
    const auto it = lib.refit_by_model.find(v[json::json_pointer(pointer)].value("plugin", ""));
    const std::vector<std::string> params = probe->ParamNames();
    if (it != lib.refit_by_model.end()) {
      for (const std::string& r : it->second) {
        if (std::find(params.begin(), params.end(), r) != params.end()) lib.refit_model.push_back(r);
      }
    }
  }
  for (const std::string& r : refit) {
    bool known = false;
    for (const diagnose::FreeParameter& p : lib.model_parameters) known = known || p.name == r;
    const std::vector<std::string> params = probe->ParamNames();
    if (!known || std::find(params.begin(), params.end(), r) == params.end()) {
      throw InputError("--refit " + r + ": expected a parameter of " + probe->name() + " with bounds in " + lib_file.string() +
                       " /model_parameters");
    }
    lib.refit_model.push_back(r);
  }
  const diagnose::Dataset data = diagnose::Align(names, recs, {probe->n_rows(), probe->n_cols()}, ts, align);
  const int held = data.num_heldout_blocks();
  if (std::pow(0.5, held) >= lib.settings.alpha) {
    throw InputError("only " + std::to_string(held) + " held-out blocks: the one-sided Wilcoxon test cannot reach p < " +
                     Num(lib.settings.alpha, "%g") + " with fewer than " +
                     std::to_string(static_cast<int>(std::ceil(std::log2(1 / lib.settings.alpha)))) +
                     "; give longer or more recordings, or a smaller --block-s");
  }
  opt.pointer = pointer;
  opt.cloth_mass_kg = diagnose::ClothMassKg(v[json::json_pointer(pointer)], data);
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
