#include "spacing_search.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace aq {

double nextUniformSpacing(const std::vector<SpacingTry>& tries, int target, double min_spacing,
                          double max_spacing) {
  if (tries.empty() || !(tries.back().spacing > 0) || target <= 0) return 0;
  const SpacingTry& last = tries.back();
  if (last.vertices <= 0) return 0.5 * last.spacing;
  auto x = [](double spacing) { return 1 / (spacing * spacing); };
  const SpacingTry *above = nullptr, *below = nullptr;
  for (const SpacingTry& t : tries)
    if (t.vertices >= target && (!above || t.spacing > above->spacing)) above = &t;
  for (const SpacingTry& t : tries)
    if (t.vertices > 0 && t.vertices < target && (!above || t.spacing > above->spacing) &&
        (!below || t.spacing < below->spacing))
      below = &t;
  double next;
  if (above && below) {
    const double share = std::clamp(
        double(above->vertices - target) / double(above->vertices - below->vertices), 0.1, 0.9);
    next = 1 / std::sqrt(x(above->spacing) + share * (x(below->spacing) - x(above->spacing)));
  } else {
    next = last.spacing * std::sqrt(static_cast<double>(last.vertices) / target);
    if (tries.size() >= 2) {
      const SpacingTry& previous = tries[tries.size() - 2];
      const double dx = x(last.spacing) - x(previous.spacing);
      if (previous.vertices > 0 && dx != 0 &&
          std::abs(last.vertices - previous.vertices) >= kSpacingSecantMinChange * target) {
        const double slope = (last.vertices - previous.vertices) / dx;
        if (slope > 0) {
          const double xs = x(last.spacing) + (target - last.vertices) / slope;
          // xs <= 0: the count stays above the target at any spacing (parts
          // that no line set closes hold their own vertices); the coarsest
          // spacing is the closest, and a last step of under 25 % towards it
          // is not worth a try (the 2CylinderEngine's 26 such parts: 5843,
          // 5376, then 5438 vertices at ×1.06, for a target of 2000).
          if (xs <= 0 && max_spacing < kUnreachableLastStep * last.spacing) return 0;
          next = xs > 0 ? 1 / std::sqrt(xs) : 2 * last.spacing;
        }
      }
    }
  }
  // A try that lands on the target's count but is not accepted (not valid):
  // move a little.
  if (last.vertices == target && std::abs(next / last.spacing - 1) < 1e-3)
    next = 0.99 * last.spacing;
  next = std::clamp(std::clamp(next, 0.5 * last.spacing, 2.0 * last.spacing), min_spacing,
                    max_spacing);
  for (const SpacingTry& t : tries)
    if (std::abs(next / t.spacing - 1) < 1e-3) return 0;
  return next;
}

}  // namespace aq
