#include "cell_repair.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <deque>
#include <map>
#include <numeric>
#include <optional>
#include <queue>
#include <string>
#include <unordered_map>
#include <unordered_set>

#include "aabb_tree.h"
#include "edge_collapse.h"
#include "errors.h"
#include "parallel.h"
#include "quad_pairing.h"
#include "union_find.h"

namespace aq {

namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) {
    a = find(a), b = find(b);
    if (a != b) parent[std::max(a, b)] = std::min(a, b);
  }
};

}  // namespace

// ---- parts ---------------------------------------------------------------------

std::vector<PartTopology> partTopologies(const TriangleMesh& mesh, const Topology& topo) {
  const int nc = topo.numComponents();
  std::vector<PartTopology> parts(nc);
  std::vector<int> vertex_part(mesh.numVertices(), -1);
  for (int f = 0; f < topo.numFaces(); ++f) {
    const int c = topo.faceComponent()[f];
    parts[c].euler += 1;
    for (int k = 0; k < 3; ++k) vertex_part[mesh.triangles[f][k]] = c;
  }
  for (int c : vertex_part)
    if (c >= 0) parts[c].euler += 1;
  for (int e = 0; e < topo.numEdges(); ++e)
    parts[topo.faceComponent()[Topology::face(topo.edgeHalfedge(e))]].euler -= 1;
  for (const auto& loop : topo.boundaryLoops())
    if (!loop.empty()) ++parts[topo.faceComponent()[Topology::face(loop[0])]].boundary_loops;
  return parts;
}

PolygonMeshCheck checkFaces(const PolygonMesh& mesh, const std::vector<int>& faces) {
  PolygonMesh part;
  std::unordered_map<int, int> index;
  for (int f : faces) {
    std::vector<int> face;
    for (int i = 0; i < mesh.faceSize(f); ++i) {
      const int v = mesh.face(f)[i];
      auto it = index.find(v);
      if (it == index.end()) {
        it = index.emplace(v, part.numVertices()).first;
        part.positions.push_back(mesh.positions[v]);
      }
      face.push_back(it->second);
    }
    part.addFace(face);
  }
  return checkPolygonMesh(part);
}

bool partValid(const PolygonMesh& m, const std::vector<int>& faces, const PartTopology& want) {
  if (faces.empty()) return false;
  const PolygonMeshCheck c = checkFaces(m, faces);
  return c.valid() && c.components == 1 && c.euler_characteristic == want.euler &&
         c.boundary_loops == want.boundary_loops;
}

namespace {

// Faces (of the subset) that repeat a vertex, or share an edge or a vertex
// with other faces in a way that is not a manifold: more than two faces on an
// edge, two faces running an edge the same way, or a vertex whose faces form
// more than one fan.
std::vector<int> badlyJoinedFaces(const PolygonMesh& mesh, const std::vector<int>& faces) {
  std::vector<int> out;
  std::unordered_map<long long, std::vector<std::pair<int, int>>> edges;  // (face, ±1)
  std::unordered_map<int, std::vector<std::pair<int, int>>> corners;      // vertex → (prev, next)
  std::unordered_map<int, std::vector<int>> vertex_faces;
  for (int f : faces) {
    const int n = mesh.faceSize(f);
    const int* p = mesh.face(f);
    bool repeats = n < 3;
    for (int i = 0; i < n && !repeats; ++i)
      for (int j = i + 1; j < n && !repeats; ++j) repeats = p[i] == p[j];
    if (repeats) out.push_back(f);
    for (int i = 0; i < n; ++i) {
      const int a = p[i], b = p[(i + 1) % n];
      const long long key = (static_cast<long long>(std::min(a, b)) << 32) | std::max(a, b);
      edges[key].push_back({f, a < b ? 1 : -1});
      corners[b].push_back({a, p[(i + 2) % n]});
      vertex_faces[b].push_back(f);
    }
  }
  for (const auto& [key, uses] : edges)
    if (uses.size() > 2 || (uses.size() == 2 && uses[0].second == uses[1].second))
      for (const auto& u : uses) out.push_back(u.first);
  // A manifold vertex's corners chain (next of one = prev of another) into one fan.
  for (const auto& [v, list] : corners) {
    const int n = static_cast<int>(list.size());
    if (n <= 1) continue;
    UnionFind chains(n);
    std::unordered_map<int, int> by_prev;
    for (int i = 0; i < n; ++i) by_prev[list[i].first] = i;
    for (int i = 0; i < n; ++i) {
      auto it = by_prev.find(list[i].second);
      if (it != by_prev.end()) chains.unite(i, it->second);
    }
    int roots = 0;
    for (int i = 0; i < n; ++i) roots += chains.find(i) == i;
    if (roots > 1)
      for (int f : vertex_faces.at(v)) out.push_back(f);
  }
  std::sort(out.begin(), out.end());
  out.erase(std::unique(out.begin(), out.end()), out.end());
  return out;
}

// Faces of an extraction per part of the mesh (through their vertices' nodes).
std::vector<int> faceParts(const LineGraph& g, const Topology& topo, const Extraction& ex) {
  const PolygonMesh& m = ex.mesh;
  std::vector<int> part(m.numFaces(), -1);
  for (int f = 0; f < m.numFaces(); ++f)
    for (int i = 0; i < m.faceSize(f) && part[f] < 0; ++i) {
      const int node = ex.vertex_node[m.face(f)[i]];
      if (node >= 0 && g.nodes[node].face >= 0 && g.nodes[node].face < topo.numFaces())
        part[f] = topo.faceComponent()[g.nodes[node].face];
    }
  return part;
}

// Per face of an extraction with `faces` faces: its cycle in `cells` (-1: none).
std::vector<int> faceCycles(const CellComplex& cells, int faces) {
  std::vector<int> face_cycle(faces, -1);
  for (int c = 0; c < cells.numCycles(); ++c)
    if (cells.cycle_face[c] >= 0) face_cycle[cells.cycle_face[c]] = c;
  return face_cycle;
}

// Per triangle of fanTriangulate(mesh) or triangulate(mesh): the face it
// comes from (an n-gon gives n − 2 triangles, in face order).
// Every face as a fan from its first corner, for the repair's nearest-face
// lookups on the dense cells. Not triangulate(), which keeps the triangles of
// a non-convex face inside it: with it, the x-end idler with creases at 2000
// vertices uniformly repaired 193 cells instead of 39 at the same spacing
// (22.8 % of its area instead of 11.2 %), and over the 126 rows of the real
// meshes the RMS was 0.998× against 0.997× with these fans.
TriangleMesh fanTriangulate(const PolygonMesh& mesh) {
  TriangleMesh out;
  out.positions = mesh.positions;
  for (int f = 0; f < mesh.numFaces(); ++f) {
    const int* v = mesh.face(f);
    for (int i = 1; i + 1 < mesh.faceSize(f); ++i) out.triangles.push_back({v[0], v[i], v[i + 1]});
  }
  return out;
}
std::vector<int> fanTriangleFaces(const PolygonMesh& mesh) {
  std::vector<int> triangle_face;
  for (int f = 0; f < mesh.numFaces(); ++f)
    for (int i = 2; i < mesh.faceSize(f); ++i) triangle_face.push_back(f);
  return triangle_face;
}

// ---- arcs ----------------------------------------------------------------------

// Calls f(p, q) for every segment p → q (point indices) of an arc, along its line.
template <class F>
void forEachSegment(const LineGraph& g, const CellArc& arc, F&& f) {
  const DenseLine& line = g.lines[arc.line];
  const int np = static_cast<int>(line.points.size());
  const int a = line.node_points[arc.from_index], b = line.node_points[arc.to_index];
  int count = b - a;
  if (line.closed) {
    count = ((b - a) % np + np) % np;
    if (count == 0) count = np;
  }
  for (int s = 0; s < count; ++s) {
    const int p = line.closed ? (a + s) % np : a + s;
    const int q = line.closed ? (p + 1) % np : p + 1;
    f(p, q);
  }
}

// A chord: the piece of a kept interior line's polyline inside one triangle.
struct Chord {
  int arc = -1;        // CellArc id
  int p = -1, q = -1;  // point indices of the line, p → q along it
};

// The chords of the live arcs of an extraction in triangle t.
std::vector<Chord> chordsIn(const LineGraph& g, const CellComplex& cells, const CellDefects& index,
                            int t) {
  std::vector<Chord> out;
  for (int k = index.face_segment_start[t]; k < index.face_segment_start[t + 1]; ++k) {
    const auto [l, p] = index.face_segments[k];
    const int node_index = index.point_node[index.point_start[l] + p];
    if (node_index < 0) continue;
    const int a = cells.arc_cover[cells.line_start[l] + node_index];
    if (a < 0 || !cells.arcs[a].alive) continue;
    const DenseLine& line = g.lines[l];
    const int np = static_cast<int>(line.points.size());
    out.push_back({a, p, line.closed ? (p + 1) % np : p + 1});
  }
  return out;
}

// The static part of CellDefects: where the lines run.
void indexSegments(const LineGraph& g, const TriangleMesh& mesh, const Topology& topo,
                   CellDefects* d) {
  const int nf = mesh.numFaces();
  const int nl = static_cast<int>(g.lines.size());
  d->point_start.assign(nl + 1, 0);
  for (int l = 0; l < nl; ++l)
    d->point_start[l + 1] = d->point_start[l] + static_cast<int>(g.lines[l].points.size());
  d->point_node.assign(d->point_start[nl], -1);
  std::vector<int> count(nf + 1, 0);
  for (int l = 0; l < nl; ++l) {
    const DenseLine& line = g.lines[l];
    const int np = static_cast<int>(line.points.size()), nn = static_cast<int>(line.nodes.size());
    // Points before the first node of a closed line follow its last node.
    int node = line.closed && nn > 0 ? nn - 1 : -1;
    for (int p = 0, next = 0; p < np; ++p) {
      while (next < nn && line.node_points[next] <= p) node = next++;
      d->point_node[d->point_start[l] + p] = node;
      const bool has_next = line.closed || p + 1 < np;
      if (line.family >= 0 && has_next && line.points[p].face >= 0 && line.points[p].face < nf)
        ++count[line.points[p].face + 1];
    }
  }
  for (int t = 0; t < nf; ++t) count[t + 1] += count[t];
  d->face_segment_start = count;
  d->face_segments.resize(count[nf]);
  for (int l = 0; l < nl; ++l) {
    const DenseLine& line = g.lines[l];
    if (line.family < 0) continue;  // interior lines, crease lines too
    const int np = static_cast<int>(line.points.size());
    for (int p = 0; p < np; ++p) {
      const int t = line.points[p].face;
      if ((line.closed || p + 1 < np) && t >= 0 && t < nf) d->face_segments[count[t]++] = {l, p};
    }
  }
  // Nodes at mesh vertices: the boundary's corners, and crease lines joined at
  // a crease corner (on an edge or in a face around it).
  for (const DenseLine& line : g.lines)
    for (const LinePoint& p : line.points) {
      if (p.node < 0) continue;
      if (line.family < 0 && (g.nodes[p.node].kind != NodeKind::Corner || p.edge >= 0)) continue;
      auto at = [&](int v) {
        if (mesh.positions[v] == p.position) d->vertex_corners.push_back({v, p.node});
      };
      if (p.edge >= 0) {
        const int h = topo.edgeHalfedge(p.edge);
        at(topo.from(h));
        at(topo.to(h));
      } else if (p.face >= 0 && p.face < nf) {
        for (int v : mesh.triangles[p.face]) at(v);
      }
    }
  std::sort(d->vertex_corners.begin(), d->vertex_corners.end());
  d->vertex_corners.erase(std::unique(d->vertex_corners.begin(), d->vertex_corners.end()),
                          d->vertex_corners.end());
  // The boundary lines' points at the first vertex of each border edge.
  d->border_edge_point.assign(topo.numEdges(), -1);
  for (int l = 0; l < nl; ++l) {
    const DenseLine& line = g.lines[l];
    if (line.family >= 0) continue;  // boundary lines only
    for (int p = 0; p < static_cast<int>(line.points.size()); ++p) {
      const LinePoint& lp = line.points[p];
      if (lp.edge >= 0 || lp.face < 0 || lp.face >= nf) continue;
      for (int k = 0; k < 3; ++k) {
        const int h = 3 * lp.face + k;
        if (topo.twin(h) < 0 && mesh.positions[topo.from(h)] == lp.position)
          d->border_edge_point[topo.edge(h)] = d->point_start[l] + p;
      }
    }
  }
}

// ---- the arrangement of one triangle ---------------------------------------------

long long vertexKey(int v) { return (1LL << 60) | v; }
long long nodeKey(int n) { return (2LL << 60) | n; }
long long linePointKey(int line, int point) {
  return (3LL << 60) | (static_cast<long long>(line) << 28) | point;
}

// The key of a line's point in an arrangement: its node's, or its own.
long long linePointArrangementKey(const LineGraph& g, int line, int point) {
  const int node = g.lines[line].points[point].node;
  return node >= 0 ? nodeKey(node) : linePointKey(line, point);
}

struct ArrangementPoint {
  long long key = 0;
  Vec2 xy = Vec2::Zero();
  int w_vertex = -1;          // a corner of the triangle
  int node = -1;              // a graph node
  int line = -1, point = -1;  // where it lies on a line (for the stitching)
};

// A piece of a triangle between its chords.
struct Piece {
  std::vector<int> ring;                   // arrangement points, counter-clockwise
  int cycle = -1;                          // the cycle on its left along its chords; -1: no chord
  std::vector<std::pair<int, int>> sides;  // (mesh edge, gap along it) of its side pieces
  std::vector<int> border_cycles;          // the cycles of the boundary lines it lies along
};

struct Arrangement {
  std::vector<ArrangementPoint> points;
  std::vector<Piece> pieces;
  bool ok = true;      // the chords cut the triangle consistently
  bool whole = false;  // not ok, and pieces holds the whole triangle (wholeTriangle)
};

// Halfedge of face f on mesh edge e, or -1.
int halfedgeOn(const Topology& topo, int f, int e) {
  for (int k = 0; k < 3; ++k)
    if (topo.edge(3 * f + k) == e) return 3 * f + k;
  return -1;
}

// The cycle of the boundary line's half-arc along gap `gap` of border edge e
// (the interior side), or -1 (not a border edge).
int borderCycle(const LineGraph& g, const CellComplex& cells, const CellDefects& index, int e,
                int gap) {
  if (e >= static_cast<int>(index.border_edge_point.size())) return -1;
  const int start = index.border_edge_point[e];
  if (start < 0) return -1;
  const int l =
      static_cast<int>(std::upper_bound(index.point_start.begin(), index.point_start.end(), start) -
                       index.point_start.begin() - 1);
  const DenseLine& line = g.lines[l];
  const int np = static_cast<int>(line.points.size());
  const int p = (start - index.point_start[l] + gap) % np;
  const int node_index = index.point_node[index.point_start[l] + p];
  if (node_index < 0) return -1;
  const int a = cells.arc_cover[cells.line_start[l] + node_index];
  return a >= 0 ? cells.half_arc_cycle[2 * a] : -1;
}

// A side piece or a chord of one triangle's arrangement.
struct CutSegment {
  int a, b;
  int chord;      // -1: a piece of the triangle's side
  int side, gap;  // for side pieces: side k (halfedge 3t + k) and the gap index along it
};

// What cutting one triangle needs besides its result, kept between triangles so that cutting
// every triangle of a part allocates nothing per triangle (it runs over up to 150k of them).
struct CutScratch {
  std::vector<CutSegment> segments;
  std::array<std::vector<std::pair<double, int>>, 3> on_side;
  std::vector<int> on_side_of;
  std::vector<std::vector<int>> out;
  std::vector<int> slot;
  std::vector<char> used;
  std::vector<std::pair<int, int>> ranked;
};

// A triangle whose chords do not cut it consistently (two lines of the two
// families that run on top of each other, crossing in every triangle, as
// beside a crease on the tray at 4000 vertices): one piece, the triangle
// with the points on its sides, whose chords' cycles all border it. A
// repair that reaches it covers it whole, rather than failing and leaving
// the part to its own triangles.
void wholeTriangle(const LineGraph& g, const Topology& topo, const CellComplex& cells,
                   const CellDefects& index_of, int t, const std::vector<Chord>& chords,
                   const std::vector<CutSegment>& segments, Arrangement& arr) {
  Piece piece;
  for (const CutSegment& sg : segments) {
    if (sg.chord >= 0) continue;
    piece.ring.push_back(sg.a);  // the sides' pieces, in order around the triangle
    const int e = topo.edge(3 * t + sg.side);
    piece.sides.push_back({e, sg.gap});
    const int c = borderCycle(g, cells, index_of, e, sg.gap);
    if (c >= 0) piece.border_cycles.push_back(c);
  }
  for (const Chord& ch : chords)
    for (int side = 0; side < 2; ++side) {
      const int c = cells.half_arc_cycle[2 * ch.arc + side];
      if (c >= 0) piece.border_cycles.push_back(c);
    }
  std::sort(piece.border_cycles.begin(), piece.border_cycles.end());
  piece.border_cycles.erase(std::unique(piece.border_cycles.begin(), piece.border_cycles.end()),
                            piece.border_cycles.end());
  arr.pieces.assign(1, std::move(piece));
  arr.whole = true;
}

// The arrangement of triangle t cut by its chords, into arr (cleared first).
void cutTriangleInto(const LineGraph& g, const TriangleMesh& mesh, const Topology& topo,
                     const CellComplex& cells, const CellDefects& index_of, int t,
                     const std::vector<Chord>& chords, CutScratch& scratch, Arrangement& arr) {
  arr.points.clear();
  arr.pieces.clear();
  arr.ok = true;
  arr.whole = false;
  const auto& corner = mesh.triangles[t];
  const Vec3 p0 = mesh.positions[corner[0]];
  const Vec3 u = (mesh.positions[corner[1]] - p0).normalized();
  const Vec3 n = (mesh.positions[corner[1]] - p0).cross(mesh.positions[corner[2]] - p0);
  const Vec3 w = n.cross(u).normalized();
  auto planar = [&](const Vec3& p) { return Vec2((p - p0).dot(u), (p - p0).dot(w)); };
  if (chords.empty()) {  // most triangles: one piece, the triangle itself
    Piece piece;
    for (int k = 0; k < 3; ++k) {
      arr.points.push_back({vertexKey(corner[k]), planar(mesh.positions[corner[k]]), corner[k]});
      piece.ring.push_back(k);
      const int e = topo.edge(3 * t + k);
      piece.sides.push_back({e, 0});
      const int c = borderCycle(g, cells, index_of, e, 0);
      if (c >= 0) piece.border_cycles.push_back(c);
    }
    arr.pieces.push_back(std::move(piece));
    return;
  }
  std::vector<ArrangementPoint>& pts = arr.points;
  // A triangle holds a few dozen points at most: a linear search beats hashing.
  auto addPoint = [&](const ArrangementPoint& ap) {
    for (int i = 0; i < static_cast<int>(pts.size()); ++i)
      if (pts[i].key == ap.key) return i;
    pts.push_back(ap);
    return static_cast<int>(pts.size()) - 1;
  };
  for (int k = 0; k < 3; ++k) {
    ArrangementPoint c;
    c.key = vertexKey(corner[k]);
    c.xy = planar(mesh.positions[corner[k]]);
    c.w_vertex = corner[k];
    addPoint(c);
  }
  using Segment = CutSegment;
  std::vector<Segment>& segments = scratch.segments;
  segments.clear();
  auto& on_side = scratch.on_side;
  for (auto& side : on_side) side.clear();
  std::vector<int>& on_side_of = scratch.on_side_of;  // per point: its side (corners: -1)
  on_side_of.assign(3, -1);
  // A line's point, on the side it lies on (if any); -1: its edge is not one of t's.
  // A point at a corner of t (a crease line joined at a corner vertex) is that
  // corner, in every triangle around it.
  auto addLinePoint = [&](int line_id, int i) {
    const LinePoint& lp = g.lines[line_id].points[i];
    for (int k = 0; k < 3; ++k)
      if (lp.position == mesh.positions[corner[k]]) return k;
    ArrangementPoint ap;
    ap.key = linePointArrangementKey(g, line_id, i);
    ap.xy = planar(lp.position);
    ap.node = lp.node;
    ap.line = line_id;
    ap.point = i;
    const int id = addPoint(ap);
    if (static_cast<int>(on_side_of.size()) < static_cast<int>(pts.size()))
      on_side_of.resize(pts.size(), -1);
    if (lp.edge >= 0) {
      const int h = halfedgeOn(topo, t, lp.edge);
      if (h < 0) return -1;
      const int k = h % 3;
      on_side_of[id] = k;
      const Vec3 a = mesh.positions[corner[k]], b = mesh.positions[corner[(k + 1) % 3]];
      const double tau = (lp.position - a).dot(b - a) / std::max((b - a).squaredNorm(), 1e-300);
      on_side[k].push_back({tau, id});
    }
    return id;
  };
  for (int ci = 0; ci < static_cast<int>(chords.size()); ++ci) {
    const Chord& ch = chords[ci];
    const int line_id = cells.arcs[ch.arc].line;
    int ends[2];
    for (int s = 0; s < 2; ++s) {
      ends[s] = addLinePoint(line_id, s == 0 ? ch.p : ch.q);
      if (ends[s] < 0) {
        arr.ok = false;
        return;
      }
    }
    if (ends[0] != ends[1]) segments.push_back({ends[0], ends[1], ci, -1, -1});
  }
  for (int k = 0; k < 3; ++k) {
    auto& side = on_side[k];
    std::sort(side.begin(), side.end());
    side.erase(std::unique(side.begin(), side.end(),
                           [](const auto& x, const auto& y) { return x.second == y.second; }),
               side.end());
    // Gaps counted from the edge's own first vertex, so both triangles agree.
    const int e = topo.edge(3 * t + k);
    const bool canonical = topo.edgeHalfedge(e) == 3 * t + k;
    const int gaps = static_cast<int>(side.size()) + 1;
    int prev = k, gap = 0;
    for (const auto& entry : side) {
      segments.push_back({prev, entry.second, -1, k, canonical ? gap : gaps - 1 - gap});
      prev = entry.second;
      ++gap;
    }
    segments.push_back({prev, (k + 1) % 3, -1, k, canonical ? gap : gaps - 1 - gap});
  }
  // Half-edges 2s (a → b) and 2s + 1, counter-clockwise around each point;
  // faces traced with the face on the left (as the extraction traces cells).
  const int np = static_cast<int>(pts.size());
  std::vector<std::vector<int>>& out = scratch.out;
  if (static_cast<int>(out.size()) < np) out.resize(np);
  for (int v = 0; v < np; ++v) out[v].clear();
  for (int s = 0; s < static_cast<int>(segments.size()); ++s) {
    out[segments[s].a].push_back(2 * s);
    out[segments[s].b].push_back(2 * s + 1);
  }
  auto tail = [&](int h) { return h % 2 == 0 ? segments[h / 2].a : segments[h / 2].b; };
  auto head = [&](int h) { return h % 2 == 0 ? segments[h / 2].b : segments[h / 2].a; };
  // The order around each point is combinatorial (exact even where points
  // nearly coincide): at a point on a side, along the side, into the
  // triangle, back along the side; at a node inside, the order of its lines
  // (LineNode::around); a corner has just its two sides.
  std::vector<int>& slot = scratch.slot;
  slot.assign(2 * segments.size(), -1);
  auto aroundRank = [&](int v, int h) -> int {
    const Segment& sg = segments[h / 2];
    if (sg.chord < 0) return h % 2 == 0 ? 0 : 2;
    if (pts[v].w_vertex >= 0) return -1;  // chords from a corner: by angle
    const ArrangementPoint& ap = pts[v];
    if (pts[v].node < 0 || on_side_of[v] >= 0) return 1;
    // Leaving the node along the chord's line: +1 from its first point, −1 from its second.
    const Chord& ch = chords[sg.chord];
    const int line_id = cells.arcs[ch.arc].line;
    const bool leaves_forward = h % 2 == 0;
    const int at = leaves_forward ? ch.p : ch.q;
    const int node_index = index_of.point_node[index_of.point_start[line_id] + at];
    const auto& around = g.nodes[ap.node].around;
    for (int r = 0; r < static_cast<int>(around.size()); ++r)
      if (around[r].line == line_id && around[r].index == node_index &&
          around[r].dir == (leaves_forward ? 1 : -1))
        return r;
    return -1;
  };
  for (int v = 0; v < np; ++v) {
    auto& list = out[v];
    std::vector<std::pair<int, int>>& ranked = scratch.ranked;
    ranked.clear();
    bool known = true;
    for (int h : list) {
      const int r = aroundRank(v, h);
      known = known && r >= 0;
      ranked.push_back({r, h});
    }
    if (!known) {  // not a node of the graph's order: by angle
      ranked.clear();
      for (int h : list) {
        const Vec2 d = pts[head(h)].xy - pts[v].xy;
        ranked.push_back({static_cast<int>(std::lround(1e6 * std::atan2(d.y(), d.x()))), h});
      }
    }
    std::sort(ranked.begin(), ranked.end());
    for (int k = 0; k < static_cast<int>(ranked.size()); ++k) {
      list[k] = ranked[k].second;
      slot[list[k]] = k;
    }
  }
  std::vector<char>& used = scratch.used;
  used.assign(2 * segments.size(), 0);
  for (int start = 0; start < static_cast<int>(used.size()); ++start) {
    if (used[start]) continue;
    Piece piece;
    int cycle = -2;
    bool outside = false;  // runs the triangle's sides backwards: the outer face
    int h = start;
    for (int guard = 0; !used[h] && guard < 100000; ++guard) {
      used[h] = 1;
      piece.ring.push_back(tail(h));
      const Segment& sg = segments[h / 2];
      if (sg.chord < 0 && h % 2 == 1) outside = true;
      if (sg.chord >= 0) {
        // On the left of the chord's line when this half-edge runs along it.
        const Chord& ch = chords[sg.chord];
        const int c = cells.half_arc_cycle[2 * ch.arc + (h % 2 == 0 ? 0 : 1)];
        if (cycle == -2)
          cycle = c;
        else if (cycle != c)
          arr.ok = false;
      } else if (h % 2 == 0) {  // a side piece run along the triangle's own orientation
        const int e = topo.edge(3 * t + sg.side);
        piece.sides.push_back({e, sg.gap});
        const int c = borderCycle(g, cells, index_of, e, sg.gap);
        if (c >= 0) piece.border_cycles.push_back(c);
      }
      const int v = head(h);
      const int deg = static_cast<int>(out[v].size());
      h = out[v][(slot[h ^ 1] - 1 + deg) % deg];
    }
    if (outside) continue;
    piece.cycle = cycle == -2 ? -1 : cycle;
    if (cycle != -2 && cycle < 0) arr.ok = false;
    arr.pieces.push_back(std::move(piece));
  }
  if (!arr.ok) wholeTriangle(g, topo, cells, index_of, t, chords, segments, arr);
}

}  // namespace

// ---- finding the bad cells --------------------------------------------------------

namespace {

// The pieces of triangles cut by the lines: per piece its cycle (-1: none; -2: its triangle's
// cut was inconsistent), its ring's point keys and its border cycles (flat, from
// *_start[piece]); per side gap: ((edge, gap), piece).
struct CutPieces {
  std::vector<int> piece_cycle, ring_start{0}, border_start{0}, border_cycles;
  std::vector<long long> ring_keys;
  std::vector<std::pair<long long, int>> gap_pieces;
  int size() const { return static_cast<int>(piece_cycle.size()); }
  void add(const Arrangement& arr, const Piece& piece) {
    const int id = size();
    piece_cycle.push_back(arr.ok ? piece.cycle : -2);
    if (!arr.ok && piece.cycle >= 0) border_cycles.push_back(piece.cycle);
    for (int p : piece.ring) ring_keys.push_back(arr.points[p].key);
    ring_start.push_back(static_cast<int>(ring_keys.size()));
    border_cycles.insert(border_cycles.end(), piece.border_cycles.begin(),
                         piece.border_cycles.end());
    border_start.push_back(static_cast<int>(border_cycles.size()));
    for (const auto& [edge, gap] : piece.sides)
      gap_pieces.push_back({(static_cast<long long>(edge) << 24) | gap, id});
  }
  // Appends other's pieces, numbered after these.
  void append(const CutPieces& other) {
    const int pieces0 = size();
    const int rings0 = static_cast<int>(ring_keys.size());
    const int borders0 = static_cast<int>(border_cycles.size());
    piece_cycle.insert(piece_cycle.end(), other.piece_cycle.begin(), other.piece_cycle.end());
    ring_keys.insert(ring_keys.end(), other.ring_keys.begin(), other.ring_keys.end());
    border_cycles.insert(border_cycles.end(), other.border_cycles.begin(),
                         other.border_cycles.end());
    for (size_t i = 1; i < other.ring_start.size(); ++i)
      ring_start.push_back(rings0 + other.ring_start[i]);
    for (size_t i = 1; i < other.border_start.size(); ++i)
      border_start.push_back(borders0 + other.border_start[i]);
    for (const auto& [key, id] : other.gap_pieces) gap_pieces.push_back({key, pieces0 + id});
  }
};

// Every triangle of the failed parts cut into pieces, in two halves at once (each cut reads
// only the graph): the pieces are numbered as a serial loop numbers them.
CutPieces cutFailedParts(const LineGraph& g, const TriangleMesh& mesh, const Topology& topo,
                         const CellComplex& cells, const std::vector<char>& failed,
                         const CellDefects& d) {
  std::array<CutPieces, 2> halves;
  const int mid = inTwoHalves(topo.numFaces(), [&](int begin, int end, int half) {
    CutScratch scratch;
    Arrangement arr;
    std::vector<Chord> chords;
    for (int t = begin; t < end; ++t) {
      if (!failed[topo.faceComponent()[t]]) continue;
      chords = chordsIn(g, cells, d, t);
      cutTriangleInto(g, mesh, topo, cells, d, t, chords, scratch, arr);
      for (const Piece& piece : arr.pieces) halves[half].add(arr, piece);
    }
  });
  if (mid < topo.numFaces()) halves[0].append(halves[1]);
  return std::move(halves[0]);
}

// Pieces on the two sides of one gap of an edge lie in one region: the gaps
// bucketed by edge (counting sort), each edge's few sorted by gap.
UnionFind piecesAcrossGaps(const CutPieces& cut, int num_edges) {
  UnionFind regions(cut.size());
  std::vector<int> edge_start(num_edges + 1, 0);
  for (const auto& entry : cut.gap_pieces) ++edge_start[(entry.first >> 24) + 1];
  for (int e = 0; e < num_edges; ++e) edge_start[e + 1] += edge_start[e];
  std::vector<std::pair<long long, int>> by_edge(cut.gap_pieces.size());
  std::vector<int> fill(edge_start.begin(), edge_start.end() - 1);
  for (const auto& entry : cut.gap_pieces) by_edge[fill[entry.first >> 24]++] = entry;
  for (int e = 0; e < num_edges; ++e) {
    const auto first = by_edge.begin() + edge_start[e], last = by_edge.begin() + edge_start[e + 1];
    std::sort(first, last);
    for (auto it = first; it != last && it + 1 != last; ++it)
      if (it->first == (it + 1)->first) regions.unite(it->second, (it + 1)->second);
  }
  return regions;
}

// Every triangle of the failed parts cut into pieces; pieces that share a gap of a mesh edge
// lie in one cell region. A region is bad when it holds more than one cycle, an inconsistent
// cut, or is not a disk (V − E + F ≠ 1); its cycles are marked. Flat arrays sorted by region
// rather than hash sets per region: this runs over every triangle of a failed part, up to
// 150k of them on each try of the uniform spacing search.
void markBadRegions(const LineGraph& g, const TriangleMesh& mesh, const Topology& topo,
                    const CellComplex& cells, const std::vector<char>& failed, CellDefects* d) {
  const CutPieces cut = cutFailedParts(g, mesh, topo, cells, failed, *d);
  const std::vector<int>& piece_cycle = cut.piece_cycle;
  const std::vector<int>& ring_start = cut.ring_start;
  const std::vector<int>& border_start = cut.border_start;
  const std::vector<int>& border_cycles = cut.border_cycles;
  const std::vector<long long>& ring_keys = cut.ring_keys;
  const int pieces = cut.size();
  UnionFind regions = piecesAcrossGaps(cut, topo.numEdges());
  // Pieces ordered by region (counting sort).
  std::vector<int> region_of(pieces), by_region(pieces), region_start(pieces + 1, 0);
  for (int id = 0; id < pieces; ++id) ++region_start[(region_of[id] = regions.find(id)) + 1];
  for (int r = 0; r < pieces; ++r) region_start[r + 1] += region_start[r];
  {
    std::vector<int> fill(region_start.begin(), region_start.end() - 1);
    for (int id = 0; id < pieces; ++id) by_region[fill[region_of[id]]++] = id;
  }
  // Per region, in two halves of the regions: whether it is a disk with at most one cycle.
  std::array<std::vector<int>, 2> bad_cycles;
  inTwoHalves(pieces, [&](int begin, int end, int half) {
    std::vector<int> region_cycles;
    std::vector<long long> vertices;
    std::vector<std::pair<long long, long long>> edges;
    for (int r = begin; r < end; ++r) {
      if (region_start[r] == region_start[r + 1]) continue;
      region_cycles.clear();
      vertices.clear();
      edges.clear();
      for (int k = region_start[r]; k < region_start[r + 1]; ++k) {
        const int id = by_region[k];
        if (piece_cycle[id] >= 0) region_cycles.push_back(piece_cycle[id]);
        if (piece_cycle[id] == -2) region_cycles.push_back(-1);  // an inconsistent cut: bad
        region_cycles.insert(region_cycles.end(), border_cycles.begin() + border_start[id],
                             border_cycles.begin() + border_start[id + 1]);
        const int first = ring_start[id], n = ring_start[id + 1] - first;
        for (int i = 0; i < n; ++i) {
          const long long x = ring_keys[first + i], y = ring_keys[first + (i + 1) % n];
          vertices.push_back(x);
          edges.push_back({std::min(x, y), std::max(x, y)});
        }
      }
      std::sort(region_cycles.begin(), region_cycles.end());
      region_cycles.erase(std::unique(region_cycles.begin(), region_cycles.end()),
                          region_cycles.end());
      std::sort(vertices.begin(), vertices.end());
      std::sort(edges.begin(), edges.end());
      const long distinct_vertices =
          std::unique(vertices.begin(), vertices.end()) - vertices.begin();
      const long distinct_edges = std::unique(edges.begin(), edges.end()) - edges.begin();
      const long euler =
          distinct_vertices - distinct_edges + (region_start[r + 1] - region_start[r]);
      const bool bad = region_cycles.size() > 1 || euler != 1 ||
                       (!region_cycles.empty() && region_cycles[0] < 0);
      if (!bad) continue;
      for (int c : region_cycles)
        if (c >= 0) bad_cycles[half].push_back(c);
    }
  });
  for (const std::vector<int>& cycles : bad_cycles)
    for (int c : cycles) d->bad[c] = 1;
}

}  // namespace

int CellDefects::denseCycle(const LineGraph& graph, const CellArc& arc, bool forward) const {
  const DenseLine& line = graph.lines[arc.line];
  const int n = static_cast<int>(line.nodes.size());
  int i = forward ? arc.from_index : arc.to_index - 1;
  if (line.closed) i = ((i % n) + n) % n;
  if (i < 0 || i >= n) return -1;
  const int a = arc_at[line_start[arc.line] + i];
  return a >= 0 ? half_arc_cycle[2 * a + (forward ? 0 : 1)] : -1;
}

namespace {

// Per vertex of `mesh`: the dense cycle whose face is nearest to it within
// its part (-1: none), the cell whose face stands for the surface there.
std::vector<int> nearestDenseCycles(const LineGraph& g, const TriangleMesh& mesh,
                                    const Topology& topo, const Extraction& dense) {
  std::vector<int> nearest(mesh.numVertices(), -1);
  if (dense.mesh.numFaces() == 0) return nearest;
  const std::vector<int> face_cycle = faceCycles(dense.cells, dense.mesh.numFaces());
  const std::vector<int> face_part = faceParts(g, topo, dense);
  const std::vector<int> triangle_face = fanTriangleFaces(dense.mesh);
  const AabbTree tree(fanTriangulate(dense.mesh));
  std::vector<int> vertex_part(mesh.numVertices(), -1);
  for (int t = 0; t < mesh.numFaces(); ++t)
    for (int v : mesh.triangles[t]) vertex_part[v] = topo.faceComponent()[t];
  int hint = -1;
  for (int v = 0; v < mesh.numVertices(); ++v) {
    if (vertex_part[v] < 0) continue;
    const ClosestPoint cp = tree.closestPoint(mesh.positions[v], hint);
    if (cp.face < 0) continue;
    hint = cp.face;
    const int f = triangle_face[cp.face];
    if (face_part[f] == vertex_part[v]) nearest[v] = face_cycle[f];
  }
  return nearest;
}

}  // namespace

CellDefects findCellDefects(const LineGraph& g, const TriangleMesh& mesh, const Topology& topo,
                            const Extraction& dense) {
  const CellComplex& cells = dense.cells;
  if (cells.cycle_face.empty() && dense.mesh.numFaces() > 0)
    throw InvalidInputError("cell defects: the extraction holds no cells (record_cells)");
  CellDefects d;
  indexSegments(g, mesh, topo, &d);
  d.bad.assign(cells.numCycles(), 0);
  d.half_arc_cycle = cells.half_arc_cycle;
  const int nl = static_cast<int>(g.lines.size());
  d.line_start.assign(nl + 1, 0);
  for (int l = 0; l < nl; ++l)
    d.line_start[l + 1] = d.line_start[l] + static_cast<int>(g.lines[l].nodes.size());
  d.arc_at.assign(d.line_start[nl], -1);
  for (int a = 0; a < static_cast<int>(cells.arcs.size()); ++a)
    d.arc_at[d.line_start[cells.arcs[a].line] + cells.arcs[a].from_index] = a;
  d.vertex_cycle = nearestDenseCycles(g, mesh, topo, dense);

  // The parts whose dense faces lack the part's topology.
  const std::vector<PartTopology> want = partTopologies(mesh, topo);
  const int nc = static_cast<int>(want.size());
  const std::vector<int> part = faceParts(g, topo, dense);
  std::vector<std::vector<int>> part_faces(nc);
  for (int f = 0; f < dense.mesh.numFaces(); ++f)
    if (part[f] >= 0) part_faces[part[f]].push_back(f);
  std::vector<char> failed(nc, 0);
  bool any = false;
  for (int c = 0; c < nc; ++c) any |= (failed[c] = !partValid(dense.mesh, part_faces[c], want[c]));
  if (!any) return d;
  const std::vector<int> face_cycle = faceCycles(cells, dense.mesh.numFaces());
  for (int c = 0; c < nc; ++c)
    if (failed[c])
      for (int f : badlyJoinedFaces(dense.mesh, part_faces[c]))
        if (face_cycle[f] >= 0) d.bad[face_cycle[f]] = 1;

  markBadRegions(g, mesh, topo, cells, failed, &d);
  d.count = static_cast<int>(std::count(d.bad.begin(), d.bad.end(), 1));
  return d;
}

// ---- repairing an extraction ------------------------------------------------------

namespace {

// A repair: triangles over output vertices (existing ones and new ones from
// `base` on), and the points it leaves on the borders with kept faces.
struct Patch {
  bool ok = false;
  std::vector<Vec3> positions;          // new vertices, numbered from the build's base
  std::vector<std::vector<int>> faces;  // output vertex ids: quads where two triangles pair up
  // Per border edge {u, v} (u < v) of a kept face: the new vertices from u to v.
  std::map<std::pair<int, int>, std::vector<int>> insertions;
  std::vector<char> cycles;  // per cycle: replaced by the patch
  long long pieces = 0;      // triangles cut from the working mesh for it (its cost)
};

// A hole whose boundary is shorter than this many output edges (a square
// hole of side one edge) is smaller than a cell: its corners may be
// coarsened to the three a loop needs.
constexpr double kCellPerimeter = 4.0;

class PatchBuilder {
 public:
  PatchBuilder(const LineGraph& g, const TriangleMesh& mesh, const Topology& topo,
               const CellDefects& index, const Extraction& ex, double target_edge,
               double max_deviation)
      : g_(g),
        mesh_(mesh),
        topo_(topo),
        index_(index),
        ex_(ex),
        cells_(ex.cells),
        target_edge_(target_edge),
        max_deviation_(max_deviation),
        existing_positions_(ex.mesh.positions) {}
  PatchBuilder(const PatchBuilder&) = delete;
  // The cells of the cycles in `set`, cut from the triangles under them
  // (with the cycles that bound the same regions: patch.cycles).
  Patch build(std::vector<char> set, int base) {
    Patch patch;
    points_.clear();
    point_index_.clear();
    tris_.clear();
    const bool collected = collectPieces(&set);
    patch.pieces = static_cast<long long>(tris_.size());
    if (!collected) return patch;
    patch.cycles = set;
    std::vector<Vec3> positions;
    for (const Point& p : points_) positions.push_back(p.position);
    CollapsibleMesh patch_mesh(std::move(positions), tris_);
    // Points on the borders with kept faces: into the corners where the
    // link condition allows, the rest stay and go into the kept polygon.
    std::vector<std::pair<std::vector<int>, std::pair<int, int>>> leftovers;
    for (const std::vector<int>& chain : borderChains(set)) {
      const int k = static_cast<int>(chain.size());
      int lo = 1, hi = k - 2;
      // The line's points go into the corners the kept polygon uses even where
      // that folds a sliver at a curved border (the polygon's straight edge
      // cuts the curve); only the topology decides. A point that cannot go
      // stays as a vertex of the kept polygon next to it.
      while (lo <= hi && patch_mesh.collapse(chain[lo], chain[0], true, -1.0)) ++lo;
      while (hi >= lo && patch_mesh.collapse(chain[hi], chain[k - 1], true, -1.0)) --hi;
      leftovers.push_back(
          {std::vector<int>(chain.begin() + lo, chain.begin() + hi + 1), {chain[0], chain[k - 1]}});
    }
    // Coarsened to the output's edge length; border points, the boundary's
    // sharp corners and the vertices that faces outside the set use stay.
    // A crossing only the set's own faces use may go: a patch over a whole
    // part (a wheel rim with a dozen holes) kept every crossing of the lines
    // inside it, 90 vertices where its coarsened triangles need 50. Then
    // the corners of holes smaller than a cell go too, down to the three a
    // loop keeps (its other points went first, so the three are corners): a
    // square hole that small is a triangle, as a round one already is.
    const std::vector<char> used_outside = usedOutside(set);
    std::vector<char> pinned(points_.size(), 0), small_hole_corner(points_.size(), 0);
    for (int p = 0; p < static_cast<int>(points_.size()); ++p) {
      const int node = existingNode(points_[p]);
      if (node < 0) continue;
      const bool corner = g_.nodes[node].kind == NodeKind::Corner;
      const bool shared = used_outside[cells_.node_vertex[node]];
      pinned[p] = shared || corner;
      small_hole_corner[p] = corner && !shared &&
                             loopPerimeter(g_.nodes[node].lines[0]) < kCellPerimeter * target_edge_;
    }
    for (const auto& entry : leftovers)
      for (int p : entry.first) pinned[p] = 1;
    patch_mesh.coarsen(target_edge_, pinned, max_deviation_);
    if (std::find(small_hole_corner.begin(), small_hole_corner.end(), 1) !=
        small_hole_corner.end()) {
      for (int p = 0; p < static_cast<int>(points_.size()); ++p)
        if (small_hole_corner[p]) pinned[p] = 0;
      patch_mesh.coarsen(target_edge_, pinned, max_deviation_);
    }
    // Output ids: existing vertices, or new ones.
    std::vector<int> id(points_.size(), -1);
    auto outputOf = [&](int p) {
      if (id[p] >= 0) return id[p];
      const int existing = existingVertex(points_[p]);
      if (existing >= 0) return id[p] = existing;
      id[p] = base + static_cast<int>(patch.positions.size());
      patch.positions.push_back(points_[p].position);
      return id[p];
    };
    std::vector<std::array<int, 3>> triangles;
    for (const auto& t : patch_mesh.triangles()) {
      const std::array<int, 3> o{outputOf(t[0]), outputOf(t[1]), outputOf(t[2])};
      if (o[0] != o[1] && o[1] != o[2] && o[2] != o[0]) triangles.push_back(o);
    }
    std::vector<Vec3> positions_by_id(base + patch.positions.size());
    for (const auto& t : triangles)
      for (int v : t)
        positions_by_id[v] = v >= base ? patch.positions[v - base] : existing_positions_[v];
    patch.faces = pairTrianglesIntoQuads(positions_by_id, triangles);
    for (auto& [rest, ends] : leftovers) {
      if (rest.empty()) continue;
      int u = outputOf(ends.first), v = outputOf(ends.second);
      std::vector<int> ids;
      for (int p : rest) ids.push_back(outputOf(patch_mesh.resolve(p)));
      if (u > v) {
        std::swap(u, v);
        std::reverse(ids.begin(), ids.end());
      }
      auto& slot = patch.insertions[{u, v}];
      if (!slot.empty()) return patch;  // two borders on one edge: no consistent insertion
      slot = std::move(ids);
    }
    patch.ok = true;
    return patch;
  }

 private:
  struct Point {
    long long key = 0;
    Vec3 position = Vec3::Zero();
    int w_vertex = -1, node = -1;
  };

  // The working vertex a boundary line's point sits on, or -1.
  int boundaryVertex(const LinePoint& p) const {
    if (p.face < 0 || p.edge >= 0) return -1;
    for (int k = 0; k < 3; ++k) {
      const int v = mesh_.triangles[p.face][k];
      if (mesh_.positions[v] == p.position) return v;
    }
    return -1;
  }

  // The length of a boundary line (a loop of the mesh's boundary).
  double loopPerimeter(int line) {
    auto found = perimeter_.find(line);
    if (found != perimeter_.end()) return found->second;
    const std::vector<LinePoint>& points = g_.lines[line].points;
    double length = 0;
    for (size_t i = 0; i < points.size(); ++i)
      length += (points[(i + 1) % points.size()].position - points[i].position).norm();
    return perimeter_[line] = length;
  }

  // Per vertex of the extraction: whether a face outside the cycles of `set` uses it.
  std::vector<char> usedOutside(const std::vector<char>& set) const {
    std::vector<char> in_set(ex_.mesh.numFaces(), 0), used(ex_.mesh.numVertices(), 0);
    for (int c = 0; c < cells_.numCycles(); ++c)
      if (set[c] && cells_.cycle_face[c] >= 0) in_set[cells_.cycle_face[c]] = 1;
    for (int f = 0; f < ex_.mesh.numFaces(); ++f)
      if (!in_set[f])
        for (int i = 0; i < ex_.mesh.faceSize(f); ++i) used[ex_.mesh.face(f)[i]] = 1;
    return used;
  }

  // The node of the extraction's vertex at a point, or -1.
  int existingNode(const Point& p) const {
    if (p.node >= 0 && cells_.node_vertex[p.node] >= 0) return p.node;
    if (p.w_vertex >= 0) {
      const auto& corners = index_.vertex_corners;
      auto corner =
          std::lower_bound(corners.begin(), corners.end(), std::pair<int, int>{p.w_vertex, -1});
      if (corner != corners.end() && corner->first == p.w_vertex &&
          cells_.node_vertex[corner->second] >= 0)
        return corner->second;
    }
    return -1;
  }
  // The key the cut triangles give a node on a mesh vertex (a crease line
  // joined at a crease corner, a boundary corner): that of the triangles'
  // corner there, where the line's point becomes the corner (cutTriangleInto).
  long long cornerKey(int node) const {
    for (const auto& [vertex, corner_node] : index_.vertex_corners)
      if (corner_node == node) return vertexKey(vertex);
    return -1;
  }
  // The extraction's vertex at a point, or -1.
  int existingVertex(const Point& p) const {
    const int node = existingNode(p);
    return node >= 0 ? cells_.node_vertex[node] : -1;
  }

  int localPoint(long long key, const Vec3& position, int w_vertex, int node) {
    auto it = point_index_.find(key);
    if (it != point_index_.end()) return it->second;
    const int id = static_cast<int>(points_.size());
    point_index_[key] = id;
    points_.push_back({key, position, w_vertex, node});
    return id;
  }

  // The pieces of the set's cells: a flood fill over the pieces of the cut
  // triangles, from the pieces along the set's cycles across uncut sides.
  // A cycle whose pieces the flood reaches bounds the same region (the inner
  // cycle of a cell around a hole): it joins the set.
  bool collectPieces(std::vector<char>* set) {
    // Each triangle's arrangement, cut once: a deque keeps the references
    // handed out while others are added, a per-face index finds them, and a
    // piece is found by its side in its few pieces (the hash maps of before,
    // rebuilt for every patch, cost a tenth of the repairs on the truck).
    std::deque<Arrangement> cut;
    arrangement_of_.resize(mesh_.numFaces(), -1);
    std::vector<int> arranged;  // the faces to reset in arrangement_of_ at the end
    bool ok = true;
    auto arrangement = [&](int t) -> const Arrangement& {
      if (arrangement_of_[t] >= 0) return cut[arrangement_of_[t]];
      arrangement_of_[t] = static_cast<int>(cut.size());
      arranged.push_back(t);
      Arrangement& arr = cut.emplace_back();
      cutTriangleInto(g_, mesh_, topo_, cells_, index_, t, chordsIn(g_, cells_, index_, t),
                      scratch_, arr);
      ok = ok && (arr.ok || arr.whole);
      return arr;
    };
    // The piece of an arrangement with side (edge, gap) (the last that has it), or -1.
    auto pieceWithSide = [](const Arrangement& arr, int edge, int gap) {
      for (int p = static_cast<int>(arr.pieces.size()) - 1; p >= 0; --p)
        for (const auto& side : arr.pieces[p].sides)
          if (side.first == edge && side.second == gap) return p;
      return -1;
    };
    std::deque<std::pair<int, int>> queue;  // (triangle, piece)
    std::unordered_set<long long> seen;
    auto push = [&](int t, int p) {
      if (seen.insert((static_cast<long long>(t) << 8) | p).second) queue.push_back({t, p});
    };
    // Seeds: the pieces on the left of a cycle's lines, and next to its
    // boundary vertices; every cycle that joins seeds its pieces too, and
    // brings the collapsed cycles (1- and 2-gons) next to it.
    std::vector<int> seeds;
    auto join = [&](int c) {
      if ((*set)[c] && std::find(seeds.begin(), seeds.end(), c) != seeds.end()) return;
      (*set)[c] = 1;
      seeds.push_back(c);
    };
    for (int c = 0; c < cells_.numCycles(); ++c)
      if ((*set)[c]) seeds.push_back(c);
    auto seed = [&](int c) {
      for (int i = cells_.cycle_start[c]; i < cells_.cycle_start[c + 1]; ++i) {
        const int h = cells_.cycle_arcs[i];
        const int twin = cells_.half_arc_cycle[h ^ 1];
        if (twin >= 0 && !(*set)[twin] && cells_.cycle_face[twin] == -2) join(twin);
        const CellArc& arc = cells_.arcs[h / 2];
        const DenseLine& line = g_.lines[arc.line];
        forEachSegment(g_, arc, [&](int p, int) {
          const int t = line.points[p].face;
          if (t < 0) return;
          const Arrangement& arr = arrangement(t);
          for (int k = 0; k < static_cast<int>(arr.pieces.size()); ++k) {
            const Piece& piece = arr.pieces[k];
            bool mine = piece.cycle >= 0 && (*set)[piece.cycle];
            for (int b : piece.border_cycles) mine = mine || (*set)[b];
            if (mine) push(t, k);
          }
        });
      }
    };
    for (size_t next_seed = 0; ok && (next_seed < seeds.size() || !queue.empty());) {
      if (queue.empty()) {
        seed(seeds[next_seed++]);
        continue;
      }
      const auto [t, k] = queue.front();
      queue.pop_front();
      const Arrangement& arr = arrangement(t);
      const Piece& piece = arr.pieces[k];
      if (piece.cycle >= 0 && !(*set)[piece.cycle]) join(piece.cycle);
      for (int c : piece.border_cycles)
        if (!(*set)[c]) join(c);
      for (const auto& [edge, gap] : piece.sides) {
        const int h = topo_.edgeHalfedge(edge);
        const int tw = topo_.twin(h);
        if (tw < 0) continue;
        const int other = Topology::face(h) == t ? Topology::face(tw) : Topology::face(h);
        const int other_piece = pieceWithSide(arrangement(other), edge, gap);
        if (other_piece < 0) {
          ok = false;
          break;
        }
        push(other, other_piece);
      }
      std::vector<int> ring;
      std::vector<Vec2> xy;
      for (int p : piece.ring) {
        const ArrangementPoint& ap = arr.points[p];
        const Vec3 position = ap.w_vertex >= 0 ? mesh_.positions[ap.w_vertex]
                                               : g_.lines[ap.line].points[ap.point].position;
        ring.push_back(localPoint(ap.key, position, ap.w_vertex, ap.node));
        xy.push_back(ap.xy);
      }
      for (const auto& tr : earClipping(xy))
        tris_.push_back({ring[tr[0]], ring[tr[1]], ring[tr[2]]});
    }
    for (int t : arranged) arrangement_of_[t] = -1;
    return ok;
  }

  // Per border of the set with a kept face (a piece of a cycle between two
  // of the extraction's vertices): its points in order, corners included.
  std::vector<std::vector<int>> borderChains(const std::vector<char>& set) const {
    std::vector<std::vector<int>> chains;
    for (int c = 0; c < cells_.numCycles(); ++c) {
      if (!set[c]) continue;
      // The cycle's points in order, with whether the step into each borders a kept face.
      std::vector<int> seq;
      std::vector<char> border;
      for (int i = cells_.cycle_start[c]; i < cells_.cycle_start[c + 1]; ++i) {
        const int h = cells_.cycle_arcs[i];
        const CellArc& arc = cells_.arcs[h / 2];
        const DenseLine& line = g_.lines[arc.line];
        const int twin = cells_.half_arc_cycle[h ^ 1];
        const bool kept_side = line.family >= 0 && !(twin >= 0 && set[twin]);
        std::vector<int> pts;
        forEachSegment(g_, arc, [&](int p, int q) {
          if (pts.empty()) pts.push_back(p);
          pts.push_back(q);
        });
        if (h % 2 == 1) std::reverse(pts.begin(), pts.end());
        // The node an arc starts at ends the arc before it (the last arc's, the first's).
        for (size_t k = 1; k < pts.size(); ++k) {
          const LinePoint& lp = line.points[pts[k]];
          const long long key = lp.node >= 0 ? nodeKey(lp.node) : linePointKey(arc.line, pts[k]);
          auto it = point_index_.find(key);
          if (it == point_index_.end() && lp.node >= 0) it = point_index_.find(cornerKey(lp.node));
          seq.push_back(it != point_index_.end() ? it->second : -1);
          border.push_back(kept_side);
        }
      }
      const int n = static_cast<int>(seq.size());
      auto isCorner = [&](int i) { return seq[i] >= 0 && existingVertex(points_[seq[i]]) >= 0; };
      int start = -1;
      for (int i = 0; i < n && start < 0; ++i)
        if (isCorner(i)) start = i;
      if (start < 0) continue;
      std::vector<int> chain{seq[start]};
      bool all_border = true;
      for (int s = 1; s <= n; ++s) {
        const int i = (start + s) % n;
        all_border = all_border && border[i] && seq[i] >= 0;
        chain.push_back(seq[i]);
        if (isCorner(i)) {
          if (all_border && chain.size() > 2) chains.push_back(chain);
          chain.assign(1, seq[i]);
          all_border = true;
        }
      }
    }
    return chains;
  }

  const LineGraph& g_;
  const TriangleMesh& mesh_;
  const Topology& topo_;
  const CellDefects& index_;
  const Extraction& ex_;
  const CellComplex& cells_;
  double target_edge_ = 0;
  double max_deviation_ = 0;                     // CellRepairOptions::max_deviation
  const std::vector<Vec3>& existing_positions_;  // of the extraction's vertices
  std::unordered_map<int, double> perimeter_;    // per boundary line, once measured
  std::vector<Point> points_;
  std::unordered_map<long long, int> point_index_;
  std::vector<std::array<int, 3>> tris_;  // the pieces' triangles over points_
  CutScratch scratch_;                    // cutting buffers, reused for every triangle
  std::vector<int> arrangement_of_;       // collectPieces: per face, its arrangement or -1
};

// Adds the faces of the part that share a vertex with the set.
void growByRing(const PolygonMesh& m, const std::vector<int>& faces, std::vector<char>* set) {
  std::unordered_set<int> touched;
  for (int f : faces)
    if ((*set)[f])
      for (int i = 0; i < m.faceSize(f); ++i) touched.insert(m.face(f)[i]);
  for (int f : faces)
    for (int i = 0; i < m.faceSize(f) && !(*set)[f]; ++i)
      if (touched.count(m.face(f)[i])) (*set)[f] = 1;
}

// A kept face with the points a patch left on its edges.
std::vector<int> withInsertions(const PolygonMesh& m, int f,
                                const std::map<std::pair<int, int>, std::vector<int>>& insertions) {
  std::vector<int> face;
  const int n = m.faceSize(f);
  for (int i = 0; i < n; ++i) {
    const int u = m.face(f)[i], v = m.face(f)[(i + 1) % n];
    face.push_back(u);
    auto it = insertions.find({std::min(u, v), std::max(u, v)});
    if (it == insertions.end()) continue;
    if (u < v)
      face.insert(face.end(), it->second.begin(), it->second.end());
    else
      face.insert(face.end(), it->second.rbegin(), it->second.rend());
  }
  return face;
}

}  // namespace

namespace {

// The dense cycles that lie in one cell of the extraction `cells`: the
// dense cells on the two sides of a dense arc that no live arc of the
// extraction covers (its line was removed, or its piece pruned) lie in one.
detail::UnionFind denseGroups(const LineGraph& g, const CellDefects& defects,
                              const CellComplex& cells) {
  const int ng = static_cast<int>(defects.bad.size());  // the dense cycles
  detail::UnionFind groups(ng);
  const int nl = static_cast<int>(g.lines.size());
  for (int l = 0; l < nl && l + 1 < static_cast<int>(defects.line_start.size()); ++l)
    for (int i = defects.line_start[l]; i < defects.line_start[l + 1]; ++i) {
      const int a = defects.arc_at[i];
      if (a < 0) continue;
      const int x = defects.half_arc_cycle[2 * a], y = defects.half_arc_cycle[2 * a + 1];
      if (x < 0 || y < 0 || x >= ng || y >= ng) continue;
      const int at =
          cells.line_start.empty() ? -1 : cells.line_start[l] + i - defects.line_start[l];
      const int cover =
          at >= 0 && at < static_cast<int>(cells.arc_cover.size()) ? cells.arc_cover[at] : -1;
      if (cover < 0 || !cells.arcs[cover].alive) groups.unite(x, y);
    }
  return groups;
}

// Per dense cycle: whether the cell of the extraction that holds it holds a
// bad dense cell. The elimination may join a bad cell with its neighbours
// (EliminationOptions::max_bad_area), and the joined cell's cycle need not
// run along the bad one.
std::vector<char> badDenseGroups(const CellDefects& defects, detail::UnionFind& groups) {
  const int nd = static_cast<int>(defects.bad.size());
  std::vector<char> group_bad(nd, 0), bad(nd, 0);
  for (int c = 0; c < nd; ++c)
    if (defects.bad[c]) group_bad[groups.find(c)] = 1;
  for (int c = 0; c < nd; ++c) bad[c] = group_bad[groups.find(c)];
  return bad;
}

// The faces of `out` (with their cycles in `cells`) that some vertex of
// `mesh` under them lies farther than max_height from: the surface rises
// there far above the face (a horn, an ear or a fin that no kept line
// reaches), and the face would cut it off.
std::vector<char> raisedFaces(const LineGraph& g, const TriangleMesh& mesh,
                              const CellDefects& defects, const CellComplex& cells,
                              detail::UnionFind& groups, const PolygonMesh& out,
                              const std::vector<int>& face_cycle, double max_height) {
  std::vector<char> raised(out.numFaces(), 0);
  if (!(max_height > 0) || defects.vertex_cycle.empty()) return raised;
  const int ng = static_cast<int>(groups.parent.size());
  std::vector<int> group_face(ng, -1);
  for (int f = 0; f < out.numFaces(); ++f) {
    const int cy = face_cycle[f];
    if (cy < 0) continue;
    for (int i = cells.cycle_start[cy]; i < cells.cycle_start[cy + 1]; ++i) {
      const int h = cells.cycle_arcs[i];
      const int dense = defects.denseCycle(g, cells.arcs[h / 2], h % 2 == 0);
      if (dense >= 0 && dense < ng) group_face[groups.find(dense)] = f;
    }
  }
  const double limit = max_height * max_height;
  // A vertex whose dense cell lies in no face (one the extraction leaves
  // out: the tip of a finger thinner than the lines) takes the nearest face.
  std::optional<AabbTree> tree;
  std::vector<int> triangle_face;
  auto nearestFarFace = [&](const Vec3& p) {
    if (!tree) {
      tree.emplace(fanTriangulate(out));
      triangle_face = fanTriangleFaces(out);
    }
    const ClosestPoint cp = tree->closestPoint(p);
    return cp.face >= 0 && cp.squared_distance > limit ? triangle_face[cp.face] : -1;
  };
  for (int v = 0; v < mesh.numVertices() && v < static_cast<int>(defects.vertex_cycle.size());
       ++v) {
    const int dense = defects.vertex_cycle[v];
    if (dense < 0 || dense >= ng) continue;
    const int f = group_face[groups.find(dense)];
    if (f < 0) {
      const int nearest = nearestFarFace(mesh.positions[v]);
      if (nearest >= 0) raised[nearest] = 1;
      continue;
    }
    if (raised[f]) continue;
    const Vec3& p = mesh.positions[v];
    const int* corner = out.face(f);
    double nearest = std::numeric_limits<double>::infinity();
    for (int i = 1; i + 1 < out.faceSize(f) && nearest > limit; ++i)
      nearest = std::min(
          nearest, (closestPointOnTriangle(p, out.positions[corner[0]], out.positions[corner[i]],
                                           out.positions[corner[i + 1]]) -
                    p)
                       .squaredNorm());
    if (nearest > limit) raised[f] = 1;
  }
  return raised;
}

}  // namespace

CellRepairReport repairCells(const LineGraph& g, const TriangleMesh& mesh, const Topology& topo,
                             const CellDefects& defects, Extraction* ex,
                             const CellRepairOptions& options) {
  CellRepairReport report;
  const CellComplex& cells = ex->cells;
  if (cells.cycle_face.empty() && ex->mesh.numFaces() > 0)
    throw InvalidInputError("cell repair: the extraction holds no cells (record_cells)");
  if (topo.numFaces() != mesh.numFaces())
    throw InvalidInputError("cell repair: topology does not belong to the mesh");
  const std::vector<PartTopology> want = partTopologies(mesh, topo);
  const int nc = static_cast<int>(want.size());
  PolygonMesh& out = ex->mesh;
  const std::vector<int> part = faceParts(g, topo, *ex);
  std::vector<std::vector<int>> part_faces(nc);
  for (int f = 0; f < out.numFaces(); ++f)
    if (part[f] >= 0) part_faces[part[f]].push_back(f);
  const std::vector<int> face_cycle = faceCycles(cells, out.numFaces());
  std::vector<char> bad(out.numFaces(), 0), part_failed(nc, 0);
  std::vector<int> failed;  // the parts to repair: invalid ones, and those with raised faces
  for (int c = 0; c < nc; ++c)
    if (!partValid(out, part_faces[c], want[c])) {
      failed.push_back(c);
      part_failed[c] = 1;
    }
  const bool any_raised = options.max_height > 0 && !defects.vertex_cycle.empty();
  detail::UnionFind groups =
      !failed.empty() || any_raised ? denseGroups(g, defects, cells) : detail::UnionFind(0);
  // The bad faces of the failed parts: joined badly, or running along a bad dense cell.
  if (!failed.empty()) {
    const std::vector<char> dense_bad = badDenseGroups(defects, groups);
    for (int c : failed) {
      for (int f : badlyJoinedFaces(out, part_faces[c])) bad[f] = 1;
      if (defects.count == 0) continue;
      for (int f : part_faces[c]) {
        const int cy = face_cycle[f];
        for (int i = cells.cycle_start[cy]; i < cells.cycle_start[cy + 1] && !bad[f]; ++i) {
          const int h = cells.cycle_arcs[i];
          const int dense = defects.denseCycle(g, cells.arcs[h / 2], h % 2 == 0);
          bad[f] = dense >= 0 && dense < static_cast<int>(dense_bad.size()) && dense_bad[dense];
        }
      }
    }
  }
  // The raised faces, in every part.
  const std::vector<char> raised =
      raisedFaces(g, mesh, defects, cells, groups, out, face_cycle, options.max_height);
  for (int c = 0; c < nc; ++c) {
    bool any = false;
    for (int f : part_faces[c])
      if (raised[f] && !bad[f]) {
        bad[f] = 1;
        any = true;
      }
    if (any && !part_failed[c]) failed.push_back(c);
  }
  if (failed.empty()) return report;

  PatchBuilder builder(g, mesh, topo, defects, *ex, options.target_edge, options.max_deviation);
  std::vector<char> replaced(out.numFaces(), 0);
  std::vector<Vec3> new_positions;  // numbered from out.numVertices()
  std::vector<std::vector<int>> patch_faces;
  std::map<std::pair<int, int>, std::vector<int>> insertions;
  for (int c : failed) {
    std::vector<char> set(out.numFaces(), 0);
    bool any = false;
    for (int f : part_faces[c]) any |= (set[f] = bad[f]) != 0;
    bool done = false;
    // A failed trial grows the set where it failed (the kept faces it joins
    // badly, or that touch its badly joined patch faces), a few times; only
    // where it cannot tell, by a ring around every patch. A ring of large
    // anisotropic faces is a large area: the genus-23 tray at 900 vertices
    // once repaired 290 faces (35 % of its area) for one non-manifold edge.
    constexpr int kTargetedGrowths = 4;
    int rings = 0, targeted = 0;
    bool grow_ring = false;
    while (any && !done && targeted <= kTargetedGrowths) {
      if (grow_ring) {
        if (rings == options.max_growth) break;
        growByRing(out, part_faces[c], &set);
        ++rings;
      }
      grow_ring = true;
      std::vector<char> cycles(cells.numCycles(), 0);
      std::vector<int> faces;
      for (int f : part_faces[c])
        if (set[f]) {
          faces.push_back(f);
          cycles[face_cycle[f]] = 1;
        }
      const int base = out.numVertices() + static_cast<int>(new_positions.size());
      Patch patch = builder.build(cycles, base);
      report.work += patch.pieces;
      if (patch.ok)
        for (int f : part_faces[c])
          if (!set[f] && patch.cycles[face_cycle[f]]) {
            set[f] = 1;
            faces.push_back(f);
          }
      if (!patch.ok) continue;
      PolygonMesh trial;
      trial.positions = out.positions;
      trial.positions.insert(trial.positions.end(), new_positions.begin(), new_positions.end());
      trial.positions.insert(trial.positions.end(), patch.positions.begin(), patch.positions.end());
      std::vector<int> trial_faces, kept_source;
      for (int f : part_faces[c]) {
        if (set[f]) continue;
        trial.addFace(withInsertions(out, f, patch.insertions));
        trial_faces.push_back(trial.numFaces() - 1);
        kept_source.push_back(f);
      }
      for (const auto& face : patch.faces) {
        trial.addFace(face);
        trial_faces.push_back(trial.numFaces() - 1);
      }
      if (!partValid(trial, trial_faces, want[c])) {
        // Kept faces the patch joins badly (a pair of faces closed on
        // themselves beside it, a fan that meets it at a vertex), and those
        // that touch its badly joined faces, are part of the defect.
        const int kept = static_cast<int>(kept_source.size());
        std::unordered_set<int> at_defect;  // vertices of badly joined patch faces
        bool named = false;
        for (int t : badlyJoinedFaces(trial, trial_faces)) {
          if (t < kept) {
            named = named || !set[kept_source[t]];
            set[kept_source[t]] = 1;
          } else {
            for (int i = 0; i < trial.faceSize(t); ++i) at_defect.insert(trial.face(t)[i]);
          }
        }
        for (int t = 0; t < kept && !at_defect.empty(); ++t)
          for (int i = 0; i < trial.faceSize(t); ++i)
            if (at_defect.count(trial.face(t)[i]) && !set[kept_source[t]]) {
              set[kept_source[t]] = 1;
              named = true;
            }
        if (named) {
          grow_ring = false;
          ++targeted;
        }
        continue;
      }
      done = true;
      for (int f : faces) replaced[f] = 1;
      new_positions.insert(new_positions.end(), patch.positions.begin(), patch.positions.end());
      patch_faces.insert(patch_faces.end(), patch.faces.begin(), patch.faces.end());
      insertions.insert(patch.insertions.begin(), patch.insertions.end());
      report.repaired_cells += static_cast<int>(faces.size());
    }
    if (!done && part_failed[c]) ++report.failed_components;
  }
  if (patch_faces.empty()) return report;

  // The kept faces (with the points left on their edges), then the patches;
  // vertices no face uses are dropped.
  std::vector<Vec3> positions = out.positions;
  positions.insert(positions.end(), new_positions.begin(), new_positions.end());
  std::vector<int> vertex_node = ex->vertex_node;
  vertex_node.resize(positions.size(), -1);
  PolygonMesh result;
  std::vector<int> remap(positions.size(), -1), result_node;
  std::vector<char> repaired;
  auto use = [&](int v) {
    if (remap[v] < 0) {
      remap[v] = result.numVertices();
      result.positions.push_back(positions[v]);
      result_node.push_back(vertex_node[v]);
    }
    return remap[v];
  };
  const bool had_flags = !ex->repaired.empty();
  for (int f = 0; f < out.numFaces(); ++f) {
    if (replaced[f]) continue;
    std::vector<int> face = withInsertions(out, f, insertions);
    for (int& v : face) v = use(v);
    result.addFace(face);
    repaired.push_back(had_flags ? ex->repaired[f] : 0);
  }
  for (const auto& patch_face : patch_faces) {
    std::vector<int> face;
    for (int v : patch_face) face.push_back(use(v));
    result.addFace(face);
    repaired.push_back(1);
    ++report.repaired_faces;
    report.repaired_area += faceArea(result.positions, face.data(), static_cast<int>(face.size()));
  }
  ex->mesh = std::move(result);
  ex->vertex_node = std::move(result_node);
  ex->repaired = std::move(repaired);
  return report;
}

}  // namespace aq
