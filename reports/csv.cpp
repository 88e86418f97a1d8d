#include "reports/csv.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <vector>

#include "core/error.h"

namespace cylpose::reports {
namespace {

std::vector<std::string> Split(const std::string& line) {
  std::vector<std::string> out;
  std::string field;
  std::stringstream s(line);
  while (std::getline(s, field, ',')) out.push_back(field);
  if (!line.empty() && line.back() == ',') out.emplace_back();
  return out;
}

// A CSV read by column names; Get() names file, line and column in its errors.
class Table {
 public:
  explicit Table(const std::filesystem::path& path) : path_(path.string()) {
    std::ifstream file(path);
    if (!file) throw InputError(path_, "", "file not found");
    std::string line;
    if (!std::getline(file, line)) throw InputError(path_, "", "empty file");
    header_ = Split(line);
    for (int n = 2; std::getline(file, line); ++n) {
      if (!line.empty() && line.back() == '\r') line.pop_back();
      if (line.empty()) continue;
      rows_.push_back({n, Split(line)});
      if (rows_.back().fields.size() != header_.size()) {
        throw InputError(path_ + ":" + std::to_string(n), "",
                         "has " + std::to_string(rows_.back().fields.size()) +
                             " fields, the header " + std::to_string(header_.size()));
      }
    }
  }

  int Column(const std::string& name) const {
    const int column = OptionalColumn(name);
    if (column < 0) throw InputError(path_ + ":1", name, "column missing");
    return column;
  }
  // -1 when there is no such column.
  int OptionalColumn(const std::string& name) const {
    for (size_t i = 0; i < header_.size(); ++i) {
      if (header_[i] == name) return static_cast<int>(i);
    }
    return -1;
  }

  struct Row {
    int line;
    std::vector<std::string> fields;
  };
  const std::vector<Row>& rows() const { return rows_; }

  [[noreturn]] void Fail(const Row& row, const std::string& column, const std::string& what) const {
    throw InputError(path_ + ":" + std::to_string(row.line), column, what);
  }

  double Number(const Row& row, int column) const {
    const std::string& text = row.fields[column];
    size_t used = 0;
    double value = 0;
    try {
      value = std::stod(text, &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != text.size() || !std::isfinite(value)) {
      Fail(row, header_[column], "'" + text + "' is not a finite number");
    }
    return value;
  }

  int Frame(const Row& row, int column) const {
    const double f = Number(row, column);
    if (f < 0 || f != std::floor(f) || f > 1e9)
      Fail(row, header_[column], "must be a frame number");
    return static_cast<int>(f);
  }

 private:
  std::string path_;
  std::vector<std::string> header_;
  std::vector<Row> rows_;
};

}  // namespace

std::map<int, JointDeg> ReadTruth(const std::filesystem::path& path) {
  const Table t(path);
  const int frame = t.Column("frame");
  std::array<int, kMaxJoints> q;
  for (int j = 0; j < kMaxJoints; ++j) {
    const std::string name = "q" + std::to_string(j + 1) + "_deg";
    q[j] = j < kPaperJoints ? t.Column(name) : t.OptionalColumn(name);
  }
  std::map<int, JointDeg> out;
  for (const auto& row : t.rows()) {
    const int f = t.Frame(row, frame);
    JointDeg truth = kNoJointDeg;
    for (int j = 0; j < kMaxJoints; ++j) {
      if (q[j] >= 0) truth[j] = t.Number(row, q[j]);
    }
    if (!out.emplace(f, truth).second)
      t.Fail(row, "frame", "frame " + std::to_string(f) + " twice");
  }
  return out;
}

namespace {

// The estimate columns qN_est_deg, qN_status, ms and qN_sigma_deg of a row of estimates.csv or
// errors.csv; q4..q6 and the sigmas are optional.
struct EstimateColumns {
  explicit EstimateColumns(const Table& t) {
    for (int j = 0; j < kMaxJoints; ++j) {
      const std::string n = "q" + std::to_string(j + 1);
      q[j] = j < kPaperJoints ? t.Column(n + "_est_deg") : t.OptionalColumn(n + "_est_deg");
      status[j] = j < kPaperJoints ? t.Column(n + "_status") : t.OptionalColumn(n + "_status");
      if ((q[j] < 0) != (status[j] < 0)) {
        t.Column(q[j] < 0 ? n + "_est_deg" : n + "_status");  // throws, naming the missing one
      }
      sigma[j] = t.OptionalColumn(n + "_sigma_deg");
    }
    ms = t.Column("ms");
    camera[0] = t.OptionalColumn("camera_rotation_deg");
    camera[1] = t.OptionalColumn("camera_translation_mm");
    camera[2] = t.OptionalColumn("camera_chi2");
  }
  JointEstimate Read(const Table& t, const Table::Row& row) const;
  std::array<int, kMaxJoints> q, status, sigma;
  int ms;
  std::array<int, 3> camera;  // model_fit's camera refinement, optional
};

JointEstimate EstimateColumns::Read(const Table& t, const Table::Row& row) const {
  JointEstimate e;
  for (int j = 0; j < kMaxJoints; ++j) {
    if (q[j] < 0) continue;
    const std::string& s = row.fields[status[j]];
    const bool empty = row.fields[q[j]].empty();
    const std::string n = "q" + std::to_string(j + 1);
    if (j >= kPaperJoints && s.empty() && empty) continue;  // not estimated by this method
    if (!ParseJointStatus(s, &e.status[j])) {
      t.Fail(row, n + "_status", "'" + s + "' is not measured, compensated or unmeasurable");
    }
    if (empty != (e.status[j] == JointStatus::kUnmeasurable)) {
      t.Fail(
          row, n + "_est_deg",
          empty ? "empty, but the status says " + s : "a number, but the status says unmeasurable");
    }
    if (!empty) e.q_deg[j] = t.Number(row, q[j]);
    if (j >= kPaperJoints) e.num_joints = kMaxJoints;
    if (sigma[j] >= 0 && !row.fields[sigma[j]].empty()) {
      e.sigma_deg[j] = t.Number(row, sigma[j]);
      if (e.sigma_deg[j] < 0) t.Fail(row, n + "_sigma_deg", "must be >= 0");
    }
  }
  e.times.total_ms = t.Number(row, ms);
  double* value[3] = {&e.camera_rotation_deg, &e.camera_translation_mm, &e.camera_chi2};
  for (int k = 0; k < 3; ++k) {
    if (camera[k] >= 0 && !row.fields[camera[k]].empty()) *value[k] = t.Number(row, camera[k]);
  }
  return e;
}

// `value` printed with `decimals` decimals and read back: exactly what a CSV reader gets.
double AsWritten(double value, int decimals) {
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return std::strtod(text, nullptr);
}

std::string Fixed(double value, int decimals) {
  if (!std::isfinite(value)) return "";  // unmeasurable: an empty field, never 0 or NaN
  char text[64];
  std::snprintf(text, sizeof text, "%.*f", decimals, value);
  return text;
}

// ",q<first>_<suffix>,...,q<last>_<suffix>" (joints numbered from 1).
std::string JointColumns(int first, int last, const std::string& suffix) {
  std::string out;
  for (int j = first; j <= last; ++j) out += ",q" + std::to_string(j) + "_" + suffix;
  return out;
}

// Joints [first, last)'s estimate fields, then their status fields; both empty for a joint the
// method does not estimate.
std::string EstimateFields(const JointEstimate& e, int first, int last) {
  std::string q, status;
  for (int j = first; j < last; ++j) {
    const bool estimated = j < e.num_joints;
    q += "," + (estimated ? Fixed(e.q_deg[j], 6) : "");
    status += std::string(",") + (estimated ? ToString(e.status[j]) : "");
  }
  return q + status;
}

// model_fit's camera refinement: the largest correction and the Wald statistic, empty without.
std::string CameraFields(const JointEstimate& e) {
  return "," + Fixed(e.camera_rotation_deg, 4) + "," + Fixed(e.camera_translation_mm, 3) + "," +
         Fixed(e.camera_chi2, 1);
}

std::string SigmaFields(const JointEstimate& e) {
  std::string out;
  for (double s : e.sigma_deg) out += "," + Fixed(s, 6);
  return out;
}

}  // namespace

std::map<int, JointEstimate> ReadEstimates(const std::filesystem::path& path) {
  const Table t(path);
  const int frame = t.Column("frame");
  const EstimateColumns columns(t);
  std::map<int, JointEstimate> out;
  for (const auto& row : t.rows()) {
    const int f = t.Frame(row, frame);
    if (!out.emplace(f, columns.Read(t, row)).second)
      t.Fail(row, "frame", "frame " + std::to_string(f) + " twice");
  }
  return out;
}

std::string EstimatesCsvHeader(int num_joints) {
  std::string h =
      "frame,q1_est_deg,q2_est_deg,q3_est_deg,q1_status,q2_status,q3_status,ms,"
      "link2_points,link3_points,link5_points";
  if (num_joints > kPaperJoints) {
    h += JointColumns(4, kMaxJoints, "est_deg") + JointColumns(4, kMaxJoints, "status") +
         JointColumns(1, kMaxJoints, "sigma_deg") +
         ",camera_rotation_deg,camera_translation_mm,camera_chi2";
  }
  return h + ",note";
}

std::string EstimatesCsvRow(int frame, const JointEstimate& e) {
  std::string line = std::to_string(frame) + EstimateFields(e, 0, kPaperJoints);
  line += "," + Fixed(e.times.total_ms, 3);
  for (PaperLink link : kPaintedLinks) line += "," + std::to_string(e.filtered_points[link]);
  if (e.num_joints > kPaperJoints) {
    line += EstimateFields(e, kPaperJoints, kMaxJoints) + SigmaFields(e) + CameraFields(e);
  }
  // Why a joint is unmeasurable (or a warning), as one field: no quoting, so the separators
  // a note may hold become '; ' and ' '.
  std::string note = e.note;
  for (char& c : note) {
    if (c == ',') c = ';';
    if (c == '\n' || c == '\r' || c == '"') c = c == '"' ? '\'' : ' ';
  }
  return line + "," + note;
}

ErrorRow MakeErrorRow(int frame, const std::string& method, const JointDeg& truth,
                      const JointEstimate& estimate, int link2_visible_points, int swept_joint,
                      const PerLinkFraction& visible_fraction) {
  ErrorRow row;
  row.frame = frame;
  row.method = method;
  row.estimate.num_joints = estimate.num_joints;
  for (int j = 0; j < kMaxJoints; ++j) {
    row.truth_deg[j] = std::isfinite(truth[j]) ? AsWritten(truth[j], 6) : kNaN;
    if (j >= estimate.num_joints) continue;
    row.estimate.status[j] = estimate.status[j];
    if (estimate.status[j] != JointStatus::kUnmeasurable) {
      row.estimate.q_deg[j] = AsWritten(estimate.q_deg[j], 6);
    }
    if (std::isfinite(estimate.sigma_deg[j])) {
      row.estimate.sigma_deg[j] = AsWritten(estimate.sigma_deg[j], 6);
    }
  }
  row.estimate.times.total_ms = AsWritten(estimate.times.total_ms, 3);
  const double camera[3] = {estimate.camera_rotation_deg, estimate.camera_translation_mm,
                            estimate.camera_chi2};
  double* written[3] = {&row.estimate.camera_rotation_deg, &row.estimate.camera_translation_mm,
                        &row.estimate.camera_chi2};
  for (int k = 0; k < 3; ++k) {
    *written[k] = std::isfinite(camera[k]) ? AsWritten(camera[k], k == 0   ? 4
                                                                  : k == 1 ? 3
                                                                           : 1)
                                           : kNaN;
  }
  row.link2_visible_points = link2_visible_points;
  row.swept_joint = swept_joint;
  for (int l = 1; l <= kNumPaperLinks; ++l) {
    const double v = visible_fraction[l];
    row.visible_fraction[l] = std::isfinite(v) ? AsWritten(v, 6) : kNaN;
  }
  return row;
}

namespace {

// ",link1_visible_fraction,...,link8_visible_fraction".
std::string FractionColumns() {
  std::string out;
  for (int l = 1; l <= kNumPaperLinks; ++l) {
    out += ",link" + std::to_string(l) + "_visible_fraction";
  }
  return out;
}

}  // namespace

std::string ErrorsCsvHeader() {
  return "frame,method,q1_true_deg,q2_true_deg,q3_true_deg,q1_est_deg,q2_est_deg,q3_est_deg,"
         "q1_status,q2_status,q3_status,ms,link2_visible_points,swept_joint" +
         JointColumns(4, kMaxJoints, "true_deg") + JointColumns(4, kMaxJoints, "est_deg") +
         JointColumns(4, kMaxJoints, "status") + JointColumns(1, kMaxJoints, "sigma_deg") +
         ",camera_rotation_deg,camera_translation_mm,camera_chi2" + FractionColumns();
}

std::string ErrorsCsvRow(const ErrorRow& r) {
  std::string line = std::to_string(r.frame) + "," + r.method;
  for (int j = 0; j < kPaperJoints; ++j) line += "," + Fixed(r.truth_deg[j], 6);
  line += EstimateFields(r.estimate, 0, kPaperJoints);
  line += "," + Fixed(r.estimate.times.total_ms, 3) + "," + std::to_string(r.link2_visible_points) +
          "," + std::to_string(r.swept_joint);
  for (int j = kPaperJoints; j < kMaxJoints; ++j) line += "," + Fixed(r.truth_deg[j], 6);
  line += EstimateFields(r.estimate, kPaperJoints, kMaxJoints) + SigmaFields(r.estimate) +
          CameraFields(r.estimate);
  for (int l = 1; l <= kNumPaperLinks; ++l) line += "," + Fixed(r.visible_fraction[l], 6);
  return line;
}

std::vector<ErrorRow> ReadErrors(const std::filesystem::path& path) {
  const Table t(path);
  const int frame = t.Column("frame"), method = t.Column("method");
  const int link2 = t.Column("link2_visible_points"), swept = t.Column("swept_joint");
  std::array<int, kMaxJoints> truth;
  for (int j = 0; j < kMaxJoints; ++j) {
    const std::string name = "q" + std::to_string(j + 1) + "_true_deg";
    truth[j] = j < kPaperJoints ? t.Column(name) : t.OptionalColumn(name);
  }
  const EstimateColumns columns(t);
  std::array<int, kNumPaperLinks + 1> fraction{};
  for (int l = 1; l <= kNumPaperLinks; ++l) {
    fraction[l] = t.OptionalColumn("link" + std::to_string(l) + "_visible_fraction");
  }
  std::vector<ErrorRow> out;
  for (const auto& row : t.rows()) {
    ErrorRow r;
    for (int l = 1; l <= kNumPaperLinks; ++l) {
      if (fraction[l] < 0 || row.fields[fraction[l]].empty()) continue;
      const double v = t.Number(row, fraction[l]);
      if (!(v >= 0 && v <= 1)) {
        t.Fail(row, "link" + std::to_string(l) + "_visible_fraction", "must be in [0, 1]");
      }
      r.visible_fraction[l] = v;
    }
    r.frame = t.Frame(row, frame);
    r.method = row.fields[method];
    if (r.method.empty()) t.Fail(row, "method", "empty");
    r.truth_deg = kNoJointDeg;
    for (int j = 0; j < kMaxJoints; ++j) {
      // q4..q6's truth may be empty: a recording that knows only the paper's joints.
      if (truth[j] >= 0 && !(j >= kPaperJoints && row.fields[truth[j]].empty())) {
        r.truth_deg[j] = t.Number(row, truth[j]);
      }
    }
    r.estimate = columns.Read(t, row);
    r.link2_visible_points = t.Frame(row, link2);  // a count: the same rule as a frame number
    const double s = t.Number(row, swept);
    if (s != 0 && s != 1 && s != 2 && s != 3 && s != 4 && s != 5 && s != 6)
      t.Fail(row, "swept_joint", "must be 0 to 6");
    r.swept_joint = static_cast<int>(s);
    out.push_back(r);
  }
  return out;
}

}  // namespace cylpose::reports
