#include "aabb_tree.h"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <string>

#include "errors.h"

namespace aq {
namespace {

// Closest point on segment a + t (b - a), t in [0, 1].
double closestOnSegment(const Vec3& p, const Vec3& a, const Vec3& b, Vec3& q) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  double t = len2 > 0 ? ab.dot(p - a) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  q = a + t * ab;
  return t;
}

// Degenerate (zero-area) triangle: the closest point lies on one of its edges.
Vec3 closestOnDegenerate(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c, Vec3* bary) {
  Vec3 q[3];
  const double t0 = closestOnSegment(p, a, b, q[0]);
  const double t1 = closestOnSegment(p, b, c, q[1]);
  const double t2 = closestOnSegment(p, c, a, q[2]);
  const Vec3 bc[3] = {Vec3(1 - t0, t0, 0), Vec3(0, 1 - t1, t1), Vec3(t2, 0, 1 - t2)};
  int best = 0;
  double d = (q[0] - p).squaredNorm();
  for (int i = 1; i < 3; ++i) {
    const double di = (q[i] - p).squaredNorm();
    if (di < d) d = di, best = i;
  }
  if (bary) *bary = bc[best];
  return q[best];
}

float roundDown(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) > x) f = std::nextafter(f, -std::numeric_limits<float>::infinity());
  return f;
}

float roundUp(double x) {
  float f = static_cast<float>(x);
  if (static_cast<double>(f) < x) f = std::nextafter(f, std::numeric_limits<float>::infinity());
  return f;
}

constexpr int kMaxDepth = 64;  // median splits give depth <= log2(faces) + 1

}  // namespace

double ClosestPoint::distance() const { return std::sqrt(squared_distance); }

Vec3 closestPointOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                            Vec3* bary) {
  // Voronoi-region walk of Ericson §5.1.5. Every denominator below is a squared
  // edge length or squared double area; zero means a degenerate triangle.
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    if (bary) *bary = Vec3(1, 0, 0);
    return a;
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    if (bary) *bary = Vec3(0, 1, 0);
    return b;
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double den = d1 - d3;
    if (!(den > 0)) return closestOnDegenerate(p, a, b, c, bary);
    const double v = d1 / den;
    if (bary) *bary = Vec3(1 - v, v, 0);
    return a + v * ab;
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    if (bary) *bary = Vec3(0, 0, 1);
    return c;
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double den = d2 - d6;
    if (!(den > 0)) return closestOnDegenerate(p, a, b, c, bary);
    const double w = d2 / den;
    if (bary) *bary = Vec3(1 - w, 0, w);
    return a + w * ac;
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double den = (d4 - d3) + (d5 - d6);
    if (!(den > 0)) return closestOnDegenerate(p, a, b, c, bary);
    const double w = (d4 - d3) / den;
    if (bary) *bary = Vec3(0, 1 - w, w);
    return b + w * (c - b);
  }
  const double den = va + vb + vc;
  if (!(den > 0)) return closestOnDegenerate(p, a, b, c, bary);
  const double v = vb / den, w = vc / den;
  if (bary) *bary = Vec3(1 - v - w, v, w);
  return a + v * ab + w * ac;
}

AabbTree::AabbTree(const TriangleMesh& mesh, const AabbTreeOptions& options) {
  const int n = mesh.numFaces();
  const int nv = mesh.numVertices();
  for (const Vec3& p : mesh.positions)
    if (!p.allFinite()) throw InvalidInputError("AABB tree: non-finite vertex position");
  std::vector<Vec3> centroids(n);
  tris_.resize(n);
  for (int f = 0; f < n; ++f) {
    const auto& t = mesh.triangles[f];
    for (int i = 0; i < 3; ++i)
      if (t[i] < 0 || t[i] >= nv)
        throw InvalidInputError("AABB tree: face " + std::to_string(f) +
                                " has an out-of-range vertex index");
    tris_[f] = {mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]};
    centroids[f] = (tris_[f].a + tris_[f].b + tris_[f].c) / 3.0;
  }
  if (n == 0) return;
  face_.resize(n);
  std::iota(face_.begin(), face_.end(), 0);
  nodes_.reserve(2 * (n / std::max(1, options.leaf_size)) + 2);
  build(0, n, centroids, std::max(1, options.leaf_size));
  // Store triangles in leaf order so a leaf's triangles are contiguous in memory.
  std::vector<Tri> ordered(n);
  slot_.assign(n, 0);
  for (int i = 0; i < n; ++i) {
    ordered[i] = tris_[face_[i]];
    slot_[face_[i]] = i;
  }
  tris_.swap(ordered);
}

int AabbTree::build(int begin, int end, std::vector<Vec3>& centroids, int leaf_size) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  Vec3 clo = lo, chi = hi;
  for (int i = begin; i < end; ++i) {
    const Tri& t = tris_[face_[i]];
    lo = lo.cwiseMin(t.a).cwiseMin(t.b).cwiseMin(t.c);
    hi = hi.cwiseMax(t.a).cwiseMax(t.b).cwiseMax(t.c);
    clo = clo.cwiseMin(centroids[face_[i]]);
    chi = chi.cwiseMax(centroids[face_[i]]);
  }
  for (int k = 0; k < 3; ++k) {
    nodes_[id].lo[k] = roundDown(lo[k]);
    nodes_[id].hi[k] = roundUp(hi[k]);
  }
  if (end - begin <= leaf_size) {
    nodes_[id].start = begin;
    nodes_[id].count = end - begin;
    return id;
  }
  int axis = 0;
  const Vec3 extent = chi - clo;
  if (extent[1] > extent[axis]) axis = 1;
  if (extent[2] > extent[axis]) axis = 2;
  const int mid = begin + (end - begin) / 2;
  std::nth_element(face_.begin() + begin, face_.begin() + mid, face_.begin() + end,
                   [&](int x, int y) { return centroids[x][axis] < centroids[y][axis]; });
  build(begin, mid, centroids, leaf_size);  // first child is id + 1
  const int second = build(mid, end, centroids, leaf_size);
  nodes_[id].start = second;
  nodes_[id].count = 0;
  return id;
}

double AabbTree::testTriangle(int t, const Vec3& p, ClosestPoint& best) const {
  const Tri& tri = tris_[t];
  Vec3 bary;
  const Vec3 q = closestPointOnTriangle(p, tri.a, tri.b, tri.c, &bary);
  const double d = (q - p).squaredNorm();
  if (d < best.squared_distance) {
    best.squared_distance = d;
    best.point = q;
    best.barycentric = bary;
    best.face = face_[t];
  }
  return d;
}

ClosestPoint AabbTree::closestPoint(const Vec3& p, int hint_face) const {
  ClosestPoint best;
  if (tris_.empty()) return best;
  if (hint_face >= 0 && hint_face < numTriangles()) testTriangle(slot_[hint_face], p, best);

  auto boxDistance = [&](const Node& n) {
    double d = 0;
    for (int k = 0; k < 3; ++k) {
      const double lo = n.lo[k] - p[k], hi = p[k] - n.hi[k];
      const double e = lo > 0 ? lo : (hi > 0 ? hi : 0.0);
      d += e * e;
    }
    return d;
  };

  int stack_node[kMaxDepth];
  double stack_dist[kMaxDepth];
  int sp = 0;
  int node = 0;
  double dist = boxDistance(nodes_[0]);
  for (;;) {
    if (dist < best.squared_distance) {
      const Node& n = nodes_[node];
      if (n.count > 0) {
        for (int t = n.start; t < n.start + n.count; ++t) testTriangle(t, p, best);
      } else {
        // Descend into the nearer child first; keep the other for later.
        int near = node + 1, far = n.start;
        double dn = boxDistance(nodes_[near]), df = boxDistance(nodes_[far]);
        if (df < dn) std::swap(near, far), std::swap(dn, df);
        if (df < best.squared_distance) {
          stack_node[sp] = far;
          stack_dist[sp] = df;
          ++sp;
        }
        node = near;
        dist = dn;
        continue;
      }
    }
    if (sp == 0) break;
    --sp;
    node = stack_node[sp];
    dist = stack_dist[sp];
  }
  return best;
}

}  // namespace aq
