#include "aabb_tree.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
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

// Float box bounds rounded outward, so float storage never shrinks a box.
// (Bit stepping instead of std::nextafter: the libm call dominated tree builds.)
float stepFloat(float f, bool up) {
  if (f == 0)
    return up ? std::numeric_limits<float>::denorm_min()
              : -std::numeric_limits<float>::denorm_min();
  uint32_t bits;
  std::memcpy(&bits, &f, sizeof bits);
  bits += ((f > 0) == up) ? 1 : -1;  // away from zero when the step is outward
  std::memcpy(&f, &bits, sizeof bits);
  return f;
}

float roundDown(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) > x ? stepFloat(f, false) : f;
}

float roundUp(double x) {
  const float f = static_cast<float>(x);
  return static_cast<double>(f) < x ? stepFloat(f, true) : f;
}

constexpr int kMaxDepth = 128;  // tree depth <= 30 Morton bits + log2(faces) + 1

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
  std::vector<Prim> prims(n);
  Vec3 clo = Vec3::Constant(std::numeric_limits<double>::infinity()), chi = -clo;
  for (int f = 0; f < n; ++f) {
    const auto& t = mesh.triangles[f];
    for (int i = 0; i < 3; ++i)
      if (t[i] < 0 || t[i] >= nv)
        throw InvalidInputError("AABB tree: face " + std::to_string(f) +
                                " has an out-of-range vertex index");
    const Vec3 &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
    const Vec3 lo = a.cwiseMin(b).cwiseMin(c), hi = a.cwiseMax(b).cwiseMax(c);
    Prim& p = prims[f];
    for (int k = 0; k < 3; ++k) {
      p.lo[k] = roundDown(lo[k]);
      p.hi[k] = roundUp(hi[k]);
    }
    p.face = f;
    clo = clo.cwiseMin(0.5 * (lo + hi));
    chi = chi.cwiseMax(0.5 * (lo + hi));
  }
  if (n == 0) return;

  // Sort the triangles along a Morton (Z-order) curve of their box centres on a
  // 1024^3 grid with one scale for all axes; the tree then splits sorted ranges
  // (Lauterbach et al., "Fast BVH Construction on GPUs", 2009): O(n) after an
  // O(n) radix sort, several times faster than median splits with nth_element.
  const double extent = std::max((chi - clo).maxCoeff(), std::numeric_limits<double>::min());
  auto spread = [](uint32_t x) {  // 10 bits -> every third bit
    x = (x | (x << 16)) & 0x030000FFu;
    x = (x | (x << 8)) & 0x0300F00Fu;
    x = (x | (x << 4)) & 0x030C30C3u;
    x = (x | (x << 2)) & 0x09249249u;
    return x;
  };
  std::vector<uint32_t> code(n);
  for (int f = 0; f < n; ++f) {
    uint32_t q[3];
    for (int k = 0; k < 3; ++k) {
      const double centre = 0.5 * (static_cast<double>(prims[f].lo[k]) + prims[f].hi[k]);
      q[k] =
          static_cast<uint32_t>(std::clamp((centre - clo[k]) / extent * 1023.0 + 0.5, 0.0, 1023.0));
    }
    code[f] = (spread(q[0]) << 2) | (spread(q[1]) << 1) | spread(q[2]);
  }
  // Two stable 15-bit LSD radix passes over the 30-bit codes.
  std::vector<int> order(n), tmp(n);
  for (int f = 0; f < n; ++f) order[f] = f;
  std::vector<int> count(1 << 15);
  for (int shift = 0; shift < 30; shift += 15) {
    std::fill(count.begin(), count.end(), 0);
    for (int f = 0; f < n; ++f) ++count[(code[f] >> shift) & 0x7FFF];
    int sum = 0;
    for (int& c : count) sum += c, c = sum - c;
    for (int i = 0; i < n; ++i) tmp[count[(code[order[i]] >> shift) & 0x7FFF]++] = order[i];
    order.swap(tmp);
  }
  std::vector<Prim> sorted(n);
  std::vector<uint32_t> sorted_code(n);
  for (int i = 0; i < n; ++i) {
    sorted[i] = prims[order[i]];
    sorted_code[i] = code[order[i]];
  }

  nodes_.reserve(2 * (n / std::max(1, options.leaf_size)) + 2);
  build(sorted, sorted_code, 0, n, std::max(1, options.leaf_size));
  // Triangles in leaf order so a leaf's triangles are contiguous in memory.
  tris_.reserve(n);
  face_.resize(n);
  slot_.resize(n);
  for (int i = 0; i < n; ++i) {
    const int f = sorted[i].face;
    const auto& t = mesh.triangles[f];
    tris_.push_back({mesh.positions[t[0]], mesh.positions[t[1]], mesh.positions[t[2]]});
    face_[i] = f;
    slot_[f] = i;
  }
}

int AabbTree::build(const std::vector<Prim>& prims, const std::vector<uint32_t>& code, int begin,
                    int end, int leaf_size) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  if (end - begin <= leaf_size) {
    Node& node = nodes_[id];
    for (int k = 0; k < 3; ++k) {
      node.lo[k] = std::numeric_limits<float>::infinity();
      node.hi[k] = -std::numeric_limits<float>::infinity();
    }
    for (int i = begin; i < end; ++i)
      for (int k = 0; k < 3; ++k) {
        node.lo[k] = std::min(node.lo[k], prims[i].lo[k]);
        node.hi[k] = std::max(node.hi[k], prims[i].hi[k]);
      }
    node.start = begin;
    node.count = end - begin;
    return id;
  }
  // Split where the highest differing Morton bit of the range flips (a spatial
  // split of the node's octree cell); equal codes split at the median. Depth is
  // at most 30 bit splits plus log2(faces) median splits.
  int mid = begin + (end - begin) / 2;
  const uint32_t first = code[begin], last = code[end - 1];
  if (first != last) {
    const int bit = 31 - __builtin_clz(first ^ last);  // GCC and Clang (Emscripten)
    const uint32_t split = ((first >> bit) | 1u) << bit;
    mid = static_cast<int>(std::lower_bound(code.begin() + begin, code.begin() + end, split) -
                           code.begin());
  }
  build(prims, code, begin, mid, leaf_size);  // first child is id + 1
  const int second = build(prims, code, mid, end, leaf_size);
  // Boxes bottom-up: the union of the children's.
  Node& node = nodes_[id];
  const Node &l = nodes_[id + 1], &r = nodes_[second];
  for (int k = 0; k < 3; ++k) {
    node.lo[k] = std::min(l.lo[k], r.lo[k]);
    node.hi[k] = std::max(l.hi[k], r.hi[k]);
  }
  node.start = second;
  node.count = 0;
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

  const double px = p.x(), py = p.y(), pz = p.z();
  auto boxDistance = [px, py, pz](const Node& n) {  // squared; branch-free (maxsd)
    const double ex = std::max(std::max(n.lo[0] - px, px - n.hi[0]), 0.0);
    const double ey = std::max(std::max(n.lo[1] - py, py - n.hi[1]), 0.0);
    const double ez = std::max(std::max(n.lo[2] - pz, pz - n.hi[2]), 0.0);
    return ex * ex + ey * ey + ez * ez;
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
