// A progress bar with an estimate of the time left, on standard error.
#pragma once

#include <chrono>
#include <cstdio>

namespace sph {

class ProgressBar {
 public:
  ProgressBar(long total, bool enabled);
  void update(long done);  // cheap: redraws at most a few times per second
  void finish();

 private:
  long total_;
  bool enabled_, tty_;
  int last_percent_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace sph
