#include "runner/progress.h"

#include <unistd.h>

#include <string>

namespace sph {

ProgressBar::ProgressBar(long total, bool enabled, long first)
    : total_(total > 0 ? total : 1), first_(first), enabled_(enabled), tty_(isatty(fileno(stderr))),
      start_(std::chrono::steady_clock::now()), last_draw_(start_) {}

void ProgressBar::update(long done) {
  if (!enabled_) return;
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
  std::fprintf(stderr, "%s[%s] %3d%%  step %ld/%ld  %.1fs elapsed, ~%.1fs left%s", tty_ ? "\r" : "", bar.c_str(),
               percent, done, total_, elapsed, left, tty_ ? "  " : "\n");
  std::fflush(stderr);
}

void ProgressBar::finish() {
  if (enabled_ && tty_) std::fprintf(stderr, "\n");
}

}  // namespace sph
