// The risk models of the foundation (DESIGN.md §1).
//
// snapshot     : one layer; each tracked obstacle's current estimated cell
//                is blocked (the classic A* baseline: obstacles where they
//                were last seen).
// swept        : one layer; every cell inside the gate of any predicted
//                position over ticks 0..H is blocked.
// arrival_time : layers 0..H; a cell reached after g moves is judged against
//                the forecast at tick t0 + g (the natural reading of the
//                paper's UKF-A*). With `swap_guard` layer g also holds the
//                gates of tick t0 + g - 1, so a move into a cell an obstacle
//                is just leaving (a swap) is avoided too. Beyond the horizon
//                (g > H) cells are free of dynamic obstacles (`beyond` =
//                "free") or judged against the last layer ("last").
// Parameters: horizon H (ticks, typ. 5-20), gate_probability p (typ. 0.9-0.99),
// max_radius (cells).
#pragma once

#include "planners/risk.hpp"

namespace foresight::planners {

class SnapshotRisk final : public RiskModel {
 public:
  int horizon() const override { return 0; }
  bool timed() const override { return false; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;
};

class SweptRisk final : public RiskModel {
 public:
  explicit SweptRisk(const Params& p);
  int horizon() const override { return horizon_; }
  bool timed() const override { return false; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;

 private:
  int horizon_;
  double gamma_;
  int max_radius_;
};

class ArrivalTimeRisk final : public RiskModel {
 public:
  explicit ArrivalTimeRisk(const Params& p);
  int horizon() const override { return horizon_; }
  bool timed() const override { return true; }
  void build(const Grid& grid, const Forecast& f, RiskMap& out) const override;

 private:
  int horizon_;
  double gamma_;
  int max_radius_;
  bool swap_guard_;
  bool beyond_last_;
};

}  // namespace foresight::planners
