// Numbers for people: significant digits instead of fixed decimals, times
// with the unit that keeps them readable (ns, µs, ms, s), p-values bounded
// below at the precision a table can claim ("< 0.001").
#pragma once

#include <string>

namespace foresight::experiments {

/// `v` with `digits` significant digits (trailing zeros dropped), plain
/// notation from 1e-4 to 1e6, otherwise "1.23e+07"; "–" for NaN/inf.
/// sig(0.000123456) = "0.000123"; whole digits are never rounded away
std::string sig(double v, int digits = 3);

/// A duration given in milliseconds in the unit that puts it in [1, 1000):
/// "850 ns", "12.3 µs", "4.56 ms", "1.23 s" (`digits` significant digits).
std::string duration_ms(double ms, int digits = 3);

/// The unit duration_ms would choose for `ms` and its size in ms:
/// {"µs", 1e-3} for 0.0123.
struct TimeUnit {
  const char* name;
  double ms;
};
TimeUnit time_unit(double ms);

/// A p-value: "< 0.001" below 0.001, else three decimals ("0.012"); "–" for NaN.
std::string p_value(double p);

}  // namespace foresight::experiments
