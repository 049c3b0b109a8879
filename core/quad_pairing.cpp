#include "quad_pairing.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "aabb_tree.h"

namespace aq {

std::vector<std::vector<int>> pairTrianglesIntoQuads(
    const std::vector<Vec3>& positions, const std::vector<std::array<int, 3>>& triangles,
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
  auto angle = [](const Vec3& u, const Vec3& v) { return std::atan2(u.cross(v).norm(), u.dot(v)); };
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

namespace {

double cornerAngle(const Vec3& prev, const Vec3& at, const Vec3& next) {
  const Vec3 a = prev - at, b = next - at;
  return std::atan2(a.cross(b).norm(), a.dot(b));
}

// Newell normal of a polygon (any size).
Vec3 polygonNormal(const std::vector<Vec3>& p) {
  Vec3 n = Vec3::Zero();
  for (size_t i = 0; i < p.size(); ++i) {
    const Vec3& a = p[i];
    const Vec3& b = p[(i + 1) % p.size()];
    n += Vec3((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()),
              (a.x() - b.x()) * (a.y() + b.y()));
  }
  return n;
}

// A polygon no good diagonal cuts (a long side with T-vertices, a ring of
// many corners) as quads around a new point at its centre: corners
// 2i, 2i+1, 2i+2 and the centre, and one triangle where the count is odd.
// Only where every corner sees the centre (the polygon is star-shaped from
// it); the parity puts the straightest corners in the quads' middles, where
// the cut does not change them. Empty where it does not apply.
std::vector<std::vector<int>> centreFan(PolygonMesh* mesh, const std::vector<int>& ring,
                                        const PolygonCutOptions& options) {
  const int n = static_cast<int>(ring.size());
  if (n < 5) return {};
  std::vector<Vec3> pts;
  Vec3 centre = Vec3::Zero();
  for (int v : ring) {
    pts.push_back(mesh->positions[v]);
    centre += mesh->positions[v];
  }
  centre /= n;
  const Vec3 normal = polygonNormal(pts);
  if (!(normal.norm() > 0)) return {};
  for (int i = 0; i < n; ++i) {
    const Vec3& a = pts[i];
    const Vec3& b = pts[(i + 1) % n];
    const Vec3 side = (b - a).cross(centre - a);
    // The centre strictly inside every side's half-plane, not too flat a triangle.
    if (!(side.dot(normal) > 0) || cornerAngle(a, centre, b) < 0.5 * options.min_corner) return {};
  }
  // Parity: the middle corners (odd offsets) should be the straight ones.
  int best_offset = 0;
  double best_cost = 1e300;
  for (int offset = 0; offset < 2; ++offset) {
    double cost = 0;
    for (int k = 0; k < n / 2; ++k) {
      const int i = (offset + 2 * k + 1) % n;
      cost +=
          std::abs(3.141592653589793 - cornerAngle(pts[(i + n - 1) % n], pts[i], pts[(i + 1) % n]));
    }
    if (cost < best_cost) best_cost = cost, best_offset = offset;
  }
  const int c = mesh->numVertices();
  mesh->positions.push_back(centre);
  std::vector<std::vector<int>> faces;
  int k = 0;
  for (; k + 2 <= n - (n % 2); k += 2) {
    const int i = best_offset + k;
    faces.push_back({ring[i % n], ring[(i + 1) % n], ring[(i + 2) % n], c});
  }
  if (n % 2 == 1)
    faces.push_back({ring[(best_offset + k) % n], ring[(best_offset + k + 1) % n], c});
  return faces;
}

// Joins whose union has more corners are not tried (their cuts are long).
constexpr int kMaxJoinedCorners = 12;

long long edgeKey(int a, int b) {
  return (static_cast<long long>(std::min(a, b)) << 32) | std::max(a, b);
}

// The mesh's edges, sorted, and the diagonals the cuts have added.
struct EdgeSet {
  std::vector<long long> edges, added;
  explicit EdgeSet(const PolygonMesh& mesh) {
    for (int f = 0; f < mesh.numFaces(); ++f)
      for (int i = 0; i < mesh.faceSize(f); ++i)
        edges.push_back(edgeKey(mesh.face(f)[i], mesh.face(f)[(i + 1) % mesh.faceSize(f)]));
    std::sort(edges.begin(), edges.end());
  }
  bool taken(int a, int b) const {
    const long long k = edgeKey(a, b);
    return std::binary_search(edges.begin(), edges.end(), k) ||
           std::binary_search(added.begin(), added.end(), k);
  }
  void add(int a, int b) {
    added.insert(std::upper_bound(added.begin(), added.end(), edgeKey(a, b)), edgeKey(a, b));
  }
};

// Whether q (4 points, in order) is a good quad in the plane of `normal`:
// convex, turning the polygon's way, corners within the bounds, its two
// halves folded by at most max_fold. `deviation`: its largest |corner − 90°|.
bool goodQuad(const Vec3 (&q)[4], const Vec3& normal, const PolygonCutOptions& options,
              double* deviation) {
  double worst = 0;
  for (int k = 0; k < 4; ++k) {
    const Vec3& prev = q[(k + 3) % 4];
    const Vec3& next = q[(k + 1) % 4];
    const double c = cornerAngle(prev, q[k], next);
    if (!(c > options.min_corner && c < options.max_corner &&
          (q[k] - prev).cross(next - q[k]).dot(normal) > 0))
      return false;
    worst = std::max(worst, std::abs(c - 1.5707963267948966));
  }
  const Vec3 n1 = (q[1] - q[0]).cross(q[3] - q[0]), n2 = (q[3] - q[2]).cross(q[1] - q[2]);
  if (!(n1.norm() > 0 && n2.norm() > 0) ||
      std::atan2(n1.cross(n2).norm(), n1.dot(n2)) > options.max_fold)
    return false;
  *deviation = worst;
  return true;
}

// Cuts quads off `ring` along diagonals between its corners, the best-shaped
// first, while it has more than four corners and a good cut exists (the
// rest must stay convex where the cut meets it). Returns the quads; `ring`
// keeps the rest. `worst`: the largest |corner − 90°| of the quads cut.
std::vector<std::vector<int>> cutQuadsOff(const std::vector<Vec3>& positions,
                                          std::vector<int>* ring, EdgeSet* edges,
                                          const PolygonCutOptions& options, double* worst) {
  std::vector<std::vector<int>> quads;
  while (ring->size() > 4) {
    const std::vector<int>& r = *ring;
    const int n = static_cast<int>(r.size());
    std::vector<Vec3> pts;
    for (int v : r) pts.push_back(positions[v]);
    const Vec3 normal = polygonNormal(pts);
    int best = -1;
    double best_score = 1e300;
    for (int i = 0; i < n; ++i) {
      // The quad r[i], r[i+1], r[i+2], r[i+3], cut along r[i]–r[i+3].
      const int a = r[i], d = r[(i + 3) % n];
      if (a == d || edges->taken(a, d)) continue;
      const Vec3 q[4] = {pts[i], pts[(i + 1) % n], pts[(i + 2) % n], pts[(i + 3) % n]};
      double deviation = 0;
      if (!goodQuad(q, normal, options, &deviation)) continue;
      const Vec3& before = pts[(i + n - 1) % n];
      const Vec3& after = pts[(i + 4) % n];
      const bool rest_ok =
          (pts[i] - before).cross(pts[(i + 3) % n] - pts[i]).dot(normal) > 0 &&
          (pts[(i + 3) % n] - pts[i]).cross(after - pts[(i + 3) % n]).dot(normal) > 0;
      if (rest_ok && deviation < best_score) {
        best_score = deviation;
        best = i;
      }
    }
    if (best < 0) break;
    std::vector<int> quad, rest;
    for (int k = 0; k < 4; ++k) quad.push_back(r[(best + k) % n]);
    for (int k = 3; k < n + 1; ++k) rest.push_back(r[(best + k) % n]);
    edges->add(quad.front(), quad.back());
    *worst = std::max(*worst, best_score);
    quads.push_back(std::move(quad));
    *ring = std::move(rest);
  }
  return quads;
}

// `ring` cut entirely into good quads, or empty (the edge set then unchanged).
std::vector<std::vector<int>> cutAllIntoQuads(const std::vector<Vec3>& positions,
                                              std::vector<int> ring, EdgeSet* edges,
                                              const PolygonCutOptions& options, double* worst) {
  if (ring.size() % 2 != 0) return {};
  const std::vector<long long> added_before = edges->added;
  *worst = 0;
  std::vector<std::vector<int>> quads = cutQuadsOff(positions, &ring, edges, options, worst);
  std::vector<Vec3> pts;
  for (int v : ring) pts.push_back(positions[v]);
  double deviation = 0;
  if (ring.size() == 4) {
    const Vec3 q[4] = {pts[0], pts[1], pts[2], pts[3]};
    if (goodQuad(q, polygonNormal(pts), options, &deviation)) {
      *worst = std::max(*worst, deviation);
      quads.push_back(std::move(ring));
      return quads;
    }
  }
  edges->added = added_before;
  return {};
}

// The largest polygon splitAlongDiagonals takes (below).
constexpr int kMaxSplitCorners = 256;

double cross2(const Vec2& a, const Vec2& b) { return a.x() * b.y() - a.y() * b.x(); }

// The corners of `ring` in the plane of its Newell normal, counter-clockwise
// when it turns the normal's way; empty where the normal vanishes.
std::vector<Vec2> projectRing(const std::vector<Vec3>& positions, const std::vector<int>& ring) {
  std::vector<Vec3> pts;
  for (int v : ring) pts.push_back(positions[v]);
  const Vec3 normal = polygonNormal(pts);
  if (!(normal.norm() > 0)) return {};
  const Vec3 w = normal.normalized();
  const Vec3 u = (std::abs(w.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(w).normalized();
  const Vec3 v = w.cross(u);
  std::vector<Vec2> p;
  for (const Vec3& q : pts) p.emplace_back(q.dot(u), q.dot(v));
  return p;
}

// Whether the segments ab and cd cross or touch.
bool segmentsMeet(const Vec2& a, const Vec2& b, const Vec2& c, const Vec2& d) {
  const double d1 = cross2(b - a, c - a), d2 = cross2(b - a, d - a);
  const double d3 = cross2(d - c, a - c), d4 = cross2(d - c, b - c);
  if (((d1 > 0 && d2 < 0) || (d1 < 0 && d2 > 0)) && ((d3 > 0 && d4 < 0) || (d3 < 0 && d4 > 0)))
    return true;
  auto within = [](const Vec2& x, const Vec2& y, const Vec2& z) { return (z - x).dot(z - y) <= 0; };
  return (d1 == 0 && within(a, b, c)) || (d2 == 0 && within(a, b, d)) ||
         (d3 == 0 && within(c, d, a)) || (d4 == 0 && within(c, d, b));
}

bool simplePolygon(const std::vector<Vec2>& p) {
  const int n = static_cast<int>(p.size());
  for (int i = 0; i < n; ++i)
    for (int j = i + 2; j < n; ++j)
      if (!(i == 0 && j == n - 1) && segmentsMeet(p[i], p[(i + 1) % n], p[j], p[(j + 1) % n]))
        return false;
  return true;
}

// Interior angle at `at` of a counter-clockwise polygon, in [0, 2π).
double interiorAngle(const Vec2& prev, const Vec2& at, const Vec2& next) {
  const Vec2 a = next - at, b = prev - at;
  const double angle = std::atan2(cross2(a, b), a.dot(b));
  return angle < 0 ? angle + 2 * 3.141592653589793 : angle;
}

// Diagonals (a, b), a < b, that may split `ring`: not a side, not an edge of
// the mesh, not between two visits of one vertex (a cell that touches
// itself), and with pieces of even size where the ring is even.
template <typename Visit>
void forEachDiagonal(const std::vector<int>& ring, const EdgeSet& edges, Visit visit) {
  const int m = static_cast<int>(ring.size());
  for (int a = 0; a < m; ++a)
    for (int b = a + 2; b < m; ++b)
      if (!(a == 0 && b == m - 1) && !(m % 2 == 0 && (b - a) % 2 == 0) && ring[a] != ring[b] &&
          !edges.taken(ring[a], ring[b]))
        visit(a, b);
}

// Of the diagonals inside a simple polygon (p: its corners in its plane), the
// one whose smallest new corner is largest; {-1, -1} where none is inside.
std::pair<int, int> interiorDiagonal(const std::vector<Vec2>& p, const std::vector<int>& ring,
                                     const EdgeSet& edges) {
  const int m = static_cast<int>(ring.size());
  std::pair<int, int> best{-1, -1};
  double best_corner = 0;
  forEachDiagonal(ring, edges, [&](int a, int b) {
    for (int k = 0; k < m; ++k) {
      const int c = k, d = (k + 1) % m;
      if (c != a && c != b && d != a && d != b && segmentsMeet(p[a], p[b], p[c], p[d])) return;
    }
    // The diagonal leaves each end into the polygon, between its sides there.
    double smallest = 1e300;
    for (const auto& [at, to] : {std::pair<int, int>{a, b}, std::pair<int, int>{b, a}}) {
      const Vec2 &prev = p[(at + m - 1) % m], &next = p[(at + 1) % m];
      const double whole = interiorAngle(prev, p[at], next);
      const double part = interiorAngle(p[to], p[at], next);
      if (!(part > 0 && part < whole)) return;
      smallest = std::min({smallest, part, whole - part});
    }
    if (smallest > best_corner) best_corner = smallest, best = {a, b};
  });
  return best;
}

// A polygon that crosses itself in its plane (it wraps around a thin part)
// is split where it is narrowest: the diagonal shortest against the shorter
// way round the polygon between its ends.
std::pair<int, int> pinchDiagonal(const std::vector<Vec3>& positions, const std::vector<int>& ring,
                                  const EdgeSet& edges) {
  const int m = static_cast<int>(ring.size());
  std::vector<double> along(m + 1, 0.0);  // perimeter up to each corner
  for (int k = 0; k < m; ++k)
    along[k + 1] = along[k] + (positions[ring[(k + 1) % m]] - positions[ring[k]]).norm();
  std::pair<int, int> best{-1, -1};
  double best_ratio = 1e300;
  forEachDiagonal(ring, edges, [&](int a, int b) {
    const double arc = along[b] - along[a];
    const double way_round = std::min(arc, along[m] - arc);
    const double ratio = (positions[ring[a]] - positions[ring[b]]).norm() / way_round;
    if (way_round > 0 && ratio < best_ratio) best_ratio = ratio, best = {a, b};
  });
  return best;
}

// Where no good quad can be cut off and no centre sees every corner (a cell
// that is not star-shaped, or one that wraps around a thin part: the truck's
// panels came out as 7- to 36-gons), the polygon is split in two along a
// diagonal, again and again, until every piece has at most four corners: a
// piece that is simple in its Newell plane along the interior diagonal whose
// smallest new corner is largest, one that crosses itself where it is
// narrowest. The pieces of an even polygon are even. Empty where no split
// applies. Not for flagged faces (the repaired patches): makePureQuads joins
// their odd faces with midpoints, so their pieces would change the count the
// prefix search chooses by, and it took other prefixes (the x-end idler with
// creases at 2000 uniformly: 235 repaired cells instead of 55).
std::vector<std::vector<int>> splitAlongDiagonals(const std::vector<Vec3>& positions,
                                                  const std::vector<int>& ring, EdgeSet* edges) {
  // Each split tries every diagonal against every side: the work grows as
  // the fourth power of the corners (7 ms for a comb of 202). The largest
  // cell seen on the real models had 36; a part that no line crosses, one
  // face with its whole boundary for corners, may have more.
  if (static_cast<int>(ring.size()) > kMaxSplitCorners) return {};
  std::vector<std::vector<int>> pieces, open{ring};
  while (!open.empty()) {
    const std::vector<int> r = std::move(open.back());
    open.pop_back();
    const int m = static_cast<int>(r.size());
    std::pair<int, int> cut{-1, -1};
    if (m > 4) {
      const std::vector<Vec2> p = projectRing(positions, r);
      cut = !p.empty() && simplePolygon(p) ? interiorDiagonal(p, r, *edges)
                                           : pinchDiagonal(positions, r, *edges);
    }
    if (cut.first < 0) {
      pieces.push_back(r);
      continue;
    }
    const auto [a, b] = cut;
    std::vector<int> first(r.begin() + a, r.begin() + b + 1), second;
    for (int k = b; k != a; k = (k + 1) % m) second.push_back(r[k]);
    second.push_back(r[a]);
    edges->add(r[a], r[b]);
    open.push_back(std::move(first));
    open.push_back(std::move(second));
  }
  if (pieces.size() == 1) return {};
  return pieces;
}

}  // namespace

int cutPolygonsIntoQuads(PolygonMesh* mesh, std::vector<char>* flags,
                         const PolygonCutOptions& options) {
  EdgeSet edges(*mesh);
  PolygonMesh out;
  out.positions = mesh->positions;
  std::vector<char> out_flags;
  int cut = 0;
  for (int f = 0; f < mesh->numFaces(); ++f) {
    std::vector<int> ring(mesh->face(f), mesh->face(f) + mesh->faceSize(f));
    const char flag = flags && !flags->empty() ? (*flags)[f] : 0;
    double worst = 0;
    const std::vector<std::vector<int>> quads =
        cutQuadsOff(mesh->positions, &ring, &edges, options, &worst);
    for (const auto& quad : quads) {
      out.addFace(quad);
      out_flags.push_back(flag);
    }
    std::vector<std::vector<int>> fan = centreFan(&out, ring, options);
    if (fan.empty() && !flag) fan = splitAlongDiagonals(mesh->positions, ring, &edges);
    if (fan.empty()) fan.push_back(ring);
    for (const auto& face : fan) {
      out.addFace(face);
      out_flags.push_back(flag);
    }
    cut += !quads.empty() || fan.size() > 1;
  }
  *mesh = std::move(out);
  if (flags) *flags = std::move(out_flags);
  return cut;
}

namespace {

// A face's corners from `start` on, around the face.
std::vector<int> cornersFrom(const PolygonMesh& mesh, int face, int start) {
  const int n = mesh.faceSize(face);
  int at = 0;
  while (mesh.face(face)[at] != start) ++at;
  std::vector<int> out;
  for (int k = 0; k < n; ++k) out.push_back(mesh.face(face)[(at + k) % n]);
  return out;
}

// The union of the faces along `path` (each after the first shares an edge
// with the one before it) as one ring, or empty where it is not a simple
// ring (a corner met twice: the path touches itself).
std::vector<int> unionRing(const PolygonMesh& mesh, const std::vector<int>& path,
                           const std::vector<std::pair<int, int>>& shared) {
  std::vector<int> ring = cornersFrom(mesh, path[0], mesh.face(path[0])[0]);
  for (size_t k = 1; k < path.size(); ++k) {
    // The ring runs a→b along the shared edge; the next face b→a.
    const int a = shared[k - 1].first, b = shared[k - 1].second;
    const int n = static_cast<int>(ring.size());
    int at = 0;
    while (at < n && !(ring[at] == a && ring[(at + 1) % n] == b)) ++at;
    if (at == n) return {};
    const std::vector<int> next = cornersFrom(mesh, path[k], a);  // a … b
    std::vector<int> merged(ring.begin(), ring.begin() + at + 1);
    merged.insert(merged.end(), next.begin() + 1, next.end() - 1);
    merged.insert(merged.end(), ring.begin() + at + 1, ring.end());
    ring = std::move(merged);
  }
  std::vector<int> sorted = ring;
  std::sort(sorted.begin(), sorted.end());
  if (std::adjacent_find(sorted.begin(), sorted.end()) != sorted.end()) ring.clear();
  return ring;
}

// A quad of a strip's join may leave the faces it replaces by at most this
// share of its mean side: a strip along a thin curved rim (an ear's) cuts
// into quads that chord the curve (suzanne at 4000 vertices: Hausdorff
// distance 0.013 -> 0.026). Two faces side by side have only the cut's fold
// bound.
constexpr double kMaxJoinDeviation = 0.1;

// Whether every quad's centre and side midpoints lie within
// kMaxJoinDeviation of its mean side from the faces on `path`.
bool quadsStayOnFaces(const PolygonMesh& mesh, const std::vector<int>& path,
                      const std::vector<std::vector<int>>& quads) {
  std::vector<std::array<int, 3>> triangles;
  for (int f : path) triangulateFace(mesh.positions, mesh.face(f), mesh.faceSize(f), triangles);
  auto distance = [&](const Vec3& p) {
    double best = 1e300;
    for (const auto& t : triangles)
      best = std::min(best, (closestPointOnTriangle(p, mesh.positions[t[0]], mesh.positions[t[1]],
                                                    mesh.positions[t[2]]) -
                             p)
                                .squaredNorm());
    return std::sqrt(best);
  };
  for (const auto& quad : quads) {
    Vec3 centre = Vec3::Zero();
    double side = 0;
    for (int k = 0; k < 4; ++k) {
      centre += 0.25 * mesh.positions[quad[k]];
      side += 0.25 * (mesh.positions[quad[(k + 1) % 4]] - mesh.positions[quad[k]]).norm();
    }
    const double tolerance = kMaxJoinDeviation * side;
    if (distance(centre) > tolerance) return false;
    for (int k = 0; k < 4; ++k)
      if (distance(0.5 * (mesh.positions[quad[k]] + mesh.positions[quad[(k + 1) % 4]])) > tolerance)
        return false;
  }
  return true;
}

}  // namespace

int joinOddPolygons(PolygonMesh* mesh, std::vector<char>* flags, const PolygonCutOptions& options,
                    int max_between) {
  const int nf = mesh->numFaces();
  auto flagOf = [&](int f) { return flags && !flags->empty() ? (*flags)[f] : 0; };
  const std::map<std::pair<int, int>, int> face_of_edge = facesOfDirectedEdges(*mesh);
  // The face across f's side i (it runs the other way), with the edge as f runs it.
  auto across = [&](int f, int i, std::pair<int, int>* edge) {
    const int n = mesh->faceSize(f);
    *edge = {mesh->face(f)[i], mesh->face(f)[(i + 1) % n]};
    const auto it = face_of_edge.find({edge->second, edge->first});
    if (it == face_of_edge.end() || it->second < 0 || it->second == f) return -1;
    return face_of_edge.at(*edge) == f ? it->second : -1;
  };
  struct Join {
    int between;   // faces crossed between the two odd ones
    double worst;  // the cut's largest |corner − 90°|
    std::vector<int> path;
    std::vector<std::pair<int, int>> shared;
  };
  std::vector<Join> joins;
  EdgeSet edges(*mesh);
  // Breadth-first from each odd face across faces of its flag, at most
  // max_between faces away from the other odd face.
  std::vector<int> seen(nf, -1), parent(nf, -1);
  std::vector<std::pair<int, int>> parent_edge(nf);
  std::vector<std::pair<int, int>> queue;  // (face, steps)
  for (int s = 0; s < nf; ++s) {
    if (mesh->faceSize(s) % 2 == 0) continue;
    queue.assign(1, {s, 0});
    seen[s] = s;
    for (size_t head = 0; head < queue.size(); ++head) {
      const int f = queue[head].first, steps = queue[head].second;
      if (steps > max_between) continue;
      for (int i = 0; i < mesh->faceSize(f); ++i) {
        std::pair<int, int> edge;
        const int g = across(f, i, &edge);
        if (g < 0 || seen[g] == s || flagOf(g) != flagOf(s)) continue;
        seen[g] = s;
        parent[g] = f;
        parent_edge[g] = edge;
        if (mesh->faceSize(g) % 2 == 0) {
          queue.push_back({g, steps + 1});
          continue;
        }
        if (g < s) continue;  // found from g's own search
        Join join{steps, 0, {}, {}};
        for (int h = g; h != s; h = parent[h]) {
          join.path.push_back(h);
          join.shared.push_back(parent_edge[h]);
        }
        join.path.push_back(s);
        std::reverse(join.path.begin(), join.path.end());
        std::reverse(join.shared.begin(), join.shared.end());
        const std::vector<int> ring = unionRing(*mesh, join.path, join.shared);
        if (ring.empty() || static_cast<int>(ring.size()) > kMaxJoinedCorners) continue;
        const auto quads = cutAllIntoQuads(mesh->positions, ring, &edges, options, &join.worst);
        if (!quads.empty() && (join.path.size() == 2 || quadsStayOnFaces(*mesh, join.path, quads)))
          joins.push_back(std::move(join));
        edges.added.clear();  // a trial: nothing is cut yet
      }
    }
  }
  // The fewest faces changed first, then the best-shaped.
  std::sort(joins.begin(), joins.end(), [](const Join& x, const Join& y) {
    return std::tie(x.between, x.worst) < std::tie(y.between, y.worst);
  });
  std::vector<char> used(nf, 0);
  std::vector<std::vector<std::vector<int>>> replacement(nf);
  int count = 0;
  for (const Join& j : joins) {
    if (std::any_of(j.path.begin(), j.path.end(), [&](int f) { return used[f]; })) continue;
    double worst = 0;
    // Again with the diagonals the joins before it added.
    auto quads = cutAllIntoQuads(mesh->positions, unionRing(*mesh, j.path, j.shared), &edges,
                                 options, &worst);
    if (quads.empty() || (j.path.size() > 2 && !quadsStayOnFaces(*mesh, j.path, quads))) continue;
    for (int f : j.path) used[f] = 1;
    replacement[j.path[0]] = std::move(quads);
    ++count;
  }
  if (count == 0) return 0;
  PolygonMesh out;
  out.positions = mesh->positions;
  std::vector<char> out_flags;
  for (int f = 0; f < nf; ++f) {
    if (used[f] && replacement[f].empty()) continue;  // in another face's quads
    if (used[f]) {
      for (const auto& quad : replacement[f]) {
        out.addFace(quad);
        out_flags.push_back(flagOf(f));
      }
      continue;
    }
    out.addFace(std::vector<int>(mesh->face(f), mesh->face(f) + mesh->faceSize(f)));
    out_flags.push_back(flagOf(f));
  }
  *mesh = std::move(out);
  if (flags && !flags->empty()) *flags = std::move(out_flags);
  return count;
}

}  // namespace aq
