#include "reports/csv.h"

#include <cmath>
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
    for (size_t i = 0; i < header_.size(); ++i) {
      if (header_[i] == name) return static_cast<int>(i);
    }
    throw InputError(path_ + ":1", name, "column missing");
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

std::map<int, std::array<double, 3>> ReadTruth(const std::filesystem::path& path) {
  const Table t(path);
  const int frame = t.Column("frame");
  const int q[3] = {t.Column("q1_deg"), t.Column("q2_deg"), t.Column("q3_deg")};
  std::map<int, std::array<double, 3>> out;
  for (const auto& row : t.rows()) {
    const int f = t.Frame(row, frame);
    std::array<double, 3> truth;
    for (int j = 0; j < 3; ++j) truth[j] = t.Number(row, q[j]);
    if (!out.emplace(f, truth).second)
      t.Fail(row, "frame", "frame " + std::to_string(f) + " twice");
  }
  return out;
}

std::map<int, JointEstimate> ReadEstimates(const std::filesystem::path& path) {
  const Table t(path);
  const int frame = t.Column("frame");
  int q[3], status[3];
  for (int j = 0; j < 3; ++j) {
    q[j] = t.Column("q" + std::to_string(j + 1) + "_est_deg");
    status[j] = t.Column("q" + std::to_string(j + 1) + "_status");
  }
  const int ms = t.Column("ms");
  std::map<int, JointEstimate> out;
  for (const auto& row : t.rows()) {
    const int f = t.Frame(row, frame);
    JointEstimate e;
    for (int j = 0; j < 3; ++j) {
      const std::string& s = row.fields[status[j]];
      const std::string column = "q" + std::to_string(j + 1) + "_status";
      if (!ParseJointStatus(s, &e.status[j])) {
        t.Fail(row, column, "'" + s + "' is not measured, compensated or unmeasurable");
      }
      const bool empty = row.fields[q[j]].empty();
      if (empty != (e.status[j] == JointStatus::kUnmeasurable)) {
        t.Fail(row, "q" + std::to_string(j + 1) + "_est_deg",
               empty ? "empty, but the status says " + s
                     : "a number, but the status says unmeasurable");
      }
      if (!empty) e.q_deg[j] = t.Number(row, q[j]);
    }
    e.times.total_ms = t.Number(row, ms);
    if (!out.emplace(f, e).second) t.Fail(row, "frame", "frame " + std::to_string(f) + " twice");
  }
  return out;
}

}  // namespace cylpose::reports
