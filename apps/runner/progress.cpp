#include "runner/progress.h"

#include <unistd.h>

#include <algorithm>
#include <string>

namespace sph {

ProgressBar::ProgressBar(long total, bool enabled, long first)
    : total_(total > 0 ? total : 1), first_(first), enabled_(enabled), tty_(isatty(fileno(stderr))),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

ProgressBar ProgressBar::for_time(double end_time, bool enabled, double first_time) {
  constexpr long kParts = 1000000;
  ProgressBar bar(kParts, enabled, static_cast<long>(kParts * first_time / end_time));
  bar.end_time_ = end_time;
  return bar;
}

void ProgressBar::update(long done) {
  if (!enabled_) return;
  char label[64];
  std::snprintf(label, sizeof label, "step %ld/%ld", done, total_);
  draw(done, label);
}

void ProgressBar::update_time(double time, long step) {
  if (!enabled_) return;
  char label[96];
  std::snprintf(label, sizeof label, "t %.4g/%.4g s, step %ld", time, end_time_, step);
  draw(std::min(total_, static_cast<long>(total_ * (time / end_time_))), label);
}

void ProgressBar::draw(long done, const char* label) {
  const auto now = std::chrono::steady_clock::now();
  const int percent = static_cast<int>(100 * done / total_);
  // On a terminal redraw in place up to 5 times a second; in a log, one line per 10%.
  if (tty_) {
    if (now - last_draw_ < std::chrono::milliseconds(200) && done < total_) return;
  } else if (percent / 10 == last_percent_ / 10 && done < total_) {
    return;
  }
  last_draw_ = now;
  last_percent_ = percent;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double left = done > first_ ? elapsed * (total_ - done) / (done - first_) : 0;
  constexpr int width = 30;
  const int filled = static_cast<int>(width * done / total_);
  std::string bar(filled, '#');
  bar.resize(width, '.');
  std::fprintf(stderr, "%s[%s] %3d%%  %s  %.1fs elapsed, ~%.1fs left%s", tty_ ? "\r" : "", bar.c_str(), percent,
               label, elapsed, left, tty_ ? "  " : "\n");
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (enabled_ && tty_) std::fprintf(stderr, "\n");
}

}  // namespace sph
