#include "edge_collapse.h"

#include <algorithm>
#include <queue>
#include <unordered_set>

namespace aq {

CollapsibleMesh::CollapsibleMesh(std::vector<Vec3> positions,
                                 const std::vector<std::array<int, 3>>& triangles)
    : positions_(std::move(positions)), tris_(triangles), alive_(triangles.size(), 1) {
  incident_.resize(positions_.size());
  merged_.resize(positions_.size());
  for (int v = 0; v < static_cast<int>(merged_.size()); ++v) merged_[v] = v;
  for (int t = 0; t < static_cast<int>(tris_.size()); ++t)
    for (int k = 0; k < 3; ++k) incident_[tris_[t][k]].push_back(t);
}

int CollapsibleMesh::resolve(int v) const {
  int root = v;
  while (merged_[root] != root) root = merged_[root];
  while (merged_[v] != root) {
    const int next = merged_[v];
    merged_[v] = root;
    v = next;
  }
  return root;
}

std::vector<int> CollapsibleMesh::around(int v) const {
  std::vector<int> out;
  for (int t : incident_[v]) {
    if (!alive_[t]) continue;
    for (int k = 0; k < 3; ++k)
      if (resolve(tris_[t][k]) == v) {
        out.push_back(t);
        break;
      }
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

int CollapsibleMesh::edgeTriangles(int u, int v) const {
  int count = 0;
  for (int t : around(u))
    for (int k = 0; k < 3; ++k)
      if (resolve(tris_[t][k]) == v) {
        ++count;
        break;
      }
  return count;
}

bool CollapsibleMesh::onBorder(int v) const {
  for (int t : around(v))
    for (int k = 0; k < 3; ++k) {
      const int q = resolve(tris_[t][k]);
      if (q != v && edgeTriangles(v, q) == 1) return true;
    }
  return false;
}

bool CollapsibleMesh::collapse(int u, int v, bool border_only, double min_cosine) {
  u = resolve(u), v = resolve(v);
  if (u == v) return true;
  const int shared = edgeTriangles(u, v);
  if (shared == 0 || (border_only && shared != 1)) return false;
  if (shared != 1 && onBorder(u)) return false;  // a border vertex moves only along the border
  // Link condition: the common neighbours are the edge's opposite corners.
  const std::vector<int> ring_u = around(u);
  std::unordered_set<int> nu, nv;
  for (int t : ring_u)
    for (int k = 0; k < 3; ++k) nu.insert(resolve(tris_[t][k]));
  for (int t : around(v))
    for (int k = 0; k < 3; ++k) nv.insert(resolve(tris_[t][k]));
  int common = 0;
  for (int x : nu)
    if (x != u && x != v && nv.count(x)) ++common;
  if (common != shared) return false;
  // No triangle would repeat one around v (a tetrahedron would fold into two
  // triangles over the same three corners).
  const std::vector<int> ring_v = around(v);
  for (int t : ring_u) {
    std::array<int, 3> r;
    bool has_v = false;
    for (int k = 0; k < 3; ++k) has_v = (r[k] = resolve(tris_[t][k])) == v || has_v;
    if (has_v) continue;
    for (int& x : r)
      if (x == u) x = v;
    std::sort(r.begin(), r.end());
    for (int w : ring_v) {
      std::array<int, 3> q{resolve(tris_[w][0]), resolve(tris_[w][1]), resolve(tris_[w][2])};
      std::sort(q.begin(), q.end());
      if (q == r) return false;
    }
  }
  // No triangle turns over or flattens into a sliver by moving u onto v.
  const Vec3& target = positions_[v];
  for (int t : ring_u) {
    if (min_cosine < -0.5) break;  // topology only
    std::array<int, 3> r;
    bool has_v = false;
    for (int k = 0; k < 3; ++k) has_v = (r[k] = resolve(tris_[t][k])) == v || has_v;
    if (has_v) continue;
    Vec3 q[3] = {positions_[r[0]], positions_[r[1]], positions_[r[2]]};
    const Vec3 before = (q[1] - q[0]).cross(q[2] - q[0]);
    for (int k = 0; k < 3; ++k)
      if (r[k] == u) q[k] = target;
    const Vec3 after = (q[1] - q[0]).cross(q[2] - q[0]);
    if (!(after.dot(before) > min_cosine * before.norm() * after.norm())) return false;
  }
  for (int t : ring_u) {
    bool has_v = false;
    for (int k = 0; k < 3; ++k) has_v = resolve(tris_[t][k]) == v || has_v;
    if (has_v)
      alive_[t] = 0;
    else
      incident_[v].push_back(t);
  }
  merged_[u] = v;
  return true;
}

void CollapsibleMesh::coarsen(double target_edge, const std::vector<char>& pinned) {
  if (!(target_edge > 0)) return;
  auto isPinned = [&](int v) { return !pinned.empty() && pinned[v]; };
  struct Candidate {
    double length;
    int from, to;
    bool operator<(const Candidate& o) const { return length > o.length; }
  };
  std::priority_queue<Candidate> queue;
  auto pushAround = [&](int p) {
    for (int t : around(p))
      for (int k = 0; k < 3; ++k) {
        const int a = resolve(tris_[t][k]), b = resolve(tris_[t][(k + 1) % 3]);
        const double len = (positions_[a] - positions_[b]).norm();
        if (len >= target_edge) continue;
        if (!isPinned(a)) queue.push({len, a, b});
        if (!isPinned(b)) queue.push({len, b, a});
      }
  };
  for (int v = 0; v < static_cast<int>(positions_.size()); ++v)
    if (resolve(v) == v && !isPinned(v) && !incident_[v].empty()) pushAround(v);
  while (!queue.empty()) {
    const Candidate c = queue.top();
    queue.pop();
    const int u = resolve(c.from), v = resolve(c.to);
    if (u != c.from || v != c.to || u == v) continue;
    if ((positions_[u] - positions_[v]).norm() != c.length) continue;
    if (collapse(u, v)) pushAround(v);
  }
}

std::vector<std::array<int, 3>> CollapsibleMesh::triangles() const {
  std::vector<std::array<int, 3>> out;
  for (int t = 0; t < static_cast<int>(tris_.size()); ++t) {
    if (!alive_[t]) continue;
    const std::array<int, 3> r{resolve(tris_[t][0]), resolve(tris_[t][1]), resolve(tris_[t][2])};
    if (r[0] != r[1] && r[1] != r[2] && r[2] != r[0]) out.push_back(r);
  }
  return out;
}

}  // namespace aq
