// The uniform mode's spacing search (spacing_search.h) on count models with a
// known answer: a + b / s², the same with noise, and a plateau.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <vector>

#include "spacing_search.h"

namespace {

// Runs the search from `start` until a count within `tolerance` of the
// target, a repeat, or `max_tries`; returns the tries.
std::vector<aq::SpacingTry> search(const std::function<int(double)>& count, double start,
                                   int target, double tolerance, int max_tries = 8) {
  std::vector<aq::SpacingTry> tries;
  double spacing = start;
  for (int i = 0; i < max_tries; ++i) {
    tries.push_back({spacing, count(spacing)});
    if (std::abs(tries.back().vertices - target) <= tolerance * target) break;
    spacing = aq::nextUniformSpacing(tries, target);
    if (spacing <= 0) break;
  }
  return tries;
}

}  // namespace

TEST(SpacingSearch, ScalesByTheSquareRootOfTheCountWithOneTry) {
  // 4000 vertices for 2000 at spacing 1: the spacing of a count ∝ 1 / s².
  EXPECT_NEAR(aq::nextUniformSpacing({{1.0, 4000}}, 2000), std::sqrt(2.0), 1e-12);
  EXPECT_NEAR(aq::nextUniformSpacing({{1.0, 1000}}, 2000), std::sqrt(0.5), 1e-12);
  // Steps of at most 2x; no count: half the spacing.
  EXPECT_NEAR(aq::nextUniformSpacing({{1.0, 100000}}, 2000), 2.0, 1e-12);
  EXPECT_NEAR(aq::nextUniformSpacing({{1.0, 0}}, 2000), 0.5, 1e-12);
}

TEST(SpacingSearch, FindsAFixedPartOfTheCountWithinThreeTries) {
  // 900 vertices that no spacing coarsens (small holes, parts left as their
  // own triangles) and 1000 / s² in the cells: 1100 vertices need s = √10.
  auto count = [](double s) { return static_cast<int>(std::lround(900 + 1000 / (s * s))); };
  const std::vector<aq::SpacingTry> tries = search(count, 0.5, 1100, 0.01);
  ASSERT_LE(tries.size(), 4u);
  EXPECT_NEAR(tries.back().vertices, 1100, 11);
}

TEST(SpacingSearch, StaysInsideTheBracketWhereTheCountIsNoisy) {
  // 2000 / s² with ±3 % of the target's noise that changes with the spacing:
  // once tries lie on both sides, every next try lies between them.
  auto count = [](double s) {
    return static_cast<int>(std::lround(2000 / (s * s) + 60 * std::sin(400 * s)));
  };
  const int target = 2000;
  std::vector<aq::SpacingTry> tries = {{0.9, count(0.9)}, {1.1, count(1.1)}};
  ASSERT_GE(tries[0].vertices, target);
  ASSERT_LT(tries[1].vertices, target);
  for (int i = 0; i < 6; ++i) {
    double lo = 0, hi = 1e9;  // the bracket: the largest spacing above, the smallest past it below
    for (const auto& t : tries)
      if (t.vertices >= target) lo = std::max(lo, t.spacing);
    for (const auto& t : tries)
      if (t.vertices < target && t.spacing > lo) hi = std::min(hi, t.spacing);
    const double next = aq::nextUniformSpacing(tries, target);
    if (next <= 0) break;
    EXPECT_GT(next, lo) << "try " << i;
    EXPECT_LT(next, hi) << "try " << i;
    tries.push_back({next, count(next)});
  }
}

TEST(SpacingSearch, NoSecantThroughTwoCountsThatDifferByNoise) {
  // 2093 and 2086 vertices at spacings 2 % apart (the voron joint with creases
  // at 2000): the secant would step 1.5x; the search scales from the last try.
  const double next = aq::nextUniformSpacing({{0.985, 2093}, {1.007, 2086}}, 2000);
  EXPECT_NEAR(next, 1.007 * std::sqrt(2086.0 / 2000.0), 1e-9);
  // Counts that differ by more than noise: the secant, here past the scaling step.
  const double secant = aq::nextUniformSpacing({{1.05, 2346}, {1.61, 1504}}, 1000);
  EXPECT_GT(secant, 1.61 * std::sqrt(1504.0 / 1000.0));
}

TEST(SpacingSearch, NeverRepeatsATry) {
  // Tries above the target at 1.0 and below it at 1.001: the interpolation
  // lands within 0.1 % of a try, which would give the same count again.
  EXPECT_EQ(aq::nextUniformSpacing({{1.0, 2010}, {1.001, 1990}}, 2000), 0.0);
  // A try at the target's count that was not accepted (not valid): a little finer.
  EXPECT_NEAR(aq::nextUniformSpacing({{1.0, 2000}}, 2000), 0.99, 1e-12);
  // A plateau: the same count whatever the spacing, until the 2x step repeats nothing.
  auto flat = [](double) { return 1040; };
  const std::vector<aq::SpacingTry> tries = search(flat, 1.0, 1000, 0.01, 20);
  for (size_t i = 0; i < tries.size(); ++i)
    for (size_t j = 0; j < i; ++j)
      EXPECT_GT(std::abs(tries[i].spacing / tries[j].spacing - 1), 1e-3) << i << " " << j;
}

TEST(SpacingSearch, StaysWithinItsBoundsAndStopsWhereTheBoundRepeatsATry) {
  // 1000 vertices at 4 for 100: the step would be 2x, the bound is 5.
  EXPECT_NEAR(aq::nextUniformSpacing({{4.0, 1000}}, 100, 0.5, 5.0), 5.0, 1e-12);
  // A try at the bound already: going there again would repeat it.
  EXPECT_EQ(aq::nextUniformSpacing({{5.0, 900}, {4.0, 1000}}, 100, 0.5, 5.0), 0.0);
}

TEST(SpacingSearch, EndsWhereTheTargetIsOutOfReachAndTheBoundIsNear) {
  // 5200 vertices that no spacing coarsens and 4 / s² in the cells (the
  // 2CylinderEngine's parts that no line set closes, for a target of 2000).
  const std::vector<aq::SpacingTry> tries = {{0.0425, 7415}, {0.0822, 5792}, {0.164, 5349}};
  // Out of reach: the next try is the coarsest allowed, up to 2x a step ...
  EXPECT_NEAR(aq::nextUniformSpacing(tries, 2000, 0, 1.0), 0.328, 1e-12);
  EXPECT_NEAR(aq::nextUniformSpacing(tries, 2000, 0, 0.25), 0.25, 1e-12);
  // ... but not a step of under 25 % towards it.
  EXPECT_EQ(aq::nextUniformSpacing(tries, 2000, 0, 0.1746), 0.0);
  // Within reach (a target of 5500), the bound near does not end the search.
  EXPECT_GT(aq::nextUniformSpacing(tries, 5500, 0, 0.1746), 0.0);
}
