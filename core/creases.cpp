#include "creases.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <unordered_map>

#include "errors.h"
#include "extract.h"
#include "union_find.h"

namespace aq {

namespace {

// A chain of crease edges between corners (or a loop): its vertices and the
// halfedges from each to the next.
struct Chain {
  std::vector<int> vertices;
  std::vector<int> halfedges;
  bool closed = false;
};

// The network's outgoing crease halfedges per vertex (in increasing order).
void setCreaseOutgoing(const Topology& topo, CreaseNetwork* network) {
  const int nv = topo.numVertices();
  std::vector<int>& start = network->outgoing_start;
  start.assign(nv + 1, 0);
  for (int h = 0; h < topo.numHalfedges(); ++h)
    if (network->edge[topo.edge(h)]) ++start[topo.from(h) + 1];
  for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
  std::vector<int> at(start.begin(), start.end() - 1);
  network->outgoing_halfedges.resize(start[nv]);
  for (int h = 0; h < topo.numHalfedges(); ++h)
    if (network->edge[topo.edge(h)]) network->outgoing_halfedges[at[topo.from(h)]++] = h;
}

double turnAngle(const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 u = b - a, w = c - b;
  const double nu = u.norm(), nw = w.norm();
  if (!(nu > 0) || !(nw > 0)) return 0.0;
  return std::acos(std::clamp(u.dot(w) / (nu * nw), -1.0, 1.0));
}

// The network's corners, from its outgoing halfedges.
void setCorners(const TriangleMesh& mesh, const Topology& topo, double corner_angle,
                CreaseNetwork* network) {
  std::vector<char>& corner = network->corner;
  corner.assign(topo.numVertices(), 0);
  for (int v = 0; v < topo.numVertices(); ++v) {
    const CreaseNetwork::Halfedges o = network->outgoing(v);
    if (o.size() == 0) continue;
    if (o.size() != 2) {
      corner[v] = 1;
      continue;
    }
    const Vec3& p = mesh.positions[v];
    corner[v] =
        turnAngle(mesh.positions[topo.to(o[0])], p, mesh.positions[topo.to(o[1])]) > corner_angle;
  }
}

// Every crease edge in exactly one chain; chains start and end at corners,
// or are loops through none.
std::vector<Chain> creaseChains(const Topology& topo, const CreaseNetwork& network) {
  const std::vector<char>& crease_edge = network.edge;
  const std::vector<char>& corner = network.corner;
  std::vector<char> visited(topo.numEdges(), 0);
  std::vector<Chain> chains;
  auto walk = [&](int v0, int h0) {
    Chain c;
    c.vertices.push_back(v0);
    int h = h0;
    while (true) {
      visited[topo.edge(h)] = 1;
      c.halfedges.push_back(h);
      const int w = topo.to(h);
      if (w == v0 && !corner[v0]) {
        c.closed = true;
        break;
      }
      c.vertices.push_back(w);
      if (corner[w]) break;
      int next = -1;
      for (int g : network.outgoing(w))
        if (!visited[topo.edge(g)]) {
          next = g;
          break;
        }
      if (next < 0) break;
      h = next;
    }
    chains.push_back(std::move(c));
  };
  for (int v = 0; v < topo.numVertices(); ++v)
    if (corner[v])
      for (int h : network.outgoing(v))
        if (!visited[topo.edge(h)]) walk(v, h);
  for (int h = 0; h < topo.numHalfedges(); ++h)
    if (crease_edge[topo.edge(h)] && !visited[topo.edge(h)]) walk(topo.from(h), h);
  return chains;
}

double chainLength(const TriangleMesh& mesh, const Topology& topo, const Chain& c) {
  double len = 0;
  for (int h : c.halfedges)
    len += (mesh.positions[topo.to(h)] - mesh.positions[topo.from(h)]).norm();
  return len;
}

// A network passed to a stage must be the topology's.
void checkNetwork(const Topology& topo, const CreaseNetwork& network) {
  if (static_cast<int>(network.edge.size()) != topo.numEdges() ||
      static_cast<int>(network.corner.size()) != topo.numVertices() ||
      static_cast<int>(network.outgoing_start.size()) != topo.numVertices() + 1 ||
      static_cast<int>(network.outgoing_halfedges.size()) != network.outgoing_start.back())
    throw InvalidInputError("creases: crease network does not belong to the mesh");
}

}  // namespace

CreaseNetwork creaseNetwork(const TriangleMesh& mesh, const Topology& topo,
                            std::vector<char> crease_edge, double corner_angle) {
  if (topo.numVertices() != mesh.numVertices() || topo.numFaces() != mesh.numFaces())
    throw InvalidInputError("creases: topology does not belong to the mesh");
  if (static_cast<int>(crease_edge.size()) != topo.numEdges())
    throw InvalidInputError("creases: crease edges do not belong to the mesh");
  CreaseNetwork network;
  network.edge = std::move(crease_edge);
  setCreaseOutgoing(topo, &network);
  setCorners(mesh, topo, corner_angle, &network);
  return network;
}

namespace {

// The bend across an edge at a scale: the angle between the area-weighted
// normals of the faces within `radius` of its midpoint on its two sides (a
// face is on the side whose face's plane, away from the edge, its centroid
// lies further into).
class SideNormals {
 public:
  SideNormals(const TriangleMesh& mesh, const Topology& topo, const std::vector<Vec3>& normal,
              const std::vector<char>& has_normal, double radius)
      : mesh_(mesh),
        topo_(topo),
        normal_(normal),
        has_normal_(has_normal),
        radius_(radius),
        stamp_(mesh.numFaces(), -1),
        centroid_(mesh.numFaces()),
        area_(mesh.numFaces()) {
    for (int f = 0; f < mesh.numFaces(); ++f) {
      const auto& t = mesh.triangles[f];
      const Vec3 &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
      centroid_[f] = (a + b + c) / 3.0;
      area_[f] = 0.5 * (b - a).cross(c - a).norm();
    }
  }

  double bend(int e) {
    const int h = topo_.edgeHalfedge(e), tw = topo_.twin(h);
    const int fa = Topology::face(h), fb = Topology::face(tw);
    const Vec3& p = mesh_.positions[topo_.from(h)];
    const Vec3 along = (mesh_.positions[topo_.to(h)] - p).normalized();
    const Vec3 mid = 0.5 * (p + mesh_.positions[topo_.to(h)]);
    auto into = [&](int f) {  // in f's plane, away from the edge
      const Vec3 d = centroid_[f] - mid;
      return (d - d.dot(along) * along).normalized();
    };
    const Vec3 da = into(fa), db = into(fb);
    Vec3 na = Vec3::Zero(), nb = Vec3::Zero();
    queue_.clear();
    for (int f : {fa, fb}) {
      stamp_[f] = e;
      queue_.push_back(f);
    }
    for (size_t i = 0; i < queue_.size(); ++i) {
      const int f = queue_[i];
      if (has_normal_[f]) {
        const Vec3 d = centroid_[f] - mid;
        const bool side_a = f == fa || (f != fb && d.dot(da) >= d.dot(db));
        (side_a ? na : nb) += area_[f] * normal_[f];
      }
      for (int k = 0; k < 3; ++k) {
        const int twin = topo_.twin(3 * f + k);
        if (twin < 0) continue;
        const int g = Topology::face(twin);
        if (stamp_[g] == e || (centroid_[g] - mid).norm() > radius_) continue;
        stamp_[g] = e;
        queue_.push_back(g);
      }
    }
    if (!(na.norm() > 0 && nb.norm() > 0)) return 0;
    return std::acos(std::clamp(na.normalized().dot(nb.normalized()), -1.0, 1.0));
  }

 private:
  const TriangleMesh& mesh_;
  const Topology& topo_;
  const std::vector<Vec3>& normal_;
  const std::vector<char>& has_normal_;
  double radius_;
  std::vector<int> stamp_;  // per face: the last edge whose flood reached it
  std::vector<Vec3> centroid_;
  std::vector<double> area_;
  std::vector<int> queue_;
};

}  // namespace

Creases detectCreases(const TriangleMesh& mesh, const Topology& topo, const CreaseOptions& options,
                      const std::vector<char>* marked) {
  if (topo.numVertices() != mesh.numVertices() || topo.numFaces() != mesh.numFaces())
    throw InvalidInputError("creases: topology does not belong to the mesh");
  if (!(options.angle >= 0) || !(options.min_curve_length >= 0) || !(options.corner_angle >= 0) ||
      !(options.min_contrast >= 0) || !(options.scale >= 0))
    throw InvalidInputError("creases: negative or undefined option");
  if (marked && static_cast<int>(marked->size()) != topo.numEdges())
    throw InvalidInputError("creases: marked edges do not belong to the topology");
  Creases result;
  result.edge.assign(topo.numEdges(), 0);
  if (options.angle <= 0) return result;

  const int nf = mesh.numFaces();
  std::vector<Vec3> normal(nf);
  std::vector<char> has_normal(nf, 0);
  for (int f = 0; f < nf; ++f) {
    const auto& t = mesh.triangles[f];
    const Vec3 n = (mesh.positions[t[1]] - mesh.positions[t[0]])
                       .cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
    const double len = n.norm();
    // A face with no area (a sliver of collinear points) has no normal.
    double longest = 0;
    for (int c = 0; c < 3; ++c)
      longest = std::max(longest, (mesh.positions[t[(c + 1) % 3]] - mesh.positions[t[c]]).norm());
    if (len > 1e-12 * longest * longest) {
      normal[f] = n / len;
      has_normal[f] = 1;
    }
  }
  // Dihedral angle per edge (-1: boundary or no normal).
  std::vector<double> dihedral(topo.numEdges(), -1.0);
  for (int e = 0; e < topo.numEdges(); ++e) {
    const int h = topo.edgeHalfedge(e), tw = topo.twin(h);
    if (tw < 0) continue;
    const int f = Topology::face(h), g = Topology::face(tw);
    if (has_normal[f] && has_normal[g])
      dihedral[e] = std::acos(std::clamp(normal[f].dot(normal[g]), -1.0, 1.0));
  }
  for (int e = 0; e < topo.numEdges(); ++e) {
    if (!(dihedral[e] > options.angle)) continue;
    // The contrast against the sides: the bend at the faces' other edges
    // that are not sharp themselves (at a corner two sharp edges share a face).
    const int h = topo.edgeHalfedge(e);
    double side = 0;
    for (int g : {h, topo.twin(h)})
      for (int k : {Topology::next(g), Topology::prev(g)}) {
        const double bend = dihedral[topo.edge(k)];
        if (bend <= options.angle) side = std::max(side, bend);
      }
    result.edge[e] = dihedral[e] >= options.min_contrast * side;
  }
  if (options.scale > 0) {
    SideNormals sides(mesh, topo, normal, has_normal, options.scale);
    for (int e = 0; e < topo.numEdges(); ++e)
      if (result.edge[e]) result.edge[e] = sides.bend(e) > options.angle;
  }
  if (marked)
    for (int e = 0; e < topo.numEdges(); ++e)
      if ((*marked)[e] && topo.twin(topo.edgeHalfedge(e)) >= 0) result.edge[e] = 1;

  // Noise: connected crease networks shorter than min_curve_length go.
  {
    detail::UnionFind sets(topo.numVertices());
    for (int e = 0; e < topo.numEdges(); ++e)
      if (result.edge[e]) {
        const int h = topo.edgeHalfedge(e);
        sets.unite(topo.from(h), topo.to(h));
      }
    std::unordered_map<int, double> network_length;
    for (int e = 0; e < topo.numEdges(); ++e)
      if (result.edge[e]) {
        const int h = topo.edgeHalfedge(e);
        network_length[sets.find(topo.from(h))] +=
            (mesh.positions[topo.to(h)] - mesh.positions[topo.from(h)]).norm();
      }
    for (int e = 0; e < topo.numEdges(); ++e)
      if (result.edge[e] &&
          network_length[sets.find(topo.from(topo.edgeHalfedge(e)))] < options.min_curve_length)
        result.edge[e] = 0;
  }

  const CreaseNetwork network = creaseNetwork(mesh, topo, result.edge, options.corner_angle);
  for (int v = 0; v < topo.numVertices(); ++v) {
    if (network.outgoing(v).size() == 1)
      result.dart_ends.push_back(v);
    else if (network.corner[v])
      result.corners.push_back(v);
  }
  for (Chain& c : creaseChains(topo, network)) {
    CreaseCurve curve;
    curve.length = chainLength(mesh, topo, c);
    curve.closed = c.closed;
    curve.vertices = std::move(c.vertices);
    result.length += curve.length;
    result.curves.push_back(std::move(curve));
  }
  return result;
}

std::vector<char> creaseEdgesOf(const Topology& working, const std::vector<int>& input_edge,
                                const Creases& creases) {
  if (static_cast<int>(input_edge.size()) != working.numHalfedges())
    throw InvalidInputError("creases: edge map does not belong to the working mesh");
  std::vector<char> out(working.numEdges(), 0);
  if (creases.empty()) return out;
  const int input_edges = static_cast<int>(creases.edge.size());
  for (int e = 0; e < working.numEdges(); ++e) {
    const int ie = input_edge[working.edgeHalfedge(e)];
    if (ie >= input_edges) throw InvalidInputError("creases: edge map does not match the creases");
    out[e] = ie >= 0 && creases.edge[ie];
  }
  return out;
}

std::vector<char> subdividedCreaseEdges(const Topology& refined,
                                        const std::vector<int>& coarse_face, const Topology& coarse,
                                        const std::vector<char>& crease_edge) {
  if (static_cast<int>(coarse_face.size()) != refined.numFaces() ||
      static_cast<int>(crease_edge.size()) != coarse.numEdges())
    throw InvalidInputError("creases: face map or creases do not belong to the meshes");
  std::vector<char> out(refined.numEdges(), 0);
  for (int e = 0; e < refined.numEdges(); ++e) {
    const int h = refined.edgeHalfedge(e), tw = refined.twin(h);
    if (tw < 0) continue;
    const int f = coarse_face[Topology::face(h)], g = coarse_face[Topology::face(tw)];
    if (f == g || f < 0 || g < 0) continue;
    for (int k = 0; k < 3; ++k) {
      const int ch = 3 * f + k, ctw = coarse.twin(ch);
      if (ctw >= 0 && Topology::face(ctw) == g && crease_edge[coarse.edge(ch)]) out[e] = 1;
    }
  }
  return out;
}

std::vector<Vec3> creaseTangents(const TriangleMesh& mesh, const Topology& topo,
                                 const CreaseNetwork& network) {
  checkNetwork(topo, network);
  std::vector<Vec3> tangent(topo.numVertices(), Vec3::Zero());
  for (int v = 0; v < topo.numVertices(); ++v) {
    const CreaseNetwork::Halfedges o = network.outgoing(v);
    if (o.size() != 2 || network.corner[v]) continue;
    const Vec3& p = mesh.positions[v];
    const Vec3 a = (p - mesh.positions[topo.to(o[0])]).normalized();
    const Vec3 b = (mesh.positions[topo.to(o[1])] - p).normalized();
    const Vec3 t = a + b;
    if (t.norm() > 0) tangent[v] = t.normalized();
  }
  return tangent;
}

std::vector<char> creaseCorners(const CreaseNetwork& network) {
  if (network.outgoing_start.size() != network.corner.size() + 1)
    throw InvalidInputError("creases: inconsistent crease network");
  std::vector<char> corner = network.corner;
  for (size_t v = 0; v < corner.size(); ++v)
    corner[v] = corner[v] && network.outgoing(static_cast<int>(v)).size() >= 2;
  return corner;
}

namespace {

// (P^r x)[c] = sign · x[component] for the quarter turn P(u, v) = (v, −u).
std::pair<int, int> rotatedComponent(int r, int c) {
  int comp = c, sign = 1;
  for (int i = 0; i < ((r % 4) + 4) % 4; ++i) {
    // (P y)[0] = y[1], (P y)[1] = −y[0]: step back through one turn.
    if (comp == 0) {
      comp = 1;
    } else {
      comp = 0;
      sign = -sign;
    }
  }
  return {comp, sign};
}

// A shift of one coordinate of a vertex's own chart.
struct Shift {
  int component = 0;
  double amount = 0;
};

// How far above its level a crease is set (periods): lines along creases lie
// this close to them (about 1e-6 of an edge), never through their vertices.
constexpr double kLevelOffset = 1e-6;

// Multi-source Dijkstra over the mesh edges from `sources`, bounded by
// `radius`: (*dist)[v] becomes the distance to the nearest source where that
// is less than its value before (the caller sets `radius`, or leaves it from
// an earlier search it has reset). visit(u, w, g) is called when w would be
// reached nearer than before from u, through halfedge g (from u to w), with
// (*dist)[w] still the old distance; it returns false to refuse (w keeps its
// distance), true to accept.
template <class Visit>
void dijkstraWithin(const TriangleMesh& mesh, const Topology& topo, const std::vector<int>& sources,
                    std::vector<double>* dist, Visit&& visit) {
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  for (int v : sources) {
    (*dist)[v] = 0;
    queue.push({0.0, v});
  }
  while (!queue.empty()) {
    const auto [d, u] = queue.top();
    queue.pop();
    if (d > (*dist)[u]) continue;
    for (int g : topo.outgoing(u)) {
      const int w = topo.to(g);
      const double dw = d + (mesh.positions[w] - mesh.positions[u]).norm();
      if (!(dw < (*dist)[w]) || !visit(u, w, g)) continue;
      (*dist)[w] = dw;
      queue.push({dw, w});
    }
  }
}

// The same from the vertices where `source` is nonzero: per vertex the
// distance to the nearest source, `radius` where that is `radius` or more.
template <class Visit>
std::vector<double> boundedDijkstra(const TriangleMesh& mesh, const Topology& topo,
                                    const std::vector<char>& source, double radius, Visit&& visit) {
  std::vector<int> sources;
  for (int v = 0; v < topo.numVertices(); ++v)
    if (source[v]) sources.push_back(v);
  std::vector<double> dist(topo.numVertices(), radius);
  dijkstraWithin(mesh, topo, sources, &dist, visit);
  return dist;
}

// Charts along a chain: x_{v0} = chart[i](x_{v_i}).
std::vector<FrameTransform> chainCharts(const Parameterization& param, const Chain& c) {
  const int n = static_cast<int>(c.vertices.size());
  std::vector<FrameTransform> chart(n);
  for (int i = 0; i + 1 < n; ++i) chart[i + 1] = chart[i].compose(param.transform[c.halfedges[i]]);
  return chart;
}

// The component (of the chain's first chart) that runs across the crease.
int acrossComponent(const TriangleMesh& mesh, const CrossField& field,
                    const Parameterization& param, const CreaseNetwork& network, const Chain& c,
                    const std::vector<FrameTransform>& chart) {
  const int n = static_cast<int>(c.vertices.size());
  // The component that changes less along it (the field runs along the
  // crease, so the other one counts periods).
  Vec2 lo(1e300, 1e300), hi(-1e300, -1e300);
  for (int i = 0; i < n; ++i) {
    const Vec2 x = chart[i].apply(param.coords[c.vertices[i]]);
    lo = lo.cwiseMin(x);
    hi = hi.cwiseMax(x);
  }
  int across = hi[1] - lo[1] <= hi[0] - lo[0] ? 1 : 0;
  // Where the field holds the tangent (off corners) it decides: the
  // coordinate whose gradient is not the tangent is the one across.
  for (int i = 0; i < n; ++i) {
    const int v = c.vertices[i];
    if (network.corner[v] || i + 1 >= n) continue;
    const Vec3 t = mesh.positions[c.vertices[i + 1]] - mesh.positions[v];
    const Vec3& d = field.directions[v];
    const int own = std::abs(t.dot(d)) >= std::abs(t.dot(field.normals[v].cross(d))) ? 1 : 0;
    for (int k = 0; k < 2; ++k)
      if (rotatedComponent(chart[i].r, k).first == own) across = k;
    break;
  }
  return across;
}

// The snapping's sources: the crease vertices off corners, with the shift
// that puts their curve on a level.
struct SnapSources {
  std::vector<Shift> shift;          // per vertex
  std::vector<char> source;          // per vertex: 0, or 1 (2) where the shift's sign is + (−)
  std::vector<double> value;  // per source vertex: its coordinate across, in the chain's chart
  std::vector<double> chain_length;  // per snapped chain
  std::vector<double> chain_mean;    // per snapped chain: the mean coordinate across
  std::vector<double> chain_level;   // per snapped chain: the level it is set to
  std::vector<std::vector<int>> chain_sources;  // per snapped chain: its source vertices

  // Sets chain c to `level`: the shifts of its vertices follow.
  void setLevel(int c, double level) {
    chain_level[c] = level;
    for (int v : chain_sources[c]) {
      const double sign = source[v] == 1 ? 1.0 : -1.0;
      shift[v].amount = sign * (level - value[v]);
    }
  }
  // Leaves chain c out: its vertices stop being sources.
  void drop(int c) {
    for (int v : chain_sources[c]) source[v] = 0;
    chain_sources[c].clear();
  }
  // Leaves out the sources v of chain c where beside(v); the rest keeps its
  // share of the length, and its mean and level are those of the sources
  // left. Returns whether any source is left.
  template <class Beside>
  bool trim(int c, Beside&& beside) {
    std::vector<int>& sources = chain_sources[c];
    const double before = static_cast<double>(sources.size());
    std::vector<int> kept;
    double sum = 0;
    for (int v : sources) {
      if (beside(v)) {
        source[v] = 0;
        continue;
      }
      kept.push_back(v);
      sum += value[v];
    }
    if (kept.empty()) return false;
    chain_length[c] *= kept.size() / before;
    chain_mean[c] = sum / kept.size();
    sources = std::move(kept);
    setLevel(c, std::round(chain_mean[c]));
    return true;
  }
};

SnapSources snapSources(const TriangleMesh& mesh, const Topology& topo, const CrossField& field,
                        const CreaseNetwork& network, double radius,
                        const Parameterization& param) {
  const int nv = topo.numVertices();
  SnapSources s;
  s.shift.resize(nv);
  s.source.assign(nv, 0);
  s.value.assign(nv, 0.0);
  for (const Chain& c : creaseChains(topo, network)) {
    if (c.halfedges.empty()) continue;
    // A chain shorter than the spacing carries no line of its own.
    const double length = chainLength(mesh, topo, c);
    if (length < radius) continue;
    const int n = static_cast<int>(c.vertices.size());
    const std::vector<FrameTransform> chart = chainCharts(param, c);
    const int across = acrossComponent(mesh, field, param, network, c, chart);
    if (c.closed) {
      // Around a loop the level must come back to itself.
      const FrameTransform around = chart[n - 1].compose(param.transform[c.halfedges.back()]);
      if (around.r != 0 || around.k[across] != 0) continue;
    }
    double mean = 0;
    int count = 0;
    for (int i = 0; i < n; ++i) {
      if (network.corner[c.vertices[i]]) continue;
      mean += chart[i].apply(param.coords[c.vertices[i]])[across];
      ++count;
    }
    if (count == 0) continue;
    const double level = std::round(mean / count);
    std::vector<int> sources;
    for (int i = 0; i < n; ++i) {
      const int v = c.vertices[i];
      // Corners are not sources: snapping both coordinates there would make
      // two lines touch at a vertex without crossing; they follow their
      // neighbours below.
      if (network.corner[v]) continue;
      // x_{v0}[across] = sign · x_v[component] + k.
      const auto [component, sign] = rotatedComponent(chart[i].r, across);
      s.value[v] = chart[i].apply(param.coords[v])[across];
      s.shift[v] = {component, sign * (level - s.value[v])};
      s.source[v] = static_cast<char>(sign > 0 ? 1 : 2);
      sources.push_back(v);
    }
    s.chain_mean.push_back(mean / count);
    s.chain_level.push_back(level);
    s.chain_sources.push_back(std::move(sources));
    s.chain_length.push_back(length);
  }
  return s;
}

// One chain's shift where it reaches a vertex, carried through the charts
// along the shortest path from the chain's sources (over the edges).
struct Reach {
  int chain = -1;
  double dist = 0;  // relative to the radius
  Shift shift;      // in the vertex's chart
};

// The sources' shifts spread over the vertices within `radius`: each chain's
// own, and their blend per coordinate.
struct SpreadShifts {
  // The chains that reach vertex v: reach[start[v]] up to, not including, reach[start[v + 1]].
  std::vector<int> start;
  std::vector<Reach> reach;
  std::vector<Vec2> amount;  // per vertex: the shift of each coordinate
};

// Every chain's shift, spread from its sources over the vertices within
// `radius` (stopping at other chains' sources, which lie on their own
// levels), and per vertex and coordinate the blend of the chains that reach
// it: each faded linearly to zero at `radius`, weighted by the inverse of
// its distance. A source takes its own shift exactly. Between two parallel
// creases the blend runs linearly from one's shift to the other's, so it
// has no step where their reaches meet: the nearest chain's shift alone
// jumped there, and in a fine mesh any jump against the coordinate turned a
// face over.
SpreadShifts spreadShifts(const TriangleMesh& mesh, const Topology& topo, double radius,
                          const Parameterization& param, const SnapSources& s) {
  const int nv = topo.numVertices();
  const int chains = static_cast<int>(s.chain_length.size());
  std::vector<double> dist(nv, radius);
  std::vector<Shift> carried(nv);
  std::vector<int> touched;
  std::vector<std::pair<int, Reach>> reached;  // (vertex, reach)
  for (int c = 0; c < chains; ++c) {
    const std::vector<int>& sources = s.chain_sources[c];
    if (sources.empty()) continue;
    for (int v : sources) carried[v] = s.shift[v];
    touched = sources;
    dijkstraWithin(mesh, topo, sources, &dist, [&](int u, int w, int g) {
      if (s.source[w]) return false;  // on its own level (or this chain's, at distance 0)
      if (dist[w] == radius) touched.push_back(w);
      // x_u = transform[g](x_w): x_u[c] = sign · x_w[c'].
      const auto [component, sign] = rotatedComponent(param.transform[g].r, carried[u].component);
      carried[w] = {component, sign * carried[u].amount};
      return true;
    });
    for (int v : touched) {
      reached.push_back({v, Reach{c, dist[v] / radius, carried[v]}});
      dist[v] = radius;
    }
  }
  SpreadShifts spread;
  spread.start.assign(nv + 1, 0);
  for (const auto& r : reached) ++spread.start[r.first + 1];
  for (int v = 0; v < nv; ++v) spread.start[v + 1] += spread.start[v];
  spread.reach.resize(reached.size());
  std::vector<int> next(spread.start.begin(), spread.start.end() - 1);
  for (const auto& r : reached) spread.reach[next[r.first]++] = r.second;
  spread.amount.assign(nv, Vec2::Zero());
  for (int v = 0; v < nv; ++v) {
    Vec2 sum = Vec2::Zero(), weight = Vec2::Zero();
    for (int i = spread.start[v]; i < spread.start[v + 1]; ++i) {
      const Reach& r = spread.reach[i];
      const int k = r.shift.component;
      if (r.dist == 0) {  // v is this chain's source
        sum[k] = r.shift.amount;
        weight[k] = std::numeric_limits<double>::infinity();
        continue;
      }
      if (weight[k] == std::numeric_limits<double>::infinity()) continue;
      sum[k] += (1.0 - r.dist) * r.shift.amount / r.dist;
      weight[k] += 1.0 / r.dist;
    }
    for (int k = 0; k < 2; ++k)
      if (weight[k] == std::numeric_limits<double>::infinity())
        spread.amount[v][k] = sum[k];
      else if (weight[k] > 0)
        spread.amount[v][k] = sum[k] / weight[k];
  }
  return spread;
}

// The vertices' coordinates moved by their spread shifts.
std::vector<Vec2> shiftedCoords(const Parameterization& param, const SpreadShifts& spread) {
  std::vector<Vec2> coords = param.coords;
  for (size_t v = 0; v < coords.size(); ++v) coords[v] += spread.amount[v];
  return coords;
}

// Per chain: the chain it folds with (-1: none). A fold is a face the shifts
// turn over that a level crosses (the lines through it would fold: two
// chains set to one level, parallel creases closer than the spacing that
// round to the same integer, or set to levels in the wrong order); the
// shortest chain whose shift reaches the face takes the blame, and the next
// shortest is its partner. No fold is read within `radius` of a corner
// (corner_dist), where the curves meet anyway.
std::vector<int> foldingChains(const Topology& topo, double radius, const Parameterization& param,
                               const SnapSources& s, const SpreadShifts& spread,
                               const std::vector<double>& corner_dist) {
  const std::vector<Vec2> shifted = shiftedCoords(param, spread);
  std::vector<int> fold(s.chain_length.size(), -1);
  auto corners = [&](const std::vector<Vec2>& coords, int f) {
    std::array<Vec2, 3> x;
    for (int c = 0; c < 3; ++c) x[c] = param.cornerToFace(f, c).apply(coords[topo.from(3 * f + c)]);
    return x;
  };
  auto area = [](const std::array<Vec2, 3>& x) {
    const Vec2 a = x[1] - x[0], b = x[2] - x[0];
    return a[0] * b[1] - a[1] * b[0];
  };
  // Whether a level of either coordinate passes through the face: a face
  // turned over between levels (where the shifts of two chains meet in a
  // fine mesh) carries no line, so no line folds there.
  auto crossedByALevel = [](const std::array<Vec2, 3>& x) {
    for (int k = 0; k < 2; ++k) {
      const double lo = std::min({x[0][k], x[1][k], x[2][k]});
      const double hi = std::max({x[0][k], x[1][k], x[2][k]});
      if (std::floor(hi) >= std::ceil(lo)) return true;
    }
    return false;
  };
  for (int f = 0; f < topo.numFaces(); ++f) {
    if (param.singular[f]) continue;
    int blamed = -1, other = -1;
    bool near_corner = false;
    for (int c = 0; c < 3; ++c) {
      const int v = topo.from(3 * f + c);
      near_corner = near_corner || corner_dist[v] < radius;
      for (int i = spread.start[v]; i < spread.start[v + 1]; ++i) {
        const int chain = spread.reach[i].chain;
        if (chain == blamed) continue;
        if (blamed < 0 || s.chain_length[chain] < s.chain_length[blamed]) {
          other = blamed;
          blamed = chain;
        } else if (other < 0) {
          other = chain;
        }
      }
    }
    // A face only one chain reaches is left as it is (its shift, at most a
    // period, fades over the spacing): blaming those too dropped long rims
    // (the plate's, a thin slab's), and over the CAD rows of
    // ../shared/models creases kept fell from 0.62 to 0.50.
    if (other < 0 || near_corner) continue;
    const double before = area(corners(param.coords, f));
    if (!(before > 0)) continue;  // folded or flat already: not the shifts' doing
    const std::array<Vec2, 3> after = corners(shifted, f);
    if (area(after) <= 0 && crossedByALevel(after)) fold[blamed] = other;
  }
  return fold;
}

// Trims chain c where it runs within `radius` of the sources of chain
// `partner` (SnapSources::trim): two creases that meet at a shallow angle
// (a dart leaving a crease on fandisk) are closer than the spacing only near
// where they meet, and no pair of levels lays lines along both there.
constexpr int kMaxCreaseTrims = 3;
bool trimBeside(const TriangleMesh& mesh, const Topology& topo, double radius, int partner,
                SnapSources* s, int c) {
  std::vector<double> dist(topo.numVertices(), radius);
  dijkstraWithin(mesh, topo, s->chain_sources[partner], &dist, [](int, int, int) { return true; });
  return s->trim(c, [&](int v) { return dist[v] < radius; });
}

// The shifts spread from the creases (spreadShifts), carried through the
// charts: the lines beside a crease move with it and the coordinate across
// it stays monotone. Where the shifts fold the parameterization (two
// parallel creases closer than the spacing that round to one level), the
// shorter chain is set to its other nearest level (the mean's other
// integer), so that the two lie on neighbouring levels with the lines
// between them squeezed or stretched; where that folds too, it goes back and
// its partner moves instead, and where that folds as well, the partner goes
// back and the chain is snapped only where it runs more than a radius from
// the partner (then two, then four: trimBeside), and left out (its vertices
// stop being sources) once less than a radius of it is left. Before, every
// such pair left its shorter chain out: fandisk lost 10 of 47 chains (15 %
// of its crease length) at 2000 vertices. Trying the partner too: creases
// kept on the CAD rows 0.616 -> 0.628 (fandisk at 2000 0.86 -> 0.91).
// Trimming instead of leaving out (creases that part at a shallow angle are
// closer than the spacing only where they meet): creases kept on the 48 CAD
// rows 0.659 -> 0.677, RMS 0.979 x, Hausdorff 0.981 x (fandisk at 2000
// anisotropically 0.951 -> 0.962, Hausdorff 0.0129 -> 0.0108).
SpreadShifts spreadWithoutConflicts(const TriangleMesh& mesh, const Topology& topo,
                                    const CreaseNetwork& network, double radius,
                                    const Parameterization& param, SnapSources* s) {
  const int nv = topo.numVertices();
  // Within a spacing of a corner the curves meet anyway (and the field is
  // singular there, so the charts do not tell the coordinates apart): no
  // fold is read there.
  std::vector<char> at_corner(nv, 0);
  for (int v = 0; v < nv; ++v) at_corner[v] = network.corner[v] && network.outgoing(v).size() >= 2;
  const std::vector<double> corner_dist =
      boundedDijkstra(mesh, topo, at_corner, radius, [](int, int, int) { return true; });
  // Per chain: 0 on its nearest level, 1 on its other one, 2 back on its
  // nearest with its partner moved instead, 4 trimmed where it runs beside
  // its partner (on the nearest level of what is left), 3 left out.
  const int chains = static_cast<int>(s->chain_length.size());
  std::vector<char> state(chains, 0);
  std::vector<int> moved_for(chains, -1);  // the chain whose fold moved this one
  std::vector<int> trims(chains, 0);
  std::vector<double> nearest = s->chain_level;
  auto other = [&](int c) { return nearest[c] + (s->chain_mean[c] >= nearest[c] ? 1.0 : -1.0); };
  SpreadShifts spread;
  for (int round = 0; round < 16; ++round) {
    spread = spreadShifts(mesh, topo, radius, param, *s);
    const std::vector<int> fold = foldingChains(topo, radius, param, *s, spread, corner_dist);
    bool any = false;
    for (int c = 0; c < chains; ++c) {
      const int partner = fold[c];
      if (partner < 0 || state[c] == 3) continue;
      any = true;
      if (state[c] == 0) {
        state[c] = 1;
        s->setLevel(c, other(c));
      } else if (state[c] == 1 && state[partner] == 0) {
        state[c] = 2;
        s->setLevel(c, nearest[c]);
        state[partner] = 1;
        moved_for[partner] = c;
        s->setLevel(partner, other(partner));
      } else {
        // The partner moved for it goes back.
        for (int d = 0; d < chains; ++d)
          if (moved_for[d] == c && state[d] == 1) {
            state[d] = 0;
            s->setLevel(d, nearest[d]);
          }
        // Trimmed where it runs within one radius of its partner, then two,
        // then four; left out once what is left is shorter than the radius.
        if (trims[c] < kMaxCreaseTrims &&
            trimBeside(mesh, topo, radius * std::pow(2.0, trims[c]), partner, s, c) &&
            s->chain_length[c] >= radius) {
          state[c] = 4;
          ++trims[c];
          nearest[c] = s->chain_level[c];
        } else {
          state[c] = 3;
          s->drop(c);
        }
      }
    }
    if (!any) break;
  }
  return spread;
}

// Moves the vertices by their spread shifts; returns the number moved.
int applyShifts(const SnapSources& s, const SpreadShifts& spread, Parameterization* param) {
  const int nv = static_cast<int>(s.source.size());
  int moved = 0;
  for (int v = 0; v < nv; ++v) moved += spread.amount[v] != Vec2::Zero();
  param->coords = shiftedCoords(*param, spread);
  // A hair above the level, in the curve's chart: the level then runs beside
  // the crease (kLevelOffset periods off, on the same side all along),
  // crossing no vertex exactly, so no chord degenerates to a point.
  for (int v = 0; v < nv; ++v)
    if (s.source[v]) {
      double& x = param->coords[v][s.shift[v].component];
      x = std::round(x) + (s.source[v] == 1 ? kLevelOffset : -kLevelOffset);
    }
  return moved;
}

}  // namespace

int snapCreasesToLevels(const TriangleMesh& mesh, const Topology& topo, const CrossField& field,
                        const CreaseNetwork& network, double radius, Parameterization* param) {
  const int nv = topo.numVertices();
  checkNetwork(topo, network);
  if (static_cast<int>(param->coords.size()) != nv ||
      static_cast<int>(field.directions.size()) != nv)
    throw InvalidInputError("creases: parameterization does not belong to the mesh");
  if (!(radius > 0)) throw InvalidInputError("creases: snapping radius must be positive");
  SnapSources sources = snapSources(mesh, topo, field, network, radius, *param);
  const SpreadShifts spread = spreadWithoutConflicts(mesh, topo, network, radius, *param, &sources);
  return applyShifts(sources, spread, param);
}

namespace {

// How far a crease line end may be re-routed to its corner: points of the line.
constexpr int kMaxCornerReroute = 8;

// The face across the edge a line ends on (d: the end), beyond the line's
// last segment; -1 where the edge is on the boundary or the end on no edge.
int beyondEnd(const Topology& topo, const DenseLine& line, const NodeDirection& d) {
  const int at = line.node_points[d.index];
  const LinePoint& end = line.points[at];
  const int inside = d.dir > 0 ? at : at - 1;
  if (end.edge < 0 || inside < 0 || inside >= static_cast<int>(line.points.size())) return -1;
  const int h = topo.edgeHalfedge(end.edge), t = topo.twin(h);
  if (t < 0) return -1;
  const int face = line.points[inside].face;
  if (Topology::face(h) == face) return Topology::face(t);
  if (Topology::face(t) == face) return Topology::face(h);
  return -1;
}

// Where the end d of a line can leave for corner vertex v within one face:
// the end itself where the face beyond it is around v (tracing stops at the
// singular face on the corner: the step from v to the end lies in it), else
// the first point j from the end (towards its next node, within
// kMaxCornerReroute points) whose segment on the end's side lies in a face
// around v. -1: none (the end stays where it is; a straight step from v
// would cross faces the line does not record, and the cells along it could
// not be cut from the triangles under them).
int cornerReroute(const TriangleMesh& mesh, const Topology& topo, const DenseLine& line,
                  const NodeDirection& d, int v) {
  const int np = static_cast<int>(line.points.size());
  const int at = line.node_points[d.index];
  const int next_node = d.index + d.dir;
  const int limit = next_node >= 0 && next_node < static_cast<int>(line.node_points.size())
                        ? line.node_points[next_node]
                        : (d.dir > 0 ? np - 1 : 0);
  auto around = [&](int f) {
    if (f < 0 || f >= mesh.numFaces()) return false;
    const auto& t = mesh.triangles[f];
    return t[0] == v || t[1] == v || t[2] == v;
  };
  // Whether a point lies on an edge at v (a step from v to it would run along that edge).
  auto onEdgeAtV = [&](const LinePoint& p) {
    if (p.edge < 0) return false;
    const int h = topo.edgeHalfedge(p.edge);
    return topo.from(h) == v || topo.to(h) == v;
  };
  // The end itself, where the line stops on the far edge of a face around v
  // (the singular face at the corner, where tracing ends): the step from v to
  // it lies in that face.
  if (line.points[at].edge >= 0 && !onEdgeAtV(line.points[at]) && around(beyondEnd(topo, line, d)))
    return at;
  for (int step = 1; step <= kMaxCornerReroute; ++step) {
    const int j = at + d.dir * step;
    if (j < 0 || j >= np || (d.dir > 0 ? j > limit : j < limit)) break;
    // The segment between j and the point before it (towards the end), and j
    // not on an edge at v.
    if (!onEdgeAtV(line.points[j]) && around(line.points[d.dir > 0 ? j - 1 : j].face)) return j;
  }
  return -1;
}

// An edge of face f at vertex v.
int edgeAt(const Topology& topo, int f, int v) {
  for (int k = 0; k < 3; ++k)
    if (topo.from(3 * f + k) == v) return topo.edge(3 * f + k);
  return -1;
}

// The end d of a line moved onto corner v, the points between it and j (the
// cornerReroute point) dropped: the step from v to j lies in one face. Where
// j is the end itself, the end stays and the line goes on to v.
void rerouteToCorner(const TriangleMesh& mesh, const Topology& topo, const NodeDirection& d, int j,
                     int v, int node, DenseLine* line) {
  const int at = line->node_points[d.index];
  auto& pts = line->points;
  if (j == at) {  // the end stays, and the line goes on to v in the face beyond it
    const int face = beyondEnd(topo, *line, d);
    LinePoint corner;
    corner.position = mesh.positions[v];
    corner.node = node;
    corner.edge = edgeAt(topo, face, v);
    pts[at].node = -1;
    if (d.dir > 0) {
      corner.face = face;
      pts.insert(pts.begin() + at, corner);
      for (int& np : line->node_points)
        if (np >= at) ++np;
      line->node_points[d.index] = at;
    } else {
      pts[at].face = face;
      pts.insert(pts.begin() + at + 1, corner);
      for (int& np : line->node_points)
        if (np > at) ++np;
      line->node_points[d.index] = at + 1;
    }
    return;
  }
  LinePoint end = pts[at];
  end.position = mesh.positions[v];
  end.node = node;
  const int face = pts[d.dir > 0 ? j - 1 : j].face;  // the face of the step, around v
  end.edge = edgeAt(topo, face, v);
  int first, last;  // the range [first, last) of points replaced by the new end
  if (d.dir > 0) {
    end.face = face;
    first = at;
    last = j;
  } else {
    first = j + 1;
    last = at + 1;
  }
  const int removed = last - first - 1;
  pts.erase(pts.begin() + first, pts.begin() + last);
  pts.insert(pts.begin() + first, end);
  for (int& np : line->node_points)
    if (np > first) np -= removed;
  line->node_points[d.index] = first;
}

// Joins the crease line ends `which` (indices into `ends`) at one
// Singularity node on corner vertex v: the first end's node becomes it, the
// others' lines end there too (their own end nodes are left unused, with no
// direction), in counter-clockwise order about the corner's normal.
void joinAtCorner(const TriangleMesh& mesh, const Topology& topo, int v,
                  const std::vector<NodeDirection>& ends, const std::vector<int>& which,
                  LineGraph* graph) {
  const Vec3& p = mesh.positions[v];
  Vec3 normal = Vec3::Zero();
  for (int h : topo.outgoing(v)) {
    const auto& t = mesh.triangles[Topology::face(h)];
    normal += (mesh.positions[t[1]] - mesh.positions[t[0]])
                  .cross(mesh.positions[t[2]] - mesh.positions[t[0]]);
  }
  normal = normal.norm() > 0 ? normal.normalized() : Vec3(0, 0, 1);
  const Vec3 a = std::abs(normal.x()) < 0.9 ? Vec3(1, 0, 0) : Vec3(0, 1, 0);
  const Vec3 u = normal.cross(a).normalized(), w = normal.cross(u);
  const int node = graph->nodeAt(ends[which[0]]);
  std::vector<std::pair<double, NodeDirection>> around;
  for (int k : which) {
    const NodeDirection& d = ends[k];
    DenseLine& line = graph->lines[d.line];
    // The end point moves onto the corner (cornerReroute found where it can
    // leave it); the direction leaves towards the line's next point.
    const int old = line.nodes[d.index];
    if (old != node) {  // left unused: a Singularity node of degree 0
      graph->nodes[old].kind = NodeKind::Singularity;
      graph->nodes[old].around.clear();
      graph->nodes[old].lines = {-1, -1};
    }
    // The join was chosen where cornerReroute found a step; a short line whose
    // other end was re-routed first may have lost it: its end only moves.
    const int step = cornerReroute(mesh, topo, line, d, v);
    if (step >= 0) {
      rerouteToCorner(mesh, topo, d, step, v, node, &line);
    } else {
      line.points[line.node_points[d.index]].position = p;
      line.points[line.node_points[d.index]].node = node;
    }
    line.nodes[d.index] = node;
    const int at = line.node_points[d.index];
    const int next = std::clamp(at + d.dir, 0, static_cast<int>(line.points.size()) - 1);
    const Vec3 towards = line.points[next].position - p;
    around.push_back({std::atan2(towards.dot(w), towards.dot(u)), d});
  }
  std::sort(around.begin(), around.end(),
            [](const auto& x, const auto& y) { return x.first < y.first; });
  LineNode& n = graph->nodes[node];
  n.kind = NodeKind::Singularity;
  n.position = p;
  n.edge = -1;
  n.around.clear();
  for (const auto& e : around) n.around.push_back(e.second);
  n.lines = {around[0].second.line, around[1].second.line};
}

}  // namespace

namespace {

// A corner's join: the crease line ends that come in along its creases.
struct CornerJoin {
  int vertex = -1;
  double crossing_radius = 0;  // where no join holds: how far the crossing moved onto it may be
  std::vector<int> ends;       // indices into the list of crease line ends
};

// Moves the crossing of two crease lines nearest to corner p, within
// `radius`, onto it (where no crease line ends join there).
void moveCrossingOntoCorner(const Vec3& p, double radius, LineGraph* graph) {
  int best = -1;
  double best_d = radius;
  for (int n = 0; n < static_cast<int>(graph->nodes.size()); ++n) {
    const LineNode& node = graph->nodes[n];
    if (node.kind != NodeKind::Crossing) continue;
    if (!graph->lines[node.lines[0]].crease || !graph->lines[node.lines[1]].crease) continue;
    const double dist = (node.position - p).norm();
    if (dist < best_d) {
      best_d = dist;
      best = n;
    }
  }
  if (best >= 0) graph->nodes[best].position = p;
}

// Defects of the extraction of every line: what a join must not add.
int extractionDefects(const LineGraph& graph) {
  const PolygonMeshCheck c = checkPolygonMesh(extractMesh(graph).mesh);
  return c.nonmanifold_edges + c.inconsistent_edges + c.nonmanifold_vertices + c.degenerate_faces;
}

// Corners: the crease lines that end in the singular faces around a corner
// (where three creases meet, the field is singular) join there, at one node
// on the corner; at a corner without such ends the node where two crease
// lines cross next to it moves onto it. A join moves line ends onto the
// corner, which could carry an arc across a line that passes between them:
// the joins are checked together against the extraction of every line, and
// the first one that adds a defect is dropped (binary search), until the
// rest add none; a corner whose join is dropped gets the crossing beside it.
// Of a short line whose two ends come in, only the nearer one joins.
void joinCreasesAtCorners(const TriangleMesh& mesh, const Topology& topo,
                          const CreaseNetwork& network, LineGraph* graph) {
  const int nv = topo.numVertices();
  const std::vector<char>& corner = network.corner;
  std::vector<NodeDirection> ends;  // crease line ends (SingularEnd)
  for (int l = 0; l < static_cast<int>(graph->lines.size()); ++l) {
    const DenseLine& line = graph->lines[l];
    if (!line.crease || line.closed || line.nodes.empty()) continue;
    const int last = static_cast<int>(line.nodes.size()) - 1;
    if (graph->nodes[line.nodes[0]].kind == NodeKind::SingularEnd) ends.push_back({l, 0, +1});
    if (last > 0 && graph->nodes[line.nodes[last]].kind == NodeKind::SingularEnd)
      ends.push_back({l, last, -1});
  }
  std::vector<char> taken(ends.size(), 0);
  std::vector<CornerJoin> joins;
  for (int v = 0; v < nv; ++v) {
    const CreaseNetwork::Halfedges out = network.outgoing(v);
    if (!corner[v] || out.size() < 2) continue;
    const Vec3& p = mesh.positions[v];
    double reach = 0;
    for (int h : out) reach = std::max(reach, (mesh.positions[topo.to(h)] - p).norm());
    // Per crease leaving v, the crease line end within 1.5 edges that comes
    // in along it (its next node lies in the crease's direction).
    CornerJoin join;
    join.vertex = v;
    // Within a line spacing: on a refined working mesh a few edges are far
    // less than the distance between the crease lines' levels.
    join.crossing_radius = std::max(2.0 * reach, graph->spacing);
    for (int h : out) {
      const Vec3 along = (mesh.positions[topo.to(h)] - p).normalized();
      int best_end = -1;
      double best_cos = 0.8;
      for (size_t k = 0; k < ends.size(); ++k) {
        if (taken[k]) continue;
        const NodeDirection& d = ends[k];
        if ((graph->nodes[graph->nodeAt(d)].position - p).norm() > 1.5 * reach) continue;
        const DenseLine& line = graph->lines[d.line];
        const int j = d.index + d.dir;
        if (j < 0 || j >= static_cast<int>(line.nodes.size())) continue;
        if (cornerReroute(mesh, topo, line, d, v) < 0) continue;
        const Vec3 towards = graph->nodes[line.nodes[j]].position - p;
        if (!(towards.norm() > 0)) continue;
        const double c = towards.normalized().dot(along);
        if (c > best_cos) {
          best_cos = c;
          best_end = static_cast<int>(k);
        }
      }
      if (best_end >= 0) {
        join.ends.push_back(best_end);
        taken[best_end] = 1;
      }
    }
    // One line may not come in twice (it would close on itself): of a short
    // line's two ends only the nearer one joins.
    auto distance = [&](int k) {
      return (graph->nodes[graph->nodeAt(ends[k])].position - p).norm();
    };
    for (size_t a = 0; a < join.ends.size();) {
      size_t twin = a + 1;
      while (twin < join.ends.size() && ends[join.ends[twin]].line != ends[join.ends[a]].line)
        ++twin;
      if (twin == join.ends.size()) {
        ++a;
        continue;
      }
      const size_t far = distance(join.ends[a]) > distance(join.ends[twin]) ? a : twin;
      taken[join.ends[far]] = 0;
      join.ends.erase(join.ends.begin() + static_cast<long>(far));
      if (far != a) ++a;  // else the next end moved into a's place: look at it
    }
    if (join.ends.size() >= 2) {
      joins.push_back(std::move(join));
      continue;
    }
    for (int k : join.ends) taken[k] = 0;
    moveCrossingOntoCorner(p, join.crossing_radius, graph);
  }
  if (joins.empty()) return;

  const LineGraph before = *graph;
  const int base = extractionDefects(before);
  auto applied = [&](const std::vector<int>& which) {
    LineGraph g = before;
    for (int j : which) {
      std::vector<int> idx(joins[j].ends.begin(), joins[j].ends.end());
      joinAtCorner(mesh, topo, joins[j].vertex, ends, idx, &g);
    }
    return g;
  };
  std::vector<int> accepted, remaining(joins.size());
  for (size_t j = 0; j < joins.size(); ++j) remaining[j] = static_cast<int>(j);
  while (!remaining.empty()) {
    std::vector<int> all = accepted;
    all.insert(all.end(), remaining.begin(), remaining.end());
    if (extractionDefects(applied(all)) <= base) {
      accepted = std::move(all);
      break;
    }
    // The shortest prefix of `remaining` that adds a defect ends at the bad join.
    int lo = 0, hi = static_cast<int>(remaining.size()) - 1;
    while (lo < hi) {
      const int mid = (lo + hi) / 2;
      std::vector<int> trial = accepted;
      trial.insert(trial.end(), remaining.begin(), remaining.begin() + mid + 1);
      if (extractionDefects(applied(trial)) <= base)
        lo = mid + 1;
      else
        hi = mid;
    }
    accepted.insert(accepted.end(), remaining.begin(), remaining.begin() + lo);
    remaining.erase(remaining.begin(), remaining.begin() + lo + 1);
  }
  *graph = applied(accepted);
  // A corner whose join was dropped gets the crossing beside it instead.
  std::vector<char> joined(joins.size(), 0);
  for (int j : accepted) joined[j] = 1;
  for (size_t j = 0; j < joins.size(); ++j)
    if (!joined[j])
      moveCrossingOntoCorner(mesh.positions[joins[j].vertex], joins[j].crossing_radius, graph);
}

}  // namespace

void markCreaseLines(const TriangleMesh& mesh, const Topology& topo, const CreaseNetwork& network,
                     LineGraph* graph) {
  checkNetwork(topo, network);
  const std::vector<char>& crease_edge = network.edge;
  const int nv = topo.numVertices();
  std::vector<char> on_crease(nv, 0);
  bool any = false;
  for (int e = 0; e < topo.numEdges(); ++e)
    if (crease_edge[e]) {
      const int h = topo.edgeHalfedge(e);
      on_crease[topo.from(h)] = on_crease[topo.to(h)] = 1;
      any = true;
    }
  if (!any) return;
  // Which crease vertex a line point sits on (exactly: the tracing places a
  // level through a vertex at the vertex).
  auto vertexAt = [&](const LinePoint& p) {
    if (p.edge < 0) return -1;
    const int h = topo.edgeHalfedge(p.edge);
    const double near = 1e-3 * (mesh.positions[topo.to(h)] - mesh.positions[topo.from(h)]).norm();
    for (int v : {topo.from(h), topo.to(h)})
      if (on_crease[v] && (mesh.positions[v] - p.position).norm() <= near) return v;
    return -1;
  };
  for (int l = 0; l < static_cast<int>(graph->lines.size()); ++l) {
    DenseLine& line = graph->lines[l];
    if (line.family < 0) continue;
    std::vector<int> visited;
    double along = 0;  // of its pieces between two crease vertices
    int previous = -1;
    for (size_t i = 0; i < line.points.size(); ++i) {
      const int v = vertexAt(line.points[i]);
      if (v >= 0 && (visited.empty() || visited.back() != v)) visited.push_back(v);
      if (v >= 0 && previous >= 0)
        along += (line.points[i].position - line.points[i - 1].position).norm();
      previous = v;
    }
    if (visited.size() < 2) continue;
    line.crease = true;
    line.crease_length = along;
  }

  joinCreasesAtCorners(mesh, topo, network, graph);
  // The nodes on crease lines lie a hair beside the crease (the level is
  // set kLevelOffset above it): onto it exactly, so output vertices on a
  // crease lie on the input's crease curve. So do the crossings of other
  // lines that lie as close (a short piece of a line beside a crease, which
  // passes no crease vertex and is no crease line). The crease edge may be
  // one of the node's face or, where the level passes a crease vertex, one
  // at a corner of it (the face touches the crease at that vertex only).
  // Where the coordinate across a crease changes slowly, a hair of a period
  // is more than 1e-4 of a working edge: the bound is also a thousandth of
  // the line spacing (the cube at 550-800 vertices, uniform, kept 1-5
  // vertices 2e-6 to 2e-5 beside its edges).
  const double tolerance = 1e-3 * graph->spacing;
  for (LineNode& node : graph->nodes) {
    if (node.kind != NodeKind::Crossing || node.face < 0) continue;
    double best = std::numeric_limits<double>::infinity();
    Vec3 onto = node.position;
    auto consider = [&](int h) {
      if (!crease_edge[topo.edge(h)]) return;
      const Vec3& a = mesh.positions[topo.from(h)];
      const Vec3 d = mesh.positions[topo.to(h)] - a;
      const double len2 = d.squaredNorm();
      if (!(len2 > 0)) return;
      const double t = std::clamp((node.position - a).dot(d) / len2, 0.0, 1.0);
      const Vec3 q = a + t * d;
      const double dist = (q - node.position).norm();
      if (dist <= std::max(1e-4 * std::sqrt(len2), tolerance) && dist < best) best = dist, onto = q;
    };
    for (int k = 0; k < 3; ++k) consider(3 * node.face + k);
    if (!(best < std::numeric_limits<double>::infinity()))
      for (int k = 0; k < 3; ++k) {
        const int v = topo.from(3 * node.face + k);
        if (on_crease[v])
          for (int h : topo.outgoing(v)) consider(h);
      }
    node.position = onto;
  }
}

std::vector<char> edgesAtSegments(const TriangleMesh& mesh, const Topology& topo,
                                  const std::vector<std::array<Vec3, 2>>& segments,
                                  double tolerance) {
  std::vector<char> out(topo.numEdges(), 0);
  if (segments.empty()) return out;
  // Vertices by grid cell (cells of `tolerance`, at least a hair of the extent).
  const BoundingBox box = boundingBox(mesh.positions);
  const double cell = std::max(tolerance, 1e-12 * std::max(box.diagonal(), 1e-300));
  auto cellOf = [&](const Vec3& p) {
    const Vec3 q = (p - box.min) / cell;
    return std::array<long long, 3>{static_cast<long long>(std::floor(q.x())),
                                    static_cast<long long>(std::floor(q.y())),
                                    static_cast<long long>(std::floor(q.z()))};
  };
  auto hash = [](const std::array<long long, 3>& c) {
    return (c[0] * 73856093LL) ^ (c[1] * 19349663LL) ^ (c[2] * 83492791LL);
  };
  std::unordered_map<long long, std::vector<int>> grid;
  for (int v = 0; v < mesh.numVertices(); ++v) grid[hash(cellOf(mesh.positions[v]))].push_back(v);
  auto near = [&](const Vec3& p, std::vector<int>* found) {
    found->clear();
    const auto c = cellOf(p);
    for (long long dx = -1; dx <= 1; ++dx)
      for (long long dy = -1; dy <= 1; ++dy)
        for (long long dz = -1; dz <= 1; ++dz) {
          auto it = grid.find(hash({c[0] + dx, c[1] + dy, c[2] + dz}));
          if (it == grid.end()) continue;
          for (int v : it->second)
            if ((mesh.positions[v] - p).norm() <= tolerance &&
                std::find(found->begin(), found->end(), v) == found->end())
              found->push_back(v);
        }
  };
  // Both ways: a boundary vertex has no outgoing halfedge along one of its
  // boundary edges, so the segment's direction must not matter.
  std::vector<int> a, b;
  auto mark = [&](const std::vector<int>& from, const std::vector<int>& to) {
    for (int u : from)
      for (int h : topo.outgoing(u))
        if (std::find(to.begin(), to.end(), topo.to(h)) != to.end()) out[topo.edge(h)] = 1;
  };
  for (const auto& s : segments) {
    near(s[0], &a);
    near(s[1], &b);
    mark(a, b);
    mark(b, a);
  }
  return out;
}

}  // namespace aq
