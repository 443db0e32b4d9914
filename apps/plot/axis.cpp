#include "plot/axis.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>

namespace sph::plot {
namespace {

// 10^exponent as the decimal literal reads, exactly rounded (std::pow need not be).
double decade(int exponent) { return std::strtod(("1e" + std::to_string(exponent)).c_str(), nullptr); }

// The exponent of the decade at or below v, robust to log10 rounding next to a power of ten.
int decade_below(double v) {
  int e = static_cast<int>(std::floor(std::log10(v)));
  if (decade(e) > v) --e;
  if (decade(e + 1) <= v) ++e;
  return e;
}

// A tick label for a linear axis with ticks `step` = m 10^power apart (m = 1, 2 or 5):
// plain decimals with just enough places, or a short exponent form for huge or tiny values.
std::string linear_label(double v, int power, double largest) {
  char text[64];
  const int magnitude = largest > 0 ? static_cast<int>(std::floor(std::log10(largest))) : 0;
  if (magnitude < 6 && power >= -4) {
    std::snprintf(text, sizeof text, "%.*f", std::max(0, -power), v);
    return text;
  }
  const int digits = std::clamp(magnitude - power + 1, 1, 17);
  std::snprintf(text, sizeof text, "%.*e", digits - 1, v);
  // "2.50e+06" -> "2.5e6", matching the decade labels.
  std::string s = text;
  const std::size_t e = s.find('e');
  std::string mantissa = s.substr(0, e);
  if (mantissa.find('.') != std::string::npos) {
    mantissa.erase(mantissa.find_last_not_of('0') + 1);
    if (mantissa.back() == '.') mantissa.pop_back();
  }
  return mantissa + "e" + std::to_string(std::atoi(s.c_str() + e + 1));
}

}  // namespace

double Axis::fraction(double v) const {
  if (log) return (std::log10(v) - first) / count;
  return (v / step - first) / count;
}

std::string decade_label(int exponent) { return "1e" + std::to_string(exponent); }

Axis log_axis(double min, double max) {
  if (!(min > 0) || !(min <= max) || !std::isfinite(max))
    throw std::invalid_argument("log axis: the range must be finite and positive");
  int lo = decade_below(min);
  int hi = decade_below(max);
  if (decade(hi) < max) ++hi;
  if (lo == hi) {
    --lo;
    ++hi;
  }
  Axis axis;
  axis.log = true;
  axis.first = lo;
  axis.count = hi - lo;
  axis.low = decade(lo);
  axis.high = decade(hi);
  for (int e = lo; e <= hi; ++e) {
    axis.ticks.push_back({decade(e), (e - lo) / axis.count, true, decade_label(e)});
    if (e == hi) break;
    for (int m = 2; m <= 9; ++m)
      axis.ticks.push_back({m * decade(e), (e - lo + std::log10(m)) / axis.count, false, ""});
  }
  return axis;
}

Axis linear_axis(double min, double max, int target_ticks) {
  if (!std::isfinite(min) || !std::isfinite(max) || min > max)
    throw std::invalid_argument("linear axis: the range must be finite");
  if (max - min <= 1e-12 * std::max(std::abs(min), std::abs(max))) {
    const double widen = min != 0 ? 0.1 * std::abs(min) : 1.0;
    min -= widen;
    max += widen;
  }
  // Divided before subtracting, so ends near the largest doubles do not overflow.
  const double raw = max / std::max(target_ticks, 1) - min / std::max(target_ticks, 1);
  int power = static_cast<int>(std::floor(std::log10(raw)));
  const double unit = decade(power);
  const double m = raw / unit;
  const double multiple = m <= 1 ? 1 : m <= 2 ? 2 : m <= 5 ? 5 : 10;
  if (multiple == 10) ++power;
  Axis axis;
  axis.step = multiple == 10 ? decade(power) : multiple * unit;
  // The slack keeps a rounding error (1.1 / 0.1 = 11.000000000000002) from adding a step.
  const double lo = std::floor(min / axis.step + 1e-9), hi = std::ceil(max / axis.step - 1e-9);
  axis.first = lo;
  axis.count = hi - lo;
  axis.low = lo * axis.step;
  axis.high = hi * axis.step;
  const double largest = std::max(std::abs(axis.low), std::abs(axis.high));
  for (double k = lo; k <= hi; ++k) {
    const double v = k == 0 ? 0.0 : k * axis.step;  // an exact zero, never "-0"
    axis.ticks.push_back({v, (k - lo) / axis.count, true, linear_label(v, power, largest)});
  }
  return axis;
}

}  // namespace sph::plot
