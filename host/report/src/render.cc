// The renderers of the error decomposition: report.json, report.md and the printed tables.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "clothmpc/common/atomic_file.h"
#include "clothmpc/report/error_decomposition.h"

namespace clothmpc::report {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;
constexpr const char* kFormat = "clothmpc-report/1";

const char* kCornerName[2] = {"left", "right"};
const char* kOutcomeName[6] = {"none", "passed", "accepted", "late", "far", "invalid"};

json Num(double v) { return std::isfinite(v) ? json(v) : json(nullptr); }

json Xyz(const Eigen::Vector3d& v) { return {{"x", Num(v.x())}, {"y", Num(v.y())}, {"z", Num(v.z())}}; }

json StatsJson(const ErrorStats& s) {
  json j = {{"rows_used", s.rows_used}, {"rows_excluded_nan", s.rows_excluded_nan}};
  if (s.rows_used == 0) {
    for (const char* k : {"rmse_m", "max_abs_m", "mean_m", "rmse_norm_m", "max_norm_m", "t_max_norm_s"}) j[k] = nullptr;
    return j;
  }
  j["rmse_m"] = Xyz(s.rmse_m);
  j["max_abs_m"] = Xyz(s.max_abs_m);
  j["mean_m"] = Xyz(s.mean_m);
  j["rmse_norm_m"] = Num(s.rmse_norm_m);
  j["max_norm_m"] = Num(s.max_norm_m);
  j["t_max_norm_s"] = Num(s.t_max_norm_s);
  return j;
}

json AngleJson(const AngleStats& s) {
  if (s.rows_used == 0) return {{"rows_used", 0}, {"rmse_rad", nullptr}, {"max_rad", nullptr}};
  return {{"rows_used", s.rows_used}, {"rmse_rad", s.rmse_rad}, {"max_rad", s.max_rad}};
}

json DifferenceJson(const Difference& d, const std::array<Subset, kSubsetCount>& subsets) {
  json j = {{"label", d.label}, {"definition", d.definition}};
  if (!d.unavailable.empty()) {
    j["unavailable"] = d.unavailable;
    return j;
  }
  for (int s = 0; s < kSubsetCount; ++s) {
    const std::string& key = subsets[s].key;
    if (d.tcp_level) {
      json st = StatsJson(d.corner[0][s]);
      st["angle"] = AngleJson(d.angle[s]);
      j["tcp"][key] = st;
    } else {
      for (int c = 0; c < 2; ++c) j[kCornerName[c]][key] = StatsJson(d.corner[c][s]);
    }
  }
  return j;
}

// A table rendered as markdown or as aligned text.
struct Table {
  std::vector<std::string> head;
  std::vector<std::vector<std::string>> rows;
  std::string Markdown() const {
    std::ostringstream o;
    auto line = [&](const std::vector<std::string>& cells) {
      o << "|";
      for (const std::string& c : cells) o << " " << c << " |";
      o << "\n";
    };
    line(head);
    o << "|";
    for (size_t i = 0; i < head.size(); ++i) o << (i == 0 ? "---|" : "---:|");
    o << "\n";
    for (auto r : rows) {
      r.resize(head.size());
      line(r);
    }
    return o.str();
  }
  std::string Text(const std::string& indent) const {
    std::vector<size_t> w(head.size(), 0);
    for (size_t i = 0; i < head.size(); ++i) w[i] = Utf8Width(head[i]);
    for (const auto& r : rows) {
      if (r.size() == 1) continue;  // a note row: printed as it is
      for (size_t i = 0; i < r.size(); ++i) w[i] = std::max(w[i], Utf8Width(r[i]));
    }
    std::ostringstream o;
    auto line = [&](const std::vector<std::string>& cells) {
      o << indent;
      if (cells.size() == 1) {
        o << cells[0] << "\n";
        return;
      }
      for (size_t i = 0; i < cells.size(); ++i) {
        const std::string pad(w[i] - Utf8Width(cells[i]), ' ');
        o << (i == 0 ? cells[i] + pad : pad + cells[i]) << (i + 1 < cells.size() ? "  " : "");
      }
      o << "\n";
    };
    line(head);
    for (const auto& r : rows) line(r);
    return o.str();
  }
  static size_t Utf8Width(const std::string& s) {
    size_t n = 0;
    for (unsigned char ch : s) n += (ch & 0xC0) != 0x80;
    return n;
  }
};

// A length in mm with three decimals; "–" for a missing (non-finite) one.
std::string Mm(double v) {
  if (!std::isfinite(v)) return "–";
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%.3f", v * 1e3);
  return buf;
}

std::string Mm(const json& v) { return v.is_null() ? "–" : Mm(v.get<double>()); }

std::vector<std::string> StatsRow(const std::string& label, const ErrorStats& s) {
  std::vector<std::string> row = {label};
  for (int a = 0; a < 3; ++a) row.push_back(s.rows_used == 0 ? "–" : Mm(s.rmse_m[a]));
  for (int a = 0; a < 3; ++a) row.push_back(s.rows_used == 0 ? "–" : Mm(s.max_abs_m[a]));
  row.push_back(Mm(s.rmse_norm_m));
  row.push_back(Mm(s.max_norm_m));
  const int nan_rows = s.rows_excluded_nan;
  row.push_back(std::to_string(s.rows_used) + (nan_rows ? " (" + std::to_string(nan_rows) + " NaN)" : ""));
  return row;
}

const std::vector<std::string> kStatsHead = {"difference", "RMSE x", "RMSE y", "RMSE z", "max x", "max y",
                                             "max z", "RMSE ‖e‖", "max ‖e‖", "rows"};

std::vector<int> CornerIndices(Corners corners) {
  std::vector<int> v;
  if (corners != Corners::kRight) v.push_back(0);
  if (corners != Corners::kLeft) v.push_back(1);
  return v;
}

std::string OffsetText(const ErrorDecomposition& d, int c) {
  char buf[256];
  std::snprintf(buf, sizeof(buf), "offset [%.1f, %.1f, %.1f] mm", d.offset_m[c].x() * 1e3, d.offset_m[c].y() * 1e3,
                d.offset_m[c].z() * 1e3);
  return buf;
}

Table CornerTable(const ErrorDecomposition& d, int c) {
  Table tab{kStatsHead, {}};
  for (const Difference& diff : d.differences) {
    if (diff.tcp_level) continue;
    if (!diff.unavailable.empty()) {
      tab.rows.push_back({diff.label + ": n/a, " + diff.unavailable});
      continue;
    }
    tab.rows.push_back(StatsRow(diff.label, diff.corner[c][kAllRows]));
  }
  return tab;
}

Table OrientationTable(const ErrorDecomposition& d) {
  Table tab{kStatsHead, {}};
  tab.head.push_back("max angle");
  for (const Difference& diff : d.differences) {
    if (!diff.tcp_level) continue;
    std::vector<std::string> row = StatsRow(diff.label, diff.corner[0][kAllRows]);
    char buf[64];
    std::snprintf(buf, sizeof(buf), "%.4f°", diff.angle[kAllRows].rows_used == 0 ? kNaN : diff.angle[kAllRows].max_rad * 180 / kPi);
    row.push_back(buf);
    tab.rows.push_back(row);
  }
  return tab;
}

// (d), (e), (f) outside the camera blocks and outside every window, for the corners shown.
Table OutsideWindowsTable(const ErrorDecomposition& d, Corners corners) {
  Table tab{kStatsHead, {}};
  for (int c : CornerIndices(corners)) {
    for (const char* key : {"d_total", "e_tracking", "f_vision"}) {
      const Difference* diff = d.Find(key);
      if (diff == nullptr || !diff->unavailable.empty()) continue;
      for (int sub : {kOutsideCameraBlock, kOutsideDisturbances}) {
        tab.rows.push_back(StatsRow(std::string(kCornerName[c]) + " " + diff->label + ", " +
                                        (sub == kOutsideCameraBlock ? "no camera block" : "no disturbance"),
                                    diff->corner[c][sub]));
      }
    }
  }
  return tab;
}

// The closing line: KPI1 both ways, the vision outcomes, the robot's clipping.
std::string KpiLine(const ErrorDecomposition& d) {
  std::ostringstream k;
  k << "KPI1 " << Mm(d.kpis.value("kpi1_m", json(nullptr))) << " mm (kpis.json, with t = 0), " << Mm(d.kpi1_from_log_m)
    << " mm from (e) over the logged rows";
  if (d.vision_outcomes) {
    const std::array<int, 6>& oc = d.vision_outcomes->rows;
    k << "; vision outcomes per row: passed " << oc[1] << ", accepted " << oc[2] << ", late " << oc[3] << ", far " << oc[4]
      << ", invalid " << oc[5];
  }
  if (d.robot_clipped_total) k << "; robot clipped " << Num(*d.robot_clipped_total);
  return k.str();
}

}  // namespace

json ToJson(const ErrorDecomposition& d) {
  json report;
  report["format"] = kFormat;
  report["run_dir"] = d.run_dir;
  report["rows"] = d.rows;
  report["t_first_s"] = Num(d.t_first_s);
  report["t_last_s"] = Num(d.t_last_s);
  report["tcp_offset_m"] = d.tcp_offset_m;
  report["offset_definition"] = d.has_true_corners
                                    ? "per corner: y - tcp_act position at the first row (t = t_first_s)"
                                    : "per corner: vis - tcp_act position at the first row with both (t = offset_t_s; the log has no y)";
  report["offset_t_s"] = Num(d.offset_t_s);
  report["offset_m"] = {{"left", Xyz(d.offset_m[0])}, {"right", Xyz(d.offset_m[1])}};
  report["columns"] = {{"true_corners", d.has_true_corners}, {"vision", d.has_vision},
                       {"estimate", d.has_estimate},         {"vis_capture_s", d.has_capture_times},
                       {"vis_outcome", d.has_outcomes}};
  json jw = json::array();
  for (const Window& w : d.windows) jw.push_back({{"kind", w.kind}, {"t_start_s", w.t_start_s}, {"t_end_s", Num(w.t_end_s)}});
  report["windows"] = jw;
  json js = json::object();
  for (const Subset& s : d.subsets) js[s.key] = {{"description", s.description}, {"rows", s.rows}};
  report["subsets"] = js;
  json jd = json::object();
  for (const Difference& diff : d.differences) jd[diff.key] = DifferenceJson(diff, d.subsets);
  report["differences"] = jd;
  report["kpi1_from_log_m"] = Num(d.kpi1_from_log_m);
  report["kpi1_note"] = "kpi1_from_log_m: eq. (KPI1) over the logged rows; kpis.kpi1_m also counts the t = 0 sample";
  report["kpis"] = d.kpis;
  if (d.vision_outcomes) {
    json counts = json::object();
    for (int k = 0; k < 6; ++k) counts[kOutcomeName[k]] = d.vision_outcomes->rows[k];
    report["vision_outcome_rows"] = counts;
    report["vision_rejected_rows"] = d.vision_outcomes->rejected;
  }
  if (d.robot_clipped_total) report["robot_clipped_total"] = Num(*d.robot_clipped_total);
  report["notes"] = d.notes;
  return report;
}

std::string ToMarkdown(const ErrorDecomposition& d, Corners corners) {
  const char* source = d.has_true_corners ? "y" : "vis";
  const char* with_both = d.has_true_corners ? "" : " with both";
  std::ostringstream md;
  md << "# Error decomposition: " << d.run_dir << "\n\n"
     << "The differences of the paper's Sec. V-F (Error Analysis), per corner and axis, in mm. "
     << "offset = " << source << " - actual TCP position at the first row" << with_both << " (t = " << d.offset_t_s << " s); "
     << "(a) + (b) + (c) = (d) row by row. Rows with NaN in an operand are left out (\"NaN\").\n\n";
  for (int c : CornerIndices(corners)) {
    md << "## " << kCornerName[c] << " lower corner (" << OffsetText(d, c) << ")\n\n" << CornerTable(d, c).Markdown() << "\n";
  }
  md << "## Orientation errors as positions over the rigid piece (Δh = " << d.tcp_offset_m * 1e3 << " mm; TCP, both corners)\n\n"
     << OrientationTable(d).Markdown() << "\n";
  md << "Definitions (per row; offset o = " << source << " - tcp_act at the first row" << with_both
     << "; z_T = the TCP's z axis):\n\n";
  for (const Difference& diff : d.differences) md << "- " << diff.label << ": " << diff.definition << "\n";
  md << "\n";
  if (!d.windows.empty()) {
    md << "## Outside the disturbance windows\n\n";
    for (const Window& w : d.windows) {
      char buf[256];
      std::snprintf(buf, sizeof(buf), "- %s %.3f .. %.3f s\n", w.kind.c_str(), w.t_start_s, w.t_end_s);
      md << buf;
    }
    md << "\n" << OutsideWindowsTable(d, corners).Markdown() << "\n";
  }
  md << KpiLine(d) << ".\n";
  for (const std::string& note : d.notes) md << "\nNote: " << note << ".\n";
  return md.str();
}

std::string ToText(const ErrorDecomposition& d, Corners corners) {
  std::ostringstream text;
  char buf[256];
  std::snprintf(buf, sizeof(buf), "%zu rows, t %.3f .. %.3f s, Δh %.3f m", d.rows, d.t_first_s, d.t_last_s, d.tcp_offset_m);
  text << "clothmpc report " << d.run_dir << "\n  " << buf << "\n";
  for (int c : CornerIndices(corners)) {
    text << "\n  " << kCornerName[c] << " lower corner [mm], " << OffsetText(d, c) << "\n" << CornerTable(d, c).Text("  ");
  }
  text << "\n  orientation errors over the rigid piece [mm] (Δh " << d.tcp_offset_m * 1e3 << " mm)\n"
       << OrientationTable(d).Text("  ");
  text << "  where ";
  bool first_def = true;
  for (const Difference& diff : d.differences) {
    text << (first_def ? "" : ";\n        ") << diff.label << " = " << diff.definition;
    first_def = false;
  }
  text << "\n";
  if (!d.windows.empty()) text << "\n  outside the disturbance windows [mm]\n" << OutsideWindowsTable(d, corners).Text("  ");
  text << "\n  " << KpiLine(d) << "\n";
  for (const std::string& note : d.notes) text << "  note: " << note << "\n";
  return text.str();
}

void WriteReport(const fs::path& dir, const ErrorDecomposition& d, Corners corners) {
  WriteFileAtomically(dir / "report.json", ToJson(d).dump(2) + "\n");
  WriteFileAtomically(dir / "report.md", ToMarkdown(d, corners));
}

json WriteRunReport(const fs::path& dir) {
  const ErrorDecomposition d = DecomposeRun(dir);
  WriteReport(dir, d, Corners::kBoth);
  return ToJson(d);
}

}  // namespace clothmpc::report
