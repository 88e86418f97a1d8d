#include "harness/journal.h"

#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "harness/fingerprint.h"

namespace cylpose::harness {
namespace fs = std::filesystem;
using reports::ErrorRow;
using reports::ErrorsCsvHeader;
using reports::ErrorsCsvRow;
using reports::ReadErrors;

Journal::Journal(const fs::path& out_dir, const std::string& fingerprint, int num_methods,
                 bool resume)
    : dir_(out_dir / ".resume") {
  const fs::path run = dir_ / "run.json", errors = dir_ / "errors.csv";
  std::error_code error;
  if (resume && fs::exists(run, error)) {
    RefuseAnotherRun(run, fingerprint, "evaluation",
                     "evaluate without --resume to start this one afresh");
    // Keep whole lines only: a kill can leave the last one cut.
    std::string text = ReadFileBytes(errors);
    text.resize(text.rfind('\n') == std::string::npos ? 0 : text.rfind('\n') + 1);
    if (!text.empty()) {
      WriteFileAtomically(errors, text);
      std::map<int, std::vector<ErrorRow>> rows;
      for (ErrorRow& row : ReadErrors(errors)) rows[row.frame].push_back(std::move(row));
      for (auto& [frame, r] : rows) {
        if (static_cast<int>(r.size()) == num_methods) finished_[frame] = std::move(r);
      }
    }
  } else {
    fs::remove_all(dir_, error);
  }
  fs::create_directories(dir_);
  // Rewritten with the frames kept, so that a cut frame's rows are gone before more come.
  std::string kept = ErrorsCsvHeader() + "\n";
  for (const auto& [frame, r] : finished_) {
    for (const ErrorRow& row : r) kept += ErrorsCsvRow(row) + "\n";
  }
  WriteFileAtomically(errors, kept);
  WriteFileAtomically(run, fingerprint + "\n");
  rows_.open(errors, std::ios::app | std::ios::binary);
  if (!rows_) throw InputError(errors.string(), "", "cannot open for writing");
}

void Journal::Append(const std::vector<ErrorRow>& rows) {
  std::string text;
  for (const ErrorRow& row : rows) text += ErrorsCsvRow(row) + "\n";
  const std::lock_guard<std::mutex> lock(mutex_);
  rows_ << text;
  rows_.flush();
}

void Journal::Remove() {
  rows_.close();
  std::error_code error;
  fs::remove_all(dir_, error);
}

}  // namespace cylpose::harness
