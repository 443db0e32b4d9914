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
  // A run of a given simulated duration with a varying step (the adaptive step): progress is
  // the time reached, from `first_time` (s) on.
  static ProgressBar for_time(double end_time, bool enabled, double first_time);
  void update(long done);  // cheap: redraws at most a few times per second
  void update_time(double time, long step);
  void finish();

 private:
  void draw(long done, const char* label);
  long total_, first_;
  double end_time_ = 0;  // > 0: the time mode (total_ counts millionths of it)
  bool enabled_, tty_;
  int last_percent_ = -1;
  std::chrono::steady_clock::time_point start_, last_draw_;
};

}  // namespace sph
