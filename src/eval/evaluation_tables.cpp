// Table I / Table II of the paper (sec. IV-C, IV-D) as text: the terminal table,
// Markdown and CSV files, and the per-frame CSV that
// scripts/plot_sequence_errors.py reads. The runs themselves: evaluation_runner.cpp.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "centerpose_track/eval/evaluation_runner.h"

namespace centerpose_track {

namespace {

// Fixed decimals; "-" for NaN (no matched prediction, no track with a pair).
std::string fixed(double v, int decimals) {
  if (!std::isfinite(v)) return "-";
  char buffer[64];
  std::snprintf(buffer, sizeof(buffer), "%.*f", decimals, v);
  return buffer;
}

std::string csvNumber(double v) {
  if (std::isnan(v)) return "nan";
  std::ostringstream out;
  out.precision(9);
  out << v;
  return out.str();
}

struct Column {
  std::string name;
  std::string (*value)(const Report&);
};

std::vector<Column> columns(const EvaluatorParams& p) {
  char iou[64], az[64], el[64];
  std::snprintf(iou, sizeof(iou), "AP@%g 3D IoU", p.iou_threshold);
  std::snprintf(az, sizeof(az), "AP az %g deg", p.azimuth_threshold_deg);
  std::snprintf(el, sizeof(el), "AP el %g deg", p.elevation_threshold_deg);
  return {
      {iou, [](const Report& r) { return fixed(r.ap_iou, 4); }},
      {az, [](const Report& r) { return fixed(r.ap_azimuth, 4); }},
      {el, [](const Report& r) { return fixed(r.ap_elevation, 4); }},
      {"2D error", [](const Report& r) { return fixed(r.mean_corner_error_norm, 4); }},
      {"consistency", [](const Report& r) { return fixed(r.consistency, 4); }},
      {"mean IoU", [](const Report& r) { return fixed(r.mean_iou, 4); }},
      {"jitter mm", [](const Report& r) { return fixed(1000.0 * r.mean_translation_jitter_m, 2); }},
      {"jitter deg", [](const Report& r) { return fixed(r.mean_rotation_jitter_deg, 3); }},
      {"matched/GT", [](const Report& r) {
         return std::to_string(r.num_matched) + "/" + std::to_string(r.num_ground_truths);
       }},
  };
}

std::string interval(const ApInterval& i) { return i.valid() ? fixed(i.low, 3) + "-" + fixed(i.high, 3) : "-"; }

// The columns of these rows: the scene interval's only when some row has one.
std::vector<Column> columns(const EvaluatorParams& p, const std::vector<RunResult>& rows) {
  std::vector<Column> cols = columns(p);
  bool any = false;
  for (const RunResult& r : rows) any = any || r.report.ap_iou_interval.valid();
  if (any) cols.push_back({"AP 95 % (scenes)", [](const Report& r) { return interval(r.ap_iou_interval); }});
  return cols;
}

}  // namespace

std::string formatTerminalTable(const std::string& title, const std::vector<RunResult>& rows,
                                const EvaluatorParams& params) {
  const std::vector<Column> cols = columns(params, rows);
  size_t label_width = 6;
  for (const RunResult& r : rows) label_width = std::max(label_width, r.run.label.size());
  std::vector<size_t> widths;
  for (const Column& c : cols) {
    size_t w = c.name.size();
    for (const RunResult& r : rows) w = std::max(w, c.value(r.report).size());
    widths.push_back(w);
  }
  std::ostringstream out;
  out << title << "\n";
  auto pad = [&](const std::string& s, size_t w, bool left) {
    const std::string fill(w > s.size() ? w - s.size() : 0, ' ');
    out << (left ? s + fill : fill + s);
  };
  pad("method", label_width, true);
  for (size_t i = 0; i < cols.size(); ++i) out << "  ", pad(cols[i].name, widths[i], false);
  out << "\n";
  for (const RunResult& r : rows) {
    pad(r.run.label, label_width, true);
    for (size_t i = 0; i < cols.size(); ++i) out << "  ", pad(cols[i].value(r.report), widths[i], false);
    out << "\n";
  }
  return out.str();
}

std::string formatMarkdownTable(const std::string& title, const std::vector<RunResult>& rows,
                                const EvaluatorParams& params, const std::vector<std::string>& notes) {
  const std::vector<Column> cols = columns(params, rows);
  std::ostringstream out;
  out << "## " << title << "\n\n| Method |";
  for (const Column& c : cols) out << " " << c.name << " |";
  out << "\n|---|";
  for (size_t i = 0; i < cols.size(); ++i) out << "---:|";
  out << "\n";
  for (const RunResult& r : rows) {
    out << "| " << r.run.label << " |";
    for (const Column& c : cols) out << " " << c.value(r.report) << " |";
    out << "\n";
  }
  out << "\n";
  for (const std::string& note : notes) out << note << "\n\n";
  return out.str();
}

std::string formatCsvTable(const std::vector<RunResult>& rows) {
  std::ostringstream out;
  out << "key,label,ap_iou,ap_azimuth,ap_elevation,corner_error_norm,consistency,mean_iou,"
         "translation_jitter_m,rotation_jitter_deg,num_frames,num_predictions,num_ground_truths,num_matched,"
         "ap_iou_low,ap_iou_high\n";
  for (const RunResult& row : rows) {
    const Report& r = row.report;
    out << row.run.key << ",\"" << row.run.label << "\"," << csvNumber(r.ap_iou) << ',' << csvNumber(r.ap_azimuth)
        << ',' << csvNumber(r.ap_elevation) << ',' << csvNumber(r.mean_corner_error_norm) << ','
        << csvNumber(r.consistency) << ',' << csvNumber(r.mean_iou) << ',' << csvNumber(r.mean_translation_jitter_m)
        << ',' << csvNumber(r.mean_rotation_jitter_deg) << ',' << r.num_frames << ',' << r.num_predictions << ','
        << r.num_ground_truths << ',' << r.num_matched << ',' << csvNumber(r.ap_iou_interval.low) << ','
        << csvNumber(r.ap_iou_interval.high) << "\n";
  }
  return out.str();
}

void addSceneIntervals(const BootstrapParams& params, double iou_threshold, EvaluationResult* result) {
  if (params.resamples <= 0) return;
  for (auto* table : {&result->table1, &result->table2})
    for (RunResult& r : *table)
      r.report.ap_iou_interval =
          bootstrapApInterval(r.records, r.report.ground_truths_per_sequence, iou_threshold, params);
  const RunResult* reference = nullptr;
  for (const RunResult& r : result->table1) reference = r.run.key == "frame_by_frame" ? &r : reference;
  char text[320];
  std::snprintf(text, sizeof(text), "AP 95 %% (scenes): the central %g %% of the AP@%g over %d resamples of the scenes "
                "with replacement (eval/bootstrap.h).", 100.0 * params.level, iou_threshold, params.resamples);
  std::string note = text;
  if (reference) {
    for (const RunResult& r : result->table1) {
      if (&r == reference) continue;
      const ApInterval d = bootstrapApDifference(r.records, reference->records,
                                                 reference->report.ground_truths_per_sequence, iou_threshold, params);
      std::snprintf(text, sizeof(text), " %s minus frame by frame: %+.4f (%+.3f to %+.3f).", r.run.label.c_str(),
                    r.report.ap_iou - reference->report.ap_iou, d.low, d.high);
      note += text;
    }
  }
  result->notes.push_back(note);
}

std::string perFrameCsvRows(const RunResult& result) {
  std::ostringstream out;
  for (size_t i = 0; i < result.records.size(); ++i) {
    const std::string& name = i < result.record_sequences.size() ? result.record_sequences[i] : std::string();
    out << ObjectronEvaluator::csvRow(result.records[i], name, result.run.key) << "\n";
  }
  return out.str();
}

bool writeEvaluation(const std::string& out_dir, const EvaluationResult& result, const EvaluatorParams& params,
                     std::string* error) {
  std::error_code ec;
  std::filesystem::create_directories(out_dir, ec);
  if (ec) {
    if (error) *error = "cannot create " + out_dir + ": " + ec.message();
    return false;
  }
  auto write = [&](const std::string& name, const std::string& text) {
    const std::string path = out_dir + "/" + name;
    std::ofstream file(path);
    file << text;
    if (!file) {
      if (error) *error = "cannot write " + path;
      return false;
    }
    return true;
  };
  const std::string title1 = kTableOneTitle, title2 = kTableTwoTitle;
  if (!result.table1.empty()) {
    if (!write("table1.md", formatMarkdownTable(title1, result.table1, params, result.notes))) return false;
    if (!write("table1.csv", formatCsvTable(result.table1))) return false;
  }
  if (!result.table2.empty()) {
    if (!write("table2.md", formatMarkdownTable(title2, result.table2, params, result.notes))) return false;
    if (!write("table2.csv", formatCsvTable(result.table2))) return false;
  }
  std::string per_frame = ObjectronEvaluator::csvHeader() + "\n";
  for (const RunResult& r : result.table1) per_frame += perFrameCsvRows(r);
  for (const RunResult& r : result.table2) {
    // A run already written under the same key (none in the default tables) is not repeated.
    bool seen = false;
    for (const RunResult& t : result.table1) seen = seen || t.run.key == r.run.key;
    if (!seen) per_frame += perFrameCsvRows(r);
  }
  return write("per_frame.csv", per_frame);
}

}  // namespace centerpose_track
