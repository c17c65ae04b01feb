// Report (docs/discrepancy.md, steps 4-6): the augmented config (the base config with the found effects and
// their fitted parameters on the diagnosed model entry), diagnosis.json, the plot data, and the
// text for stdout.
#ifndef CLOTHMPC_DIAGNOSE_REPORT_H_
#define CLOTHMPC_DIAGNOSE_REPORT_H_

#include <filesystem>
#include <string>

#include <nlohmann/json.hpp>

#include "clothmpc/diagnose/dataset.h"
#include "clothmpc/diagnose/diagnosis.h"
#include "clothmpc/runner/experiment.h"

namespace clothmpc::diagnose {

struct ReportInputs {
  std::filesystem::path config_path;
  std::string pointer = "/som";
  std::string holdout = "windows";
  double block_s = 0.4;
  std::filesystem::path candidates_file;
};

/// The config to write: `resolved` (the validated config with defaults) with the model entry at
/// `pointer` replaced by `entry` (an empty effects list dropped) and relative file paths made
/// absolute against the config's folder, so that it loads from anywhere.
nlohmann::json AugmentedConfig(const runner::ValidatedConfig& cfg, const std::string& pointer, const nlohmann::json& entry);

/// diagnosis.json's content (the paths are those the files get in `out`).
nlohmann::json DiagnosisJson(const Diagnosis& d, const Dataset& data, const ReportInputs& in, const std::filesystem::path& out);

/// Writes augmented_config.json, diagnosis.json, fits.csv, rmse.csv and the plot data of every
/// round (round<k>_{heatmap,spectra,lag}.csv) into `out` (created), each atomically;
/// diagnosis.json last.
void WriteDiagnosis(const std::filesystem::path& out, const Diagnosis& d, const Dataset& data,
                    const runner::ValidatedConfig& cfg, const ReportInputs& in);

/// The text for stdout: located disagreement, ranked candidates, the named effects with their
/// evidence, the before/after table, the new config.
std::string DiagnosisText(const Diagnosis& d, const Dataset& data, const ReportInputs& in, const std::filesystem::path& out);

}  // namespace clothmpc::diagnose

#endif  // CLOTHMPC_DIAGNOSE_REPORT_H_
