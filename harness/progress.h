#pragma once
// A progress line on a terminal (frames done, frames/s, time left), nothing otherwise (CI,
// pipes): long work shows progress to a person and stays quiet in logs.

#include <chrono>

namespace cylpose::harness {

class Progress {
 public:
  explicit Progress(int total);
  ~Progress();  // ends the line
  Progress(const Progress&) = delete;
  Progress& operator=(const Progress&) = delete;

  void Update(int done) const;

 private:
  int total_;
  bool tty_;
  std::chrono::steady_clock::time_point start_;
};

}  // namespace cylpose::harness
