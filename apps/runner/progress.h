// A progress bar with an estimate of the time left, on standard error.
#pragma once

#include <chrono>
#include <cstdio>

namespace sph {

class ProgressBar {
 public:
  // `first`: the step the run starts from (a resumed run), so the time left is estimated
  // from the steps this process has done.
  ProgressBar(long total, bool enabled, long first = 0);
  void update(long done);  // cheap: redraws at most a few times per second
  void finish();

 private:
  long total_, first_;
  bool enabled_, tty_;
  int last_percent_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace sph
