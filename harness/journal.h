#pragma once
// What `cylpose evaluate` has finished, kept while it runs so that an interrupted or killed run
// can be completed with --resume without redoing finished frames. In <out>/.resume/: run.json
// (what the run evaluates, to refuse resuming a different one) and errors.csv (errors.csv's
// rows, appended a whole frame at a time and flushed). A kill can cut only the last write: on
// opening, anything after the last newline and any frame with fewer rows than methods are
// dropped, and those frames are evaluated again. Removed once the evaluation is written.

#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <vector>

#include "reports/csv.h"

namespace cylpose::harness {

class Journal {
 public:
  using ErrorRow = reports::ErrorRow;

  // `fingerprint` says what the run evaluates (one line of JSON). Without `resume` any old
  // journal is discarded; with it, a journal of another fingerprint is an InputError naming
  // run.json, and its finished frames are kept.
  Journal(const std::filesystem::path& out_dir, const std::string& fingerprint, int num_methods,
          bool resume);

  // frame -> its rows (one per method, in method order), of the frames already finished.
  const std::map<int, std::vector<ErrorRow>>& finished() const { return finished_; }
  // Appends one frame's rows; safe from several threads.
  void Append(const std::vector<ErrorRow>& rows);
  // Removes the journal (the evaluation is written).
  void Remove();

 private:
  std::filesystem::path dir_;
  std::map<int, std::vector<ErrorRow>> finished_;
  std::ofstream rows_;
  std::mutex mutex_;
};

}  // namespace cylpose::harness
