#include "quad_pairing.h"

#include <algorithm>
#include <cmath>
#include <map>

namespace aq {

std::vector<std::vector<int>> pairTrianglesIntoQuads(const std::vector<Vec3>& positions,
                                                     const std::vector<std::array<int, 3>>& triangles,
                                                     const QuadPairingOptions& options) {
  const int nt = static_cast<int>(triangles.size());
  // Per undirected edge, the triangles on it (with the corner opposite it).
  std::map<std::pair<int, int>, std::vector<std::pair<int, int>>> edges;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = triangles[t][k], b = triangles[t][(k + 1) % 3];
      edges[{std::min(a, b), std::max(a, b)}].push_back({t, (k + 2) % 3});
    }
  auto normal = [&](int t) {
    const auto& tr = triangles[t];
    return Vec3((positions[tr[1]] - positions[tr[0]]).cross(positions[tr[2]] - positions[tr[0]]));
  };
  auto angle = [](const Vec3& u, const Vec3& v) {
    return std::atan2(u.cross(v).norm(), u.dot(v));
  };
  struct Candidate {
    double score;
    int t1, t2;
    std::array<int, 4> quad;
  };
  std::vector<Candidate> candidates;
  for (const auto& [edge, uses] : edges) {
    if (uses.size() != 2) continue;
    const auto [t1, o1] = uses[0];
    const auto [t2, o2] = uses[1];
    const int a = triangles[t1][o1], b = triangles[t2][o2];
    if (a == b) continue;
    // t1 runs u→v, so the quad is u, b, v, a (t2 runs v→u).
    const int k1 = (o1 + 1) % 3;
    const int u = triangles[t1][k1], v = triangles[t1][(k1 + 1) % 3];
    const std::array<int, 4> quad{u, b, v, a};
    const Vec3 n1 = normal(t1), n2 = normal(t2);
    if (!(n1.norm() > 0 && n2.norm() > 0)) continue;
    const double fold = angle(n1, n2);
    if (fold > options.max_fold) continue;
    double worst = 0;
    bool ok = true;
    const Vec3 n = (n1.normalized() + n2.normalized()).normalized();
    for (int k = 0; k < 4 && ok; ++k) {
      const Vec3& p = positions[quad[k]];
      const Vec3 e1 = positions[quad[(k + 1) % 4]] - p, e0 = positions[quad[(k + 3) % 4]] - p;
      const double c = angle(e1, e0);
      // Convex in the mean plane: the turn at every corner goes the same way.
      ok = c < options.max_corner && c > options.min_corner && e1.cross(e0).dot(n) > 0;
      worst = std::max(worst, std::abs(c - 1.5707963267948966));
    }
    if (!ok) continue;
    candidates.push_back({worst + fold, t1, t2, quad});
  }
  std::sort(candidates.begin(), candidates.end(),
            [](const Candidate& x, const Candidate& y) { return x.score < y.score; });
  std::vector<char> used(nt, 0);
  std::vector<std::vector<int>> faces;
  for (const Candidate& c : candidates) {
    if (used[c.t1] || used[c.t2]) continue;
    used[c.t1] = used[c.t2] = 1;
    faces.push_back({c.quad[0], c.quad[1], c.quad[2], c.quad[3]});
  }
  for (int t = 0; t < nt; ++t)
    if (!used[t]) faces.push_back({triangles[t][0], triangles[t][1], triangles[t][2]});
  return faces;
}

}  // namespace aq
