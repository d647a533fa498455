// A* against an independent Dijkstra, known answers, statuses and limits.
#include <gtest/gtest.h>

#include <cmath>
#include <queue>

#include <boost/random/bernoulli_distribution.hpp>
#include <boost/random/uniform_int_distribution.hpp>

#include "core/random.hpp"
#include "planners/astar.hpp"

using namespace foresight;
using namespace foresight::planners;

namespace {

// Textbook Dijkstra with std::priority_queue, written independently of A*.
double dijkstra(const Grid& g, Cell s, Cell t) {
  std::vector<double> dist(static_cast<size_t>(g.size()), INFINITY);
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<>> q;
  dist[static_cast<size_t>(g.index(s))] = 0;
  q.push({0, g.index(s)});
  while (!q.empty()) {
    auto [d, i] = q.top();
    q.pop();
    if (d > dist[static_cast<size_t>(i)]) continue;
    const Cell c = g.cell(i);
    for (int dy = -1; dy <= 1; ++dy)
      for (int dx = -1; dx <= 1; ++dx) {
        if (!dx && !dy) continue;
        const bool diag = dx && dy;
        if (diag && g.connectivity() == Connectivity::four) continue;
        const Cell n{c.x + dx, c.y + dy};
        if (!g.free(n)) continue;
        if (diag && (!g.free({c.x + dx, c.y}) || !g.free({c.x, c.y + dy}))) continue;
        const double nd = d + (diag ? std::sqrt(2.0) : 1.0);
        if (nd < dist[static_cast<size_t>(g.index(n))]) {
          dist[static_cast<size_t>(g.index(n))] = nd;
          q.push({nd, g.index(n)});
        }
      }
  }
  return dist[static_cast<size_t>(g.index(t))];
}

Grid random_grid(Rng& rng, int w, int h, double density, Connectivity conn) {
  Grid g(w, h, conn);
  boost::random::bernoulli_distribution<double> b(density);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) g.set_blocked({x, y}, b(rng));
  return g;
}

// Checks that a path is a valid move sequence on the static grid.
void expect_valid_path(const Grid& g, const PlanResult& r, Cell s, Cell t) {
  ASSERT_FALSE(r.path.empty());
  EXPECT_EQ(r.path.front().cell, s);
  EXPECT_EQ(r.path.back().cell, t);
  double len = 0;
  for (size_t i = 0; i < r.path.size(); ++i) {
    const Cell c = r.path[i].cell;
    EXPECT_TRUE(g.free(c));
    EXPECT_EQ(r.path[i].tick, r.path.front().tick + static_cast<int>(i));
    if (i == 0) continue;
    const Cell p = r.path[i - 1].cell;
    const int dx = c.x - p.x, dy = c.y - p.y;
    ASSERT_LE(std::abs(dx), 1);
    ASSERT_LE(std::abs(dy), 1);
    ASSERT_TRUE(dx || dy);
    if (dx && dy) {
      EXPECT_EQ(g.connectivity(), Connectivity::eight);
      EXPECT_TRUE(g.free({p.x + dx, p.y}) && g.free({p.x, p.y + dy})) << "corner cut";
    }
    len += move_cost(p, c);
  }
  EXPECT_NEAR(len, r.cost, 1e-9);
}

class AStarVsDijkstra : public ::testing::TestWithParam<Connectivity> {};

TEST_P(AStarVsDijkstra, EqualCostsOnSeededRandomGrids) {
  Rng rng(derive_seed(2026, 0, 0, "astar-vs-dijkstra"));
  AStar astar;  // one planner for every query: memory reuse is exercised too
  RiskMap risk;
  PlanResult r;
  int found = 0, none = 0;
  boost::random::uniform_int_distribution<int> size(2, 40);
  boost::random::uniform_int_distribution<int> dens(0, 45);
  for (int k = 0; k < 300; ++k) {
    const int w = size(rng), h = size(rng);
    Grid g = random_grid(rng, w, h, dens(rng) / 100.0, GetParam());
    boost::random::uniform_int_distribution<int> ux(0, w - 1), uy(0, h - 1);
    const Cell s{ux(rng), uy(rng)}, t{ux(rng), uy(rng)};
    g.set_blocked(s, false);
    g.set_blocked(t, false);
    risk.reset(g, 1);
    astar.solve({s, t, 0}, risk, {}, r);
    const double d = dijkstra(g, s, t);
    if (std::isinf(d)) {
      EXPECT_EQ(r.status, PlanStatus::no_path) << "grid " << k;
      ++none;
    } else {
      ASSERT_EQ(r.status, PlanStatus::found) << "grid " << k;
      EXPECT_NEAR(r.cost, d, 1e-9) << "grid " << k;
      expect_valid_path(g, r, s, t);
      ++found;
    }
  }
  // The sample must contain both outcomes, or it tests too little.
  EXPECT_GT(found, 150);
  EXPECT_GT(none, 10);
}

INSTANTIATE_TEST_SUITE_P(Connectivity, AStarVsDijkstra,
                         ::testing::Values(Connectivity::four, Connectivity::eight));

TEST(AStar, KnownAnswers) {
  Grid g(5, 5, Connectivity::four);
  RiskMap risk;
  risk.reset(g, 1);
  AStar a;
  PlanResult r;
  a.solve({{0, 0}, {4, 4}, 3}, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  EXPECT_DOUBLE_EQ(r.cost, 8.0);
  EXPECT_EQ(r.path.size(), 9u);
  EXPECT_EQ(r.path.front().tick, 3);
  EXPECT_EQ(r.path.back().tick, 11);
  // Tie-breaking towards larger g on an open grid: only cells of one path expand.
  EXPECT_EQ(r.stats.expansions, 8);

  g.set_connectivity(Connectivity::eight);
  risk.reset(g, 1);
  a.solve({{0, 0}, {4, 4}, 0}, risk, {}, r);
  EXPECT_NEAR(r.cost, 4 * std::sqrt(2.0), 1e-12);

  // A wall with a gap: the diagonal may not cut the wall's corner.
  //   . # .
  //   . . .
  Grid c(3, 2, Connectivity::eight);
  c.set_blocked({1, 0}, true);
  risk.reset(c, 1);
  a.solve({{0, 0}, {2, 0}, 0}, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  EXPECT_NEAR(r.cost, 2 + 2.0, 1e-12);  // down, right, right, up: no diagonal past (1,0)
}

TEST(AStar, Statuses) {
  Grid g(4, 4);
  g.set_blocked({2, 2}, true);
  RiskMap risk;
  risk.reset(g, 1);
  AStar a;
  PlanResult r;
  a.solve({{2, 2}, {0, 0}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_start);
  a.solve({{-1, 0}, {0, 0}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_start);
  a.solve({{0, 0}, {2, 2}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_goal);
  a.solve({{0, 0}, {0, 9}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::invalid_goal);
  a.solve({{0, 0}, {0, 0}, 0}, risk, {}, r);
  EXPECT_EQ(r.status, PlanStatus::found);
  EXPECT_EQ(r.path.size(), 1u);
  EXPECT_EQ(r.cost, 0.0);
  a.solve({{0, 0}, {3, 3}, 0}, risk, {.max_expansions = 2}, r);
  EXPECT_EQ(r.status, PlanStatus::limit_reached);
  EXPECT_EQ(r.stats.expansions, 2);
  EXPECT_TRUE(r.path.empty());
}

TEST(AStar, DynamicLayersBlockByArrivalDepth) {
  for (const Connectivity c : {Connectivity::four, Connectivity::eight}) {
    // A corridor 1 x 6. An obstacle occupies cell 3 only at arrival depth 3.
    Grid g(6, 1, c);
    RiskMap risk;
    risk.reset(g, 5);  // layers 0..4; 4 is the static-only layer beyond
    risk.block(3, 3);
    AStar a;
    PlanResult r;
    a.solve({{0, 0}, {5, 0}, 0}, risk, {}, r);
    EXPECT_EQ(r.status, PlanStatus::no_path);  // A* does not wait
    // Starting one cell later, cell 3 is reached at depth 2: free.
    a.solve({{1, 0}, {5, 0}, 0}, risk, {}, r);
    EXPECT_EQ(r.status, PlanStatus::found);
    // A single untimed layer blocks at every depth.
    RiskMap flat;
    flat.reset(g, 1);
    flat.block(4, 0);
    a.solve({{0, 0}, {5, 0}, 0}, flat, {}, r);
    EXPECT_EQ(r.status, PlanStatus::no_path);
  }
}

// With every layer equal to the static grid, the 8-connected search reads
// one array for corners and arrivals (RiskMap::static_only()); the same
// content marked as dynamic (a static wall blocked again in each layer) takes
// the general path. Both must give the same search, move for move.
TEST(AStar, StaticOnlyMapsSearchAsTheGeneralPath) {
  Rng rng(11);
  AStar a, b;
  PlanResult ra, rb;
  int compared = 0;
  for (int k = 0; k < 40; ++k) {
    Grid g = random_grid(rng, 40, 30, 0.3, Connectivity::eight);
    g.set_blocked({0, 0}, false);
    g.set_blocked({39, 29}, false);
    const int layers = 1 + k % 3;
    RiskMap plain, marked;
    plain.reset(g, layers);
    marked.reset(g, layers);
    int wall = -1;
    for (int i = 0; i < g.size() && wall < 0; ++i)
      if (g.blocked(i)) wall = i;
    ASSERT_GE(wall, 0);
    for (int l = 0; l < layers; ++l) marked.block(wall, l);
    ASSERT_TRUE(plain.static_only());
    ASSERT_FALSE(marked.static_only());
    a.solve({{0, 0}, {39, 29}, 0}, plain, {}, ra);
    b.solve({{0, 0}, {39, 29}, 0}, marked, {}, rb);
    ASSERT_EQ(ra.status, rb.status);
    EXPECT_EQ(ra.stats.expansions, rb.stats.expansions);
    EXPECT_EQ(ra.stats.generated, rb.stats.generated);
    ASSERT_EQ(ra.path.size(), rb.path.size());
    for (size_t i = 0; i < ra.path.size(); ++i) EXPECT_EQ(ra.path[i].cell, rb.path[i].cell);
    if (ra.status == PlanStatus::found) {
      EXPECT_EQ(ra.cost, rb.cost);
      EXPECT_NEAR(ra.cost, dijkstra(g, {0, 0}, {39, 29}), 1e-9);
      ++compared;
    }
  }
  EXPECT_GE(compared, 10);  // enough of the maps have a path
}

TEST(AStar, ReusedMemoryGivesTheSameAnswers) {
  Rng rng(5);
  AStar reused;
  RiskMap risk;
  PlanResult a, b;
  for (int k = 0; k < 50; ++k) {
    Grid g = random_grid(rng, 30, 20, 0.25, Connectivity::eight);
    g.set_blocked({0, 0}, false);
    g.set_blocked({29, 19}, false);
    risk.reset(g, 1);
    reused.solve({{0, 0}, {29, 19}, 0}, risk, {}, a);
    AStar fresh;
    fresh.solve({{0, 0}, {29, 19}, 0}, risk, {}, b);
    ASSERT_EQ(a.status, b.status);
    EXPECT_EQ(a.cost, b.cost);
    EXPECT_EQ(a.stats.expansions, b.stats.expansions);
    ASSERT_EQ(a.path.size(), b.path.size());
    for (size_t i = 0; i < a.path.size(); ++i) EXPECT_EQ(a.path[i].cell, b.path[i].cell);
  }
}

// The 8-connected table covers a box of tiles that starts around the start
// and widens as the search goes (re-laying its blocks): a planner reused over
// queries from scattered starts, on maps of two shapes with the same number
// of cells (the second width forgets the memory), answers as a fresh one.
TEST(AStar, WideningTheTableGivesTheSameAnswers) {
  Rng rng(11);
  boost::random::uniform_int_distribution<int> coord(0, 199);
  AStar reused;
  RiskMap risk;
  PlanResult a, b;
  int found = 0;
  for (int map = 0; map < 10; ++map) {
    const int w = map % 2 == 0 ? 200 : 150, h = 30000 / w;
    const Grid base = random_grid(rng, w, h, 0.25, Connectivity::eight);
    for (int q = 0; q < 4; ++q) {  // four queries per map: the table is reused
      Grid g = base;
      const Cell s{coord(rng) % w, coord(rng) % h}, t{coord(rng) % w, coord(rng) % h};
      g.set_blocked(s, false);
      g.set_blocked(t, false);
      risk.reset(g, 1);
      reused.solve({s, t, 0}, risk, {}, a);
      AStar fresh;
      fresh.solve({s, t, 0}, risk, {}, b);
      const int k = map * 4 + q;
      ASSERT_EQ(a.status, b.status) << k;
      found += a.status == PlanStatus::found;
      EXPECT_EQ(a.cost, b.cost) << k;
      EXPECT_EQ(a.stats.expansions, b.stats.expansions) << k;
      ASSERT_EQ(a.path.size(), b.path.size()) << k;
      for (size_t i = 0; i < a.path.size(); ++i) EXPECT_EQ(a.path[i].cell, b.path[i].cell) << k;
      if (a.status == PlanStatus::found) {
        EXPECT_NEAR(a.cost, dijkstra(g, s, t), 1e-9) << k;
      }
    }
  }
  EXPECT_GE(found, 20);  // most queries have a path (25 % blocked)
}

}  // namespace

namespace {

// 8-connected search memory grows with the search, not with the map: on a
// 4096 x 4096 grid (16.8 M cells; the old layout preallocated 88 bytes per
// cell, 1.48 GB; then a tile table of 1/8 byte per map cell, 2 MB), a query
// in a walled 64 x 64 room touches a few thousand cells and holds a few
// hundred kilobytes, its tile table a few kilobytes over the room's tiles.
// A second, larger search on the same planner grows it.
TEST(AStar, EightConnectedMemoryGrowsWithTheSearch) {
  constexpr int kSide = 4096;
  Grid g(kSide, kSide, Connectivity::eight);
  for (int k = 0; k <= 65; ++k) {  // the room's walls: cells 1000..1065 in x and y
    g.set_blocked({1000 + k, 1000}, true);
    g.set_blocked({1000 + k, 1065}, true);
    g.set_blocked({1000, 1000 + k}, true);
    g.set_blocked({1065, 1000 + k}, true);
  }
  for (int y = 1001; y < 1060; ++y) g.set_blocked({1032, y}, true);  // a wall inside, open at the bottom
  RiskMap risk;
  risk.reset(g, 1);
  AStar a;
  PlanResult r;
  a.solve({{1010, 1010}, {1050, 1010}, 0}, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  const AStar::Memory m = a.memory();
  EXPECT_EQ(m.map_cells, static_cast<size_t>(kSide) * kSide);
  // The room's 9 x 9 tiles and their margin, the box at most doubled per side.
  EXPECT_LE(m.table_bytes, 24u * 24u * sizeof(void*));
  EXPECT_GT(m.cells, 1000u);
  EXPECT_LE(m.cells, 64u * 64u);  // the room's free cells
  EXPECT_LE(m.blocks, 9u * 9u);   // the tiles over the room
  // Bytes besides the table: blocks (a pool grown 32 at a time) and the open lists.
  const size_t search = m.bytes - m.table_bytes;
  EXPECT_LE(search, 64 * m.cells + 32 * 1024) << search << " bytes for " << m.cells << " cells";
  EXPECT_LE(m.bytes, 256u * 1024);  // against 1.48 GB preallocated before

  // A larger search on the same planner grows the memory.
  a.solve({{0, 0}, {300, 200}, 0}, risk, {}, r);
  ASSERT_EQ(r.status, PlanStatus::found);
  EXPECT_GE(a.memory().bytes, m.bytes);
}

}  // namespace
