#include "experiments/rows.hpp"

#include <algorithm>
#include <cmath>

namespace foresight::experiments {

double median(std::vector<float>& v) {
  if (v.empty()) return std::nan("");
  const size_t h = v.size() / 2;
  std::nth_element(v.begin(), v.begin() + static_cast<long>(h), v.end());
  double m = v[h];
  if (v.size() % 2 == 0) m = 0.5 * (m + *std::max_element(v.begin(), v.begin() + static_cast<long>(h)));
  return m;
}

}  // namespace foresight::experiments
