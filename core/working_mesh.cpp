#include "working_mesh.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "aabb_tree.h"
#include "errors.h"

namespace aq {

namespace {

// Two adjacent faces count as one plane, where an edge between them may be
// flipped without changing the shape, when the fourth corner lies within
// this distance of the other face's plane (normalized units: the rounding
// of single-precision coordinates of a unit-diagonal model).
constexpr double kFlatTolerance = 1e-7;

// A triangle mesh that can split and flip edges in place: halfedge 3f + k
// runs from corner k to corner k + 1 of face f, twin[h] is the opposite
// halfedge (-1 on a boundary).
class MutableMesh {
 public:
  MutableMesh(const TriangleMesh& mesh, const Topology& topology)
      : pos(mesh.positions), tri(mesh.triangles) {
    twin.resize(3 * tri.size());
    for (int h = 0; h < static_cast<int>(twin.size()); ++h) twin[h] = topology.twin(h);
    input_edge.resize(twin.size());
    for (int h = 0; h < static_cast<int>(twin.size()); ++h) input_edge[h] = topology.edge(h);
    origin.resize(tri.size());
    for (int f = 0; f < static_cast<int>(tri.size()); ++f) origin[f] = f;
    relocate.assign(tri.size(), 0);
  }

  int numFaces() const { return static_cast<int>(tri.size()); }
  int from(int h) const { return tri[h / 3][h % 3]; }
  int to(int h) const { return tri[h / 3][(h % 3 + 1) % 3]; }
  static int next(int h) { return h - h % 3 + (h % 3 + 1) % 3; }
  static int prev(int h) { return h - h % 3 + (h % 3 + 2) % 3; }
  double length2(int h) const { return (pos[to(h)] - pos[from(h)]).squaredNorm(); }

  // Strict order of edges: by length, ties by the sorted endpoint ids (both
  // faces of an edge see the same key).
  // Lengths compare on a grid of 1e-9 of the bound (relative), so that
  // edges equal up to rounding (a regular grid's, or the same mesh scaled by
  // 1e30) tie and the vertex ids decide the same way.
  bool longer(int h, int g) const {
    const double lh = std::round(length2(h) * length_scale_),
                 lg = std::round(length2(g) * length_scale_);
    if (lh != lg) return lh > lg;
    const std::pair<int, int> kh = std::minmax(from(h), to(h)), kg = std::minmax(from(g), to(g));
    return kh > kg;
  }
  int longestHalfedge(int f) const {
    int best = 3 * f;
    for (int k = 1; k < 3; ++k)
      if (longer(3 * f + k, best)) best = 3 * f + k;
    return best;
  }

  void setInputEdges(int f, const std::array<int, 3>& edges) {
    for (int k = 0; k < 3; ++k) input_edge[3 * f + k] = edges[k];
  }

  void link(int h, int g) {
    twin[h] = g;
    if (g >= 0) twin[g] = h;
  }

  // Bisects the edge of halfedge h at its midpoint; returns the faces touched.
  std::vector<int> bisect(int h) {
    const int g = twin[h];
    const int mid = static_cast<int>(pos.size());
    pos.push_back(0.5 * (pos[from(h)] + pos[to(h)]));
    std::vector<int> faces;
    // Face (a, b, c) with h = a→b becomes (a, mid, c) in place and (mid, b, c) appended.
    auto half = [&](int he) {
      const int f = he / 3, k = he % 3;
      const int a = tri[f][k], b = tri[f][(k + 1) % 3], c = tri[f][(k + 2) % 3];
      const int outer_bc = twin[3 * f + (k + 1) % 3];
      const int split = input_edge[he], edge_bc = input_edge[3 * f + (k + 1) % 3],
                edge_ca = input_edge[3 * f + (k + 2) % 3];
      const int nf = numFaces();
      tri[f] = {a, mid, c};
      tri.push_back({mid, b, c});
      twin.resize(3 * tri.size(), -1);
      input_edge.resize(3 * tri.size());
      // Both halves of the split edge lie on its input edge; mid→c is new, inside the face.
      setInputEdges(f, {split, -1, edge_ca});
      setInputEdges(nf, {split, edge_bc, -1});
      origin.push_back(origin[f]);
      relocate.push_back(relocate[f]);
      // (a, mid, c): halfedges 3f: a→mid, 3f+1: mid→c, 3f+2: c→a (unchanged twin).
      const int ca = twin[3 * f + (k + 2) % 3];
      link(3 * f + 2, ca);
      link(3 * f + 1, 3 * nf + 2);  // mid→c against c→mid of the new face
      link(3 * nf + 1, outer_bc);   // b→c keeps its twin
      faces.push_back(f);
      faces.push_back(nf);
      return std::pair<int, int>{3 * f, 3 * nf};  // a→mid, mid→b
    };
    const auto [h_first, h_second] = half(h);
    if (g >= 0) {
      const auto [g_first, g_second] = half(g);
      // h: a→b split into a→mid (h_first), mid→b (h_second); g: b→a into b→mid, mid→a.
      link(h_first, g_second);
      link(h_second, g_first);
    } else {
      twin[h_first] = twin[h_second] = -1;
    }
    return faces;
  }

  // Whether vertex v has an edge to w (walks v's fan from halfedge h, which leaves v).
  bool adjacent(int h, int w) const {
    for (int dir = 0; dir < 2; ++dir) {
      int e = h;
      for (int guard = 0; guard < 100000; ++guard) {
        if (to(e) == w) return true;
        // Next outgoing halfedge around from(e): clockwise twin(e)->next, or
        // counter-clockwise prev(e)->twin.
        const int t = dir == 0 ? twin[e] : twin[prev(e)];
        if (t < 0) break;
        e = dir == 0 ? next(t) : t;
        if (e == h) return false;
      }
    }
    return false;
  }

  // Flips the edge of h when its two faces are one plane and the flip makes
  // the pair Delaunay (the opposite angles sum beyond π). Returns whether it flipped.
  bool flipIfBetter(int h) {
    const int g = twin[h];
    if (g < 0) return false;
    const int a = from(h), b = to(h), c = to(next(h)), d = to(next(g));
    if (c == d) return false;
    const Vec3 &pa = pos[a], &pb = pos[b], &pc = pos[c], &pd = pos[d];
    const Vec3 n = (pb - pa).cross(pc - pa);
    const double n_len = n.norm();
    if (!(n_len > 0.0) || std::abs((pd - pa).dot(n)) > kFlatTolerance * n_len) return false;
    auto angle = [](const Vec3& apex, const Vec3& p, const Vec3& q) {
      const Vec3 u = p - apex, v = q - apex;
      return std::atan2(u.cross(v).norm(), u.dot(v));
    };
    constexpr double kPi = 3.14159265358979323846;
    if (angle(pc, pa, pb) + angle(pd, pb, pa) <= kPi + 1e-12) return false;
    // The new diagonal must lie inside the quad (strictly convex at a and b).
    const Vec3 na = (pd - pa).cross(pc - pa), nb = (pc - pb).cross(pd - pb);
    if (!(na.dot(n) > 0.0 && nb.dot(n) > 0.0)) return false;
    if (adjacent(next(next(h)) /* c→a leaves c */, d)) return false;
    const int f = h / 3, k = h % 3, fg = g / 3, kg = g % 3;
    const int tw_bc = twin[3 * f + (k + 1) % 3], tw_ca = twin[3 * f + (k + 2) % 3];
    const int tw_ad = twin[3 * fg + (kg + 1) % 3], tw_db = twin[3 * fg + (kg + 2) % 3];
    const int edge_bc = input_edge[3 * f + (k + 1) % 3], edge_ca = input_edge[3 * f + (k + 2) % 3];
    const int edge_ad = input_edge[3 * fg + (kg + 1) % 3],
              edge_db = input_edge[3 * fg + (kg + 2) % 3];
    // Each new face takes the origin of the old face that holds its centroid
    // (the old diagonal a-b splits the quad into them).
    const int origin_c_side = origin[f], origin_d_side = origin[fg];
    auto originOf = [&](const Vec3& centroid) {
      return (pb - pa).cross(centroid - pa).dot(n) > 0.0 ? origin_c_side : origin_d_side;
    };
    // Inside one input face (convex) both new faces are too, unless an old one was already off.
    const bool exact = origin_c_side == origin_d_side && !relocate[f] && !relocate[fg];
    origin[f] = originOf((pa + pd + pc) / 3.0);
    origin[fg] = originOf((pd + pb + pc) / 3.0);
    if (!exact) relocate[f] = relocate[fg] = 1;
    // New faces (a, d, c) in f and (d, b, c) in fg.
    tri[f] = {a, d, c};
    tri[fg] = {d, b, c};
    // The new diagonal d-c lies inside the flat pair (on no input edge).
    setInputEdges(f, {edge_ad, -1, edge_ca});
    setInputEdges(fg, {edge_db, edge_bc, -1});
    link(3 * f + 0, tw_ad);
    link(3 * f + 2, tw_ca);
    link(3 * fg + 0, tw_db);
    link(3 * fg + 1, tw_bc);
    link(3 * f + 1, 3 * fg + 2);  // d→c against c→d
    return true;
  }

  // Restores the Delaunay property in flat regions around the given faces (Lawson flips).
  void flipAround(const std::vector<int>& faces) {
    std::vector<int> stack;
    for (int f : faces)
      for (int k = 0; k < 3; ++k) stack.push_back(3 * f + k);
    for (int guard = 0; !stack.empty() && guard < 1000000; ++guard) {
      const int h = stack.back();
      stack.pop_back();
      if (!flipIfBetter(h)) continue;
      for (int f : {h / 3, twin[h] / 3})
        for (int k = 0; k < 3; ++k) stack.push_back(3 * f + k);
    }
  }

  double length_scale_ = 1.0;  // 1 / (1e-9 × bound²): squared lengths in grid units
  std::vector<Vec3> pos;
  std::vector<std::array<int, 3>> tri;
  std::vector<int> twin;
  std::vector<int> origin;
  std::vector<int> input_edge;  // per halfedge: the input edge it lies on, -1 inside a face
  // Faces made by a flip across an input edge: they straddle two coplanar
  // input faces, so their origin is located again at the end.
  std::vector<char> relocate;
};

double longestEdge(const TriangleMesh& m) {
  double l2 = 0.0;
  for (const auto& t : m.triangles)
    for (int k = 0; k < 3; ++k)
      l2 = std::max(l2, (m.positions[t[(k + 1) % 3]] - m.positions[t[k]]).squaredNorm());
  return std::sqrt(l2);
}

// The input face holding the centroid of every face a flip made (exact: the
// faces lie in the plane of the input faces they came from), searched among
// the faces of its own component: parts of an assembly often touch along
// coincident walls (a block in a plate's hole), and a face given to the
// other part's wall would join the parts in every later stage.
void relocateFlippedFaces(const TriangleMesh& input, const Topology& topology,
                          const std::vector<char>& relocate, WorkingMesh* out) {
  const std::vector<int>& component = topology.faceComponent();
  std::vector<std::vector<int>> moved(topology.numComponents());
  for (int f = 0; f < out->mesh.numFaces(); ++f)
    if (relocate[f]) moved[component[out->face_origin[f]]].push_back(f);
  std::vector<std::vector<int>> faces_of(topology.numComponents());
  for (int f = 0; f < input.numFaces(); ++f)
    if (!moved[component[f]].empty()) faces_of[component[f]].push_back(f);
  for (int c = 0; c < topology.numComponents(); ++c) {
    if (moved[c].empty()) continue;
    const std::vector<int>& own = faces_of[c];
    const AabbTree tree(subMesh(input, own));
    for (int f : moved[c]) {
      const auto& t = out->mesh.triangles[f];
      const Vec3 centroid =
          (out->mesh.positions[t[0]] + out->mesh.positions[t[1]] + out->mesh.positions[t[2]]) / 3.0;
      out->face_origin[f] = own[tree.closestPoint(centroid).face];
    }
  }
}

}  // namespace

WorkingMesh refineLongEdges(const TriangleMesh& input, const Topology& topology,
                            const WorkingMeshOptions& options) {
  if (topology.numVertices() != input.numVertices() || topology.numFaces() != input.numFaces())
    throw InvalidInputError("working mesh: topology does not belong to the mesh");
  if (!(options.max_edge >= 0.0)) throw InvalidInputError("working mesh: max_edge must be >= 0");
  WorkingMesh out;
  MutableMesh m(input, topology);
  const double limit2 = options.max_edge * options.max_edge;
  if (limit2 > 0) m.length_scale_ = 1.0 / (1e-9 * limit2);
  if (options.max_edge > 0.0) {
    // Rivara's serial longest-edge bisection: a face that is too long walks
    // its longest-edge propagation path to the terminal edge (the longest of
    // both its faces: the order is strict, so the walk ends) and bisects it,
    // until the face itself is split. Flat pairs are kept Delaunay by flips,
    // which keeps the needles of CAD fans from shattering into ever thinner
    // caps.
    std::vector<int> work(m.numFaces());
    for (int f = 0; f < m.numFaces(); ++f) work[f] = m.numFaces() - 1 - f;
    while (!work.empty()) {
      const int f = work.back();
      if (m.length2(m.longestHalfedge(f)) <= limit2) {
        work.pop_back();
        continue;
      }
      if (m.numFaces() + 2 > options.max_faces) {
        out.resolved = false;
        break;
      }
      int g = f;
      for (int guard = 0;; ++guard) {
        const int h = m.longestHalfedge(g);
        const int t = m.twin[h];
        if (t < 0 || m.longestHalfedge(t / 3) == t || guard > 100000) {
          const std::vector<int> touched = m.bisect(h);
          m.flipAround(touched);
          for (int x : touched) work.push_back(x);
          break;
        }
        g = t / 3;
      }
    }
  }
  out.mesh.positions = std::move(m.pos);
  out.mesh.triangles = std::move(m.tri);
  out.face_origin = std::move(m.origin);
  out.input_edge = std::move(m.input_edge);
  relocateFlippedFaces(input, topology, m.relocate, &out);
  out.longest_edge = longestEdge(out.mesh);
  out.resolved = out.resolved && (options.max_edge <= 0.0 || out.longest_edge <= options.max_edge);
  return out;
}

}  // namespace aq
