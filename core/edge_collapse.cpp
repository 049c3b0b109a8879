#include "edge_collapse.h"

#include <algorithm>
#include <cmath>
#include <queue>

#include "aabb_tree.h"

namespace aq {

CollapsibleMesh::CollapsibleMesh(std::vector<Vec3> positions,
                                 const std::vector<std::array<int, 3>>& triangles)
    : positions_(std::move(positions)),
      tris_(triangles),
      alive_(triangles.size(), 1),
      deviation_(positions_.size(), 0.0) {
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

void CollapsibleMesh::around(int v, std::vector<int>* ring) const {
  std::vector<int>& out = *ring;
  out.clear();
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
}

int CollapsibleMesh::edgeTriangles(const std::vector<int>& ring, int u) const {
  int count = 0;
  for (int t : ring)
    for (int k = 0; k < 3; ++k)
      if (resolve(tris_[t][k]) == u) {
        ++count;
        break;
      }
  return count;
}

// A border edge at v: a neighbour that only one of v's triangles holds. The ring is walked
// once (each triangle's distinct corners, sorted), not once per neighbour.
bool CollapsibleMesh::onBorder(int v, const std::vector<int>& ring) const {
  std::vector<int>& held = held_;
  held.clear();
  for (int t : ring) {
    std::array<int, 3> r{resolve(tris_[t][0]), resolve(tris_[t][1]), resolve(tris_[t][2])};
    for (int k = 0; k < 3; ++k) {
      bool seen = r[k] == v;
      for (int j = 0; j < k && !seen; ++j) seen = r[j] == r[k];
      if (!seen) held.push_back(r[k]);
    }
  }
  std::sort(held.begin(), held.end());
  for (size_t i = 0; i < held.size();) {
    size_t j = i;
    while (j < held.size() && held[j] == held[i]) ++j;
    if (j - i == 1) return true;
    i = j;
  }
  return false;
}

void CollapsibleMesh::cornersOf(const std::vector<int>& ring, std::vector<int>* corners) const {
  std::vector<int>& out = *corners;
  out.clear();
  for (int t : ring)
    for (int k = 0; k < 3; ++k) out.push_back(resolve(tris_[t][k]));
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
}

bool CollapsibleMesh::collapse(int u, int v, bool border_only, double min_cosine,
                               double max_deviation) {
  u = resolve(u), v = resolve(v);
  if (u == v) return true;
  // Scratch rings and corner lists: a coarsening tries hundreds of
  // thousands of collapses, and allocating these each time was a tenth of
  // the whole run on the truck.
  std::vector<int>& ring_u = ring_u_;
  around(u, &ring_u);
  const int shared = edgeTriangles(ring_u, v);
  if (shared == 0 || (border_only && shared != 1)) return false;
  // A border vertex moves only along the border.
  if (shared != 1 && onBorder(u, ring_u)) return false;
  // Link condition: the common neighbours are the edge's opposite corners.
  std::vector<int>& ring_v = ring_v_;
  around(v, &ring_v);
  std::vector<int>&nu = corners_u_, &nv = corners_v_;
  cornersOf(ring_u, &nu);
  cornersOf(ring_v, &nv);
  int common = 0;
  for (int x : nu)
    if (x != u && x != v && std::binary_search(nv.begin(), nv.end(), x)) ++common;
  if (common != shared) return false;
  // No triangle would repeat one around v (a tetrahedron would fold into two
  // triangles over the same three corners).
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
  // A part never vanishes: the collapse of the last triangle of a part (a
  // lone triangle's edge) is refused.
  {
    auto dying = [&](int t) {
      bool has_u = false, has_v = false;
      for (int k = 0; k < 3; ++k) {
        const int x = resolve(tris_[t][k]);
        has_u = has_u || x == u;
        has_v = has_v || x == v;
      }
      return has_u && has_v;
    };
    auto keepsATriangle = [&](int w) {
      around(w, &ring_w_);
      for (int t : ring_w_)
        if (!dying(t)) return true;
      return false;
    };
    bool survives = keepsATriangle(v);
    for (int t : ring_u) {
      if (survives) break;
      if (!dying(t)) {
        survives = true;
        break;
      }
      for (int k = 0; k < 3 && !survives; ++k) {
        const int w = resolve(tris_[t][k]);
        survives = w != u && w != v && keepsATriangle(w);
      }
    }
    if (!survives) return false;
  }
  // The triangles of u that stay, with u moved onto v: none turns over or
  // flattens into a sliver, and (with a bound) u's point stays near them.
  const Vec3& target = positions_[v];
  const bool check_normals = min_cosine >= -0.5;  // below: topology only
  const bool check_deviation = std::isfinite(max_deviation);
  double nearest = std::numeric_limits<double>::infinity();
  for (int t : ring_u) {
    if (!check_normals && !check_deviation) break;
    std::array<int, 3> r;
    bool has_v = false;
    for (int k = 0; k < 3; ++k) has_v = (r[k] = resolve(tris_[t][k])) == v || has_v;
    if (has_v) continue;
    Vec3 q[3] = {positions_[r[0]], positions_[r[1]], positions_[r[2]]};
    const Vec3 before = (q[1] - q[0]).cross(q[2] - q[0]);
    for (int k = 0; k < 3; ++k)
      if (r[k] == u) q[k] = target;
    if (check_normals) {
      const Vec3 after = (q[1] - q[0]).cross(q[2] - q[0]);
      if (!(after.dot(before) > min_cosine * before.norm() * after.norm())) return false;
    }
    if (check_deviation)
      nearest = std::min(
          nearest,
          (closestPointOnTriangle(positions_[u], q[0], q[1], q[2]) - positions_[u]).norm());
  }
  // u's edge to v alone (a border vertex of a strip): the distance to v.
  double deviation = 0.0;
  if (check_deviation) {
    deviation = std::isfinite(nearest) ? nearest : (positions_[u] - target).norm();
    if (deviation_[u] + deviation > max_deviation) return false;
  }
  for (int t : ring_u) {
    bool has_v = false;
    for (int k = 0; k < 3; ++k) has_v = resolve(tris_[t][k]) == v || has_v;
    if (has_v) alive_[t] = 0;
  }
  merged_[u] = v;
  deviation_[v] = std::max(deviation_[v], deviation_[u] + deviation);
  // v's list holds only its living triangles: a vertex that takes in many
  // collapses (coarsening far past the mesh's edges) keeps a list of its
  // degree, not of everything it absorbed.
  std::vector<int>& star = incident_[v];
  star.assign(ring_v.begin(), ring_v.end());
  for (int t : ring_u)
    if (alive_[t]) star.push_back(t);
  star.erase(std::remove_if(star.begin(), star.end(), [&](int t) { return !alive_[t]; }), star.end());
  std::sort(star.begin(), star.end());
  star.erase(std::unique(star.begin(), star.end()), star.end());
  std::vector<int>().swap(incident_[u]);
  return true;
}

void CollapsibleMesh::coarsen(double target_edge, const std::vector<char>& pinned,
                              double max_deviation) {
  if (!(target_edge > 0)) return;
  auto isPinned = [&](int v) { return !pinned.empty() && pinned[v]; };
  struct Candidate {
    double length;
    int from, to;
    bool operator<(const Candidate& o) const { return length > o.length; }
  };
  std::priority_queue<Candidate> queue;
  auto push = [&](int a, int b) {
    const double len = (positions_[a] - positions_[b]).norm();
    if (len >= target_edge) return;
    if (!isPinned(a)) queue.push({len, a, b});
    if (!isPinned(b)) queue.push({len, b, a});
  };
  // After u went into v only the edges at v changed: they are pushed again
  // (all edges around v would make the queue grow with v's degree squared).
  std::vector<int> ring;
  auto pushAround = [&](int v) {
    around(v, &ring);
    for (int t : ring)
      for (int k = 0; k < 3; ++k)
        if (resolve(tris_[t][k]) == v) {
          push(v, resolve(tris_[t][(k + 1) % 3]));
          push(resolve(tris_[t][(k + 2) % 3]), v);  // the one before v (a border edge has no other)
          break;
        }
  };
  for (int t = 0; t < static_cast<int>(tris_.size()); ++t) {
    if (!alive_[t]) continue;
    for (int k = 0; k < 3; ++k) {
      const int a = resolve(tris_[t][k]), b = resolve(tris_[t][(k + 1) % 3]);
      if (a != b) push(a, b);
    }
  }
  while (!queue.empty()) {
    const Candidate c = queue.top();
    queue.pop();
    const int u = resolve(c.from), v = resolve(c.to);
    if (u != c.from || v != c.to || u == v) continue;
    if ((positions_[u] - positions_[v]).norm() != c.length) continue;
    if (collapse(u, v, false, 0.2, max_deviation)) pushAround(v);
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
