// Axis ranges and ticks chosen from the data: whole decades on a log axis (a labelled
// tick per decade, minor ticks at 2..9 times each), round steps on a linear one.
#pragma once

#include <string>
#include <vector>

namespace sph::plot {

struct Tick {
  double value;
  double at;          // along the axis: 0 at its low end, 1 at its high end
  bool major;         // decades and linear steps; the 2..9 ticks of a log axis are minor
  std::string label;  // empty on minor ticks
};

// Positions are kept as whole decades or whole steps rather than as the end values, so an
// axis reaching 1e-320 or 1e308 still places its ticks and points without overflow.
struct Axis {
  bool log = false;
  double low = 0, high = 1;    // the range shown, in data units
  std::vector<Tick> ticks;     // ascending
  // 0 at `low`, 1 at `high`, linear in log10(v) on a log axis (v > 0 there).
  double fraction(double v) const;

  double first = 0, count = 1;  // the low end and the span, in decades or in steps
  double step = 1;              // linear axes: the distance between ticks
};

// The whole decades around [min, max] (0 < min <= max, both finite). Data all on one
// exact decade gets a decade either side, so it sits mid-axis rather than on both ends.
Axis log_axis(double min, double max);
// Ticks 1, 2 or 5 times a power of ten apart, about `target_ticks` of them, the range
// widened to whole steps; equal ends are widened by 10% (by 1 around zero).
Axis linear_axis(double min, double max, int target_ticks);

// "1e-2", "1e0", "1e3": the label of the decade 10^exponent.
std::string decade_label(int exponent);

}  // namespace sph::plot
