#include "experiments/analysis/format.hpp"

#include <cmath>
#include <cstdio>

namespace foresight::experiments {

std::string sig(double v, int digits) {
  if (!std::isfinite(v)) return "–";
  if (v == 0) return "0";
  const double a = std::fabs(v);
  char b[64];
  if (a < 1e-4 || a >= 1e6) {
    std::snprintf(b, sizeof b, "%.*e", digits - 1, v);
    return b;
  }
  // Decimals so that `digits` significant digits show; whole digits are never cut.
  const int mag = static_cast<int>(std::floor(std::log10(a)));
  int decimals = std::max(0, digits - 1 - mag);
  std::snprintf(b, sizeof b, "%.*f", decimals, v);
  std::string s = b;
  // Rounding may have gained a digit (9.996 -> "10.00"): drop the extra decimal.
  if (decimals > 0 && std::floor(std::log10(std::fabs(std::stod(s)))) > mag) {
    std::snprintf(b, sizeof b, "%.*f", --decimals, v);
    s = b;
  }
  if (s.find('.') != std::string::npos) {
    while (s.back() == '0') s.pop_back();
    if (s.back() == '.') s.pop_back();
  }
  return s == "-0" ? "0" : s;
}

TimeUnit time_unit(double ms) {
  const double a = std::fabs(ms);
  if (a >= 1000) return {"s", 1000};
  if (a >= 1 || a == 0) return {"ms", 1};
  if (a >= 1e-3) return {"µs", 1e-3};
  return {"ns", 1e-6};
}

std::string duration_ms(double ms, int digits) {
  if (!std::isfinite(ms)) return "–";
  TimeUnit u = time_unit(ms);
  std::string s = sig(ms / u.ms, digits);
  // 999.96 µs rounds to "1000 µs": say "1 ms".
  if (u.ms < 1000 && std::fabs(std::stod(s)) >= 1000) {
    u = time_unit(u.ms * 1000);
    s = sig(ms / u.ms, digits);
  }
  return s + " " + u.name;
}

std::string p_value(double p) {
  if (!std::isfinite(p)) return "–";
  if (p < 0.001) return "< 0.001";
  char b[32];
  std::snprintf(b, sizeof b, "%.3f", p);
  return b;
}

}  // namespace foresight::experiments
