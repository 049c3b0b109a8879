#include "short_edges.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <numeric>

#include "aabb_tree.h"
#include "union_find.h"

namespace aq {
namespace {

using Edge = std::pair<int, int>;
Edge key(int a, int b) { return {std::min(a, b), std::max(a, b)}; }

Vec3 newellNormal(const std::vector<Vec3>& positions, const std::vector<int>& face) {
  return polygonNormal(positions, face.data(), static_cast<int>(face.size()));
}

// Largest distance of a polygon's corners from its mean plane.
double nonPlanarity(const std::vector<Vec3>& positions, const std::vector<int>& face) {
  const Vec3 n = newellNormal(positions, face);
  if (!(n.norm() > 0)) return 0.0;
  const Vec3 unit = n.normalized();
  Vec3 centre = Vec3::Zero();
  for (int v : face) centre += positions[v];
  centre /= static_cast<double>(face.size());
  double worst = 0;
  for (int v : face) worst = std::max(worst, std::abs((positions[v] - centre).dot(unit)));
  return worst;
}

// The face after its vertex `moved` merges into `survivor`: on the edge the
// vertex is dropped, elsewhere it is replaced.
std::vector<int> mergedFace(const std::vector<int>& face, int moved, int survivor) {
  std::vector<int> out;
  out.reserve(face.size());
  const bool on_edge = std::find(face.begin(), face.end(), survivor) != face.end();
  for (int v : face) {
    if (v != moved)
      out.push_back(v);
    else if (!on_edge)
      out.push_back(survivor);
  }
  return out;
}

// One pass's view of the mesh: faces, their incidence, edges, borders.
struct PolygonState {
  std::vector<std::vector<int>> faces;
  std::vector<char> alive;
  std::vector<std::vector<int>> vertex_faces;
  std::map<Edge, std::vector<int>> edge_faces;
  std::vector<char> on_border;
  std::vector<int> loop_of;      // per vertex: its border loop's root, or -1
  std::map<int, int> loop_size;  // border edges per loop root

  void build(int num_vertices) {
    vertex_faces.assign(num_vertices, {});
    edge_faces.clear();
    for (int f = 0; f < static_cast<int>(faces.size()); ++f) {
      if (!alive[f]) continue;
      const auto& face = faces[f];
      for (size_t i = 0; i < face.size(); ++i) {
        vertex_faces[face[i]].push_back(f);
        edge_faces[key(face[i], face[(i + 1) % face.size()])].push_back(f);
      }
    }
    on_border.assign(num_vertices, 0);
    detail::UnionFind loops(num_vertices);
    for (const auto& [edge, fs] : edge_faces)
      if (fs.size() == 1) {
        on_border[edge.first] = on_border[edge.second] = 1;
        loops.unite(edge.first, edge.second);
      }
    loop_of.assign(num_vertices, -1);
    loop_size.clear();
    for (int v = 0; v < num_vertices; ++v)
      if (on_border[v]) loop_of[v] = loops.find(v);
    for (const auto& [edge, fs] : edge_faces)
      if (fs.size() == 1) ++loop_size[loop_of[edge.first]];
  }

  std::vector<int> neighbours(int v) const {
    std::vector<int> out;
    for (int f : vertex_faces[v]) {
      const auto& face = faces[f];
      const int k = static_cast<int>(face.size());
      const int i = static_cast<int>(std::find(face.begin(), face.end(), v) - face.begin());
      out.push_back(face[(i + 1) % k]);
      out.push_back(face[(i + k - 1) % k]);
    }
    std::sort(out.begin(), out.end());
    out.erase(std::unique(out.begin(), out.end()), out.end());
    return out;
  }

  // Turning angle of the border at a border vertex (0: straight on).
  double borderTurn(int v, const std::vector<Vec3>& positions) const {
    std::vector<int> ends;
    for (int u : neighbours(v)) {
      const auto it = edge_faces.find(key(u, v));
      if (it != edge_faces.end() && it->second.size() == 1) ends.push_back(u);
    }
    if (ends.size() != 2) return 0.0;
    const Vec3 a = positions[v] - positions[ends[0]], b = positions[ends[1]] - positions[v];
    return std::atan2(a.cross(b).norm(), a.dot(b));
  }
};

// Change in how far the edge's faces are from quads (Σ |corners − 4|) when
// each loses a corner: a triangle goes, a pentagon becomes a quad, a hexagon
// a pentagon, a quad a triangle. Counting only the faces that are not quads
// left the hexagons with two short sides (a cell with line ends beside two
// of its corners) as they were: over the 126 rows of the real meshes it gave
// 2 % more quads but RMS 1.000x / 0.987x instead of 0.995x / 0.982x.
int distanceFromQuadsChange(const PolygonState& s, const std::vector<int>& edge_faces) {
  int change = 0;
  for (int f : edge_faces) change += s.faces[f].size() == 4 ? 1 : -1;
  return change;
}

// The link condition and the border rules for merging a and b (see the header).
bool topologyAllows(const PolygonState& s, int a, int b, const std::vector<int>& edge_faces) {
  for (int f : s.vertex_faces[a]) {
    const bool on_edge = std::find(edge_faces.begin(), edge_faces.end(), f) != edge_faces.end();
    if (!on_edge && std::find(s.faces[f].begin(), s.faces[f].end(), b) != s.faces[f].end())
      return false;  // a face holds both apart: it would repeat a vertex
  }
  const bool border_edge = edge_faces.size() == 1;
  if (s.on_border[a] && s.on_border[b] && !border_edge) return false;  // pinches
  if (border_edge && s.loop_size.at(s.loop_of[a]) < 4) return false;
  std::vector<int> allowed;  // third corners of the triangles on the edge
  for (int f : edge_faces) {
    if (s.faces[f].size() != 3) continue;
    for (int c : s.faces[f])
      if (c != a && c != b) {
        const bool ac = s.edge_faces.at(key(a, c)).size() == 1;
        const bool bc = s.edge_faces.at(key(b, c)).size() == 1;
        if (ac && bc) return false;  // the triangle would leave its border
        allowed.push_back(c);
      }
  }
  const std::vector<int> na = s.neighbours(a), nb = s.neighbours(b);
  std::vector<int> common;
  std::set_intersection(na.begin(), na.end(), nb.begin(), nb.end(), std::back_inserter(common));
  for (int c : common)
    if (std::find(allowed.begin(), allowed.end(), c) == allowed.end()) return false;
  return true;
}

// Whether the faces around the merged vertex still make one fan of a
// manifold: every edge at it on one or two faces, consistently oriented,
// one fan, no two faces sharing two edges (a tetrahedron would fold into a
// pillow of two triangles, and the pillow vanish).
bool fanAllows(const PolygonState& s, int moved, int survivor) {
  std::vector<std::vector<int>> around;
  for (int v : {moved, survivor})
    for (int f : s.vertex_faces[v]) {
      if (v == survivor &&
          std::find(s.faces[f].begin(), s.faces[f].end(), moved) != s.faces[f].end())
        continue;  // on the edge: already taken with `moved`
      std::vector<int> face = v == moved ? mergedFace(s.faces[f], moved, survivor) : s.faces[f];
      if (face.size() >= 3) around.push_back(std::move(face));
    }
  if (around.empty()) return false;
  std::map<int, int> out_edges, in_edges;  // per neighbour: faces with s→x, with x→s
  std::vector<std::pair<int, int>> sides(around.size());  // per face: (previous, next) at s
  for (size_t i = 0; i < around.size(); ++i) {
    const auto& face = around[i];
    const int k = static_cast<int>(face.size());
    const int at = static_cast<int>(std::find(face.begin(), face.end(), survivor) - face.begin());
    sides[i] = {face[(at + k - 1) % k], face[(at + 1) % k]};
    if (++out_edges[sides[i].second] > 1 || ++in_edges[sides[i].first] > 1) return false;
  }
  // One fan: walk from a face across the edges at s.
  std::vector<char> seen(around.size(), 0);
  std::vector<size_t> stack{0};
  seen[0] = 1;
  size_t reached = 1;
  while (!stack.empty()) {
    const size_t i = stack.back();
    stack.pop_back();
    for (size_t j = 0; j < around.size(); ++j)
      if (!seen[j] && (sides[j].first == sides[i].second || sides[j].second == sides[i].first)) {
        seen[j] = 1;
        ++reached;
        stack.push_back(j);
      }
  }
  if (reached != around.size()) return false;
  for (size_t i = 0; i < around.size(); ++i)
    for (size_t j = i + 1; j < around.size(); ++j) {
      int shared = 0;
      const auto& fi = around[i];
      const auto& fj = around[j];
      for (size_t x = 0; x < fi.size(); ++x)
        for (size_t y = 0; y < fj.size(); ++y)
          shared += key(fi[x], fi[(x + 1) % fi.size()]) == key(fj[y], fj[(y + 1) % fj.size()]);
      if (shared > 1) return false;
    }
  return true;
}

// Whether moving `moved` onto `survivor` keeps every face around it from
// turning over or degenerating, and the surface where it was within
// max_deviation of the faces that replace it (a thin lobe's tip, a convex
// corner of a border, would be cut off).
bool geometryAllows(const PolygonState& s, const std::vector<Vec3>& positions, int moved,
                    int survivor, double min_cosine, double max_deviation) {
  const Vec3& p = positions[moved];
  double deviation = std::numeric_limits<double>::infinity();
  auto nearer = [&](const std::vector<int>& face) {
    for (size_t i = 1; i + 1 < face.size(); ++i)
      deviation =
          std::min(deviation, (closestPointOnTriangle(p, positions[face[0]], positions[face[i]],
                                                      positions[face[i + 1]]) -
                               p)
                                  .norm());
  };
  for (int f : s.vertex_faces[moved]) {
    const std::vector<int> after = mergedFace(s.faces[f], moved, survivor);
    if (after.size() < 3) continue;  // a triangle on the edge: removed
    const Vec3 n0 = newellNormal(positions, s.faces[f]), n1 = newellNormal(positions, after);
    const double l0 = n0.norm(), l1 = n1.norm();
    if (!(l1 > 1e-14 * (l0 + 1e-300)) || n0.dot(n1) < min_cosine * l0 * l1) return false;
    // A face that loses a corner must not fold more than it did.
    if (after.size() < s.faces[f].size() &&
        nonPlanarity(positions, after) >
            std::max(nonPlanarity(positions, s.faces[f]), max_deviation))
      return false;
    nearer(after);
  }
  for (int f : s.vertex_faces[survivor])
    if (std::find(s.faces[f].begin(), s.faces[f].end(), moved) == s.faces[f].end())
      nearer(s.faces[f]);
  return deviation <= max_deviation;
}

// Removes unused vertices and dead faces; flags follow their faces.
void compact(const PolygonState& s, PolygonMesh* mesh, std::vector<char>* flags,
             std::vector<int>* vertex_map) {
  std::vector<int> index(mesh->numVertices(), -1);
  PolygonMesh out;
  std::vector<char> out_flags;
  for (size_t f = 0; f < s.faces.size(); ++f) {
    if (!s.alive[f]) continue;
    std::vector<int> face;
    for (int v : s.faces[f]) {
      if (index[v] < 0) {
        index[v] = out.numVertices();
        out.positions.push_back(mesh->positions[v]);
      }
      face.push_back(index[v]);
    }
    out.addFace(face);
    if (flags && !flags->empty()) out_flags.push_back((*flags)[f]);
  }
  *mesh = std::move(out);
  if (flags && !flags->empty()) *flags = std::move(out_flags);
  if (vertex_map) *vertex_map = std::move(index);
}

}  // namespace

int collapseShortEdges(PolygonMesh* mesh, std::vector<char>* flags, const ShortEdgeOptions& options,
                       const std::vector<char>& pinned, std::vector<int>* vertex_map) {
  const int nv = mesh->numVertices();
  if (vertex_map) {
    vertex_map->resize(nv);
    std::iota(vertex_map->begin(), vertex_map->end(), 0);
  }
  if (!(options.max_length > 0) || mesh->numFaces() == 0) return 0;
  const std::vector<Vec3>& positions = mesh->positions;
  auto isPinned = [&](int v) { return !pinned.empty() && pinned[v]; };
  const double max_deviation =
      options.max_deviation > 0 ? options.max_deviation : 0.1 * options.max_length;
  PolygonState s;
  for (int f = 0; f < mesh->numFaces(); ++f)
    s.faces.emplace_back(mesh->face(f), mesh->face(f) + mesh->faceSize(f));
  s.alive.assign(s.faces.size(), 1);
  int collapsed = 0;
  for (int pass = 0; pass < options.max_passes; ++pass) {
    s.build(nv);
    std::vector<std::pair<double, Edge>> candidates;
    for (const auto& [edge, fs] : s.edge_faces) {
      const double length = (positions[edge.first] - positions[edge.second]).norm();
      if (length < options.max_length && distanceFromQuadsChange(s, fs) < 0)
        candidates.push_back({length, edge});
    }
    std::sort(candidates.begin(), candidates.end());
    std::vector<char> dirty(nv, 0);  // vertices of faces changed in this pass
    int this_pass = 0;
    for (const auto& [length, edge] : candidates) {
      const auto [a, b] = edge;
      if (dirty[a] || dirty[b] || (isPinned(a) && isPinned(b))) continue;
      const std::vector<int>& edge_faces = s.edge_faces.at(edge);  // fixed within a pass
      if (!topologyAllows(s, a, b, edge_faces)) continue;
      // The survivor: the pinned vertex, the one on the border, the sharper corner.
      std::vector<std::pair<int, int>> orders;  // (moved, survivor)
      if (isPinned(a))
        orders = {{b, a}};
      else if (isPinned(b))
        orders = {{a, b}};
      else if (s.on_border[a] && !s.on_border[b])
        orders = {{b, a}};
      else if (s.on_border[b] && !s.on_border[a])
        orders = {{a, b}};
      else if (s.on_border[a] && s.borderTurn(a, positions) < s.borderTurn(b, positions))
        orders = {{a, b}, {b, a}};
      else
        orders = {{b, a}, {a, b}};
      if (s.on_border[a] && s.on_border[b]) orders.resize(1);  // a border corner never moves
      for (const auto& [moved, survivor] : orders) {
        if (!fanAllows(s, moved, survivor) ||
            !geometryAllows(s, positions, moved, survivor, options.min_cosine, max_deviation))
          continue;
        for (int f : s.vertex_faces[a])
          for (int v : s.faces[f]) dirty[v] = 1;
        for (int f : s.vertex_faces[b])
          for (int v : s.faces[f]) dirty[v] = 1;
        for (int f : s.vertex_faces[moved]) {
          s.faces[f] = mergedFace(s.faces[f], moved, survivor);
          if (s.faces[f].size() < 3) s.alive[f] = 0;
        }
        if (edge_faces.size() == 1) --s.loop_size[s.loop_of[survivor]];
        ++this_pass;
        break;
      }
    }
    collapsed += this_pass;
    if (this_pass == 0) break;
  }
  if (collapsed > 0) compact(s, mesh, flags, vertex_map);
  return collapsed;
}

}  // namespace aq
