// The uniform mode's search for the line spacing that gives a vertex budget
// (Pipeline::remeshUniform): each try is a parameterization and an
// extraction, and the count it gives is a noisy function of the spacing
// (crease lines that snap or do not, repairs that come and go), so the
// search brackets the target and never repeats a try.
#pragma once

#include <cmath>
#include <vector>

namespace aq {

struct SpacingTry {
  double spacing = 0;  // line spacing tried (any units)
  int vertices = 0;    // the count it gave (0: none)
};

/// Two tries whose counts differ by less than this share of the target tell
/// the count's noise, not its slope: the secant through them is not taken
/// (the voron joint with creases at 2000: 2093 and 2086 vertices 2 % apart in
/// the spacing gave a secant step of 1.5x and a try at 1031 vertices).
constexpr double kSpacingSecantMinChange = 0.02;

/// Where the secant says no spacing reaches the target (its fixed part alone
/// holds more), the search ends once max_spacing is less than this factor
/// above the last try.
constexpr double kUnreachableLastStep = 1.25;

/// The next spacing to try after `tries` (the last one last, at least one),
/// or 0 where it would repeat an earlier try. A mesh of spacing s has about
/// a + b / s² vertices: b / s² in the lines' cells and a fixed part that no
/// spacing coarsens (the loops of small holes, the parts that no line set
/// closes and the repairs, which keep their corners). Once tries lie on both
/// sides of the target, the next one is interpolated in 1 / s² between the
/// largest spacing whose count is at or above the target and the smallest
/// larger one below it, a tenth of the way in at least. Before that, the step
/// from the last try is the one a = 0 gives, or the secant's through the last
/// two where their counts differ by more than noise and fall as s grows.
/// Steps of at most 2x either way, and within [min_spacing, max_spacing];
/// 0 too where the secant finds the target out of reach and max_spacing is
/// within kUnreachableLastStep of the last try.
double nextUniformSpacing(const std::vector<SpacingTry>& tries, int target, double min_spacing = 0,
                          double max_spacing = HUGE_VAL);

}  // namespace aq
