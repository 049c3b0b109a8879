#include "dipoles.h"

#include <Eigen/Sparse>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <queue>
#include <tuple>
#include <unordered_map>

namespace aq {
namespace {

constexpr double kHalfPi = 1.57079632679489661923;
// Rounds of cancellation (a pair that appears beside a cancelled one).
constexpr int kDipoleRounds = 3;

// Vertex neighbours with their edges, as compressed rows.
struct VertexGraph {
  std::vector<int> start, neighbour, edge;
  VertexGraph(const TriangleMesh& mesh, const Topology& topology) {
    const int nv = mesh.numVertices(), ne = topology.numEdges();
    start.assign(nv + 1, 0);
    for (int e = 0; e < ne; ++e) {
      const int h = topology.edgeHalfedge(e);
      ++start[topology.from(h) + 1];
      ++start[topology.to(h) + 1];
    }
    for (int v = 0; v < nv; ++v) start[v + 1] += start[v];
    neighbour.resize(start[nv]);
    edge.resize(start[nv]);
    std::vector<int> fill(start.begin(), start.end() - 1);
    for (int e = 0; e < ne; ++e) {
      const int h = topology.edgeHalfedge(e);
      const int i = topology.from(h), j = topology.to(h);
      neighbour[fill[i]] = j, edge[fill[i]++] = e;
      neighbour[fill[j]] = i, edge[fill[j]++] = e;
    }
  }
};

// Geodesic distances along edges from the seed vertices, up to radius.
std::unordered_map<int, double> distancesFrom(const TriangleMesh& mesh, const VertexGraph& graph,
                                              const std::vector<int>& seeds, double radius) {
  std::unordered_map<int, double> distance;
  using Entry = std::pair<double, int>;
  std::priority_queue<Entry, std::vector<Entry>, std::greater<Entry>> queue;
  for (int seed : seeds) {
    distance[seed] = 0.0;
    queue.push({0.0, seed});
  }
  while (!queue.empty()) {
    const auto [d, v] = queue.top();
    queue.pop();
    if (d > distance[v]) continue;
    for (int k = graph.start[v]; k < graph.start[v + 1]; ++k) {
      const int u = graph.neighbour[k];
      const double du = d + (mesh.positions[u] - mesh.positions[v]).norm();
      if (du > radius) continue;
      const auto it = distance.find(u);
      if (it != distance.end() && it->second <= du) continue;
      distance[u] = du;
      queue.push({du, u});
    }
  }
  return distance;
}

double faceDistance(const TriangleMesh& mesh, const std::unordered_map<int, double>& distance,
                    int f) {
  double d = std::numeric_limits<double>::infinity();
  for (int c = 0; c < 3; ++c) {
    const auto it = distance.find(mesh.triangles[f][c]);
    if (it != distance.end()) d = std::min(d, it->second);
  }
  return d;
}

// The re-solved region is the pair's ellipse and this many rings of
// vertices around it: only the vertices whose neighbours all lie in the
// region are solved for, and where the mesh is coarse against the field's
// scale the ellipse is a handful of vertices with hardly one free (lilium
// at 2000 vertices: working edges near the pair's separation, 8 vertices
// about a pair 0.6 scales apart, and the pair stayed). Over the 126 rows of
// the shared models (0, 1, 2, 3 rings; and rings only while fewer than 16
// vertices are free): see BENCHMARKS.md, session 28. Default 2.
constexpr int kDipoleRings = 2;

// `vertices` and `rings` rings of their neighbours, sorted.
void growByRings(const VertexGraph& graph, int rings, std::vector<int>* vertices) {
  std::sort(vertices->begin(), vertices->end());
  for (int ring = 0; ring < rings; ++ring) {
    std::vector<int> grown = *vertices;
    for (int v : *vertices)
      for (int k = graph.start[v]; k < graph.start[v + 1]; ++k) grown.push_back(graph.neighbour[k]);
    std::sort(grown.begin(), grown.end());
    grown.erase(std::unique(grown.begin(), grown.end()), grown.end());
    *vertices = std::move(grown);
  }
}

// A singularity with a partner closer than max_distance: a singularity of
// the opposite index (face b), or else a free boundary (b = −1), through
// which a singularity can leave. The vertices around the two (those whose
// distances to them add up to at most their separation plus max_distance:
// an ellipse about the pair) are re-solved.
struct Dipole {
  std::vector<int> vertices;
  int a = -1, b = -1;  // the faces (b = −1: the boundary)
  int index = 0;       // a's index in quarters (b's is −index)
};

std::vector<Dipole> findDipoles(const TriangleMesh& mesh, const Topology& topology,
                                const VertexGraph& graph,
                                const std::vector<FieldSingularity>& singularities,
                                double max_distance) {
  struct Pair {
    double distance;
    int a, b;  // singularities; b = −1 − the boundary vertex
  };
  std::unordered_map<int, int> singularity_of_face;
  for (size_t i = 0; i < singularities.size(); ++i)
    singularity_of_face[singularities[i].face] = static_cast<int>(i);
  auto distancesFromFace = [&](int f) {
    const auto& t = mesh.triangles[f];
    return distancesFrom(mesh, graph, {t[0], t[1], t[2]}, 2.0 * max_distance);
  };
  std::vector<Pair> pairs;
  for (size_t a = 0; a < singularities.size(); ++a) {
    const std::unordered_map<int, double> distance = distancesFromFace(singularities[a].face);
    // The singularities of opposite index found before this one, among the
    // faces the search reached (not every pair: a noisy part has thousands).
    std::vector<int> partners;
    for (const auto& reached : distance)
      for (int h : topology.outgoing(reached.first)) {
        const auto it = singularity_of_face.find(Topology::face(h));
        if (it != singularity_of_face.end() && it->second < static_cast<int>(a) &&
            singularities[it->second].index_quarters == -singularities[a].index_quarters)
          partners.push_back(it->second);
      }
    std::sort(partners.begin(), partners.end());
    partners.erase(std::unique(partners.begin(), partners.end()), partners.end());
    for (int b : partners) {
      const double d = faceDistance(mesh, distance, singularities[b].face);
      if (d < max_distance) pairs.push_back({d, static_cast<int>(a), b});
    }
    Pair boundary{max_distance, static_cast<int>(a), 0};
    for (const auto& [v, d] : distance)  // the nearest, the lowest index of equals
      if (topology.isBoundaryVertex(v) &&
          (d < boundary.distance || (d == boundary.distance && -1 - v > boundary.b)))
        boundary = {d, boundary.a, -1 - v};
    if (boundary.b < 0) pairs.push_back(boundary);
  }
  // Nearest first; a singularity pairs with another before the boundary.
  std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
    return std::make_tuple(x.b < 0, x.distance, x.a, x.b) <
           std::make_tuple(y.b < 0, y.distance, y.a, y.b);
  });
  std::vector<char> used(singularities.size(), 0);
  std::vector<Dipole> dipoles;
  for (const Pair& p : pairs) {
    if (used[p.a] || (p.b >= 0 && used[p.b])) continue;
    used[p.a] = 1;
    if (p.b >= 0) used[p.b] = 1;
    Dipole dipole;
    dipole.a = singularities[p.a].face;
    dipole.b = p.b >= 0 ? singularities[p.b].face : -1;
    dipole.index = singularities[p.a].index_quarters;
    const std::unordered_map<int, double> from_a = distancesFromFace(dipole.a);
    const std::unordered_map<int, double> from_b =
        p.b >= 0 ? distancesFromFace(dipole.b)
                 : distancesFrom(mesh, graph, {-1 - p.b}, 2.0 * max_distance);
    const double reach = p.distance + max_distance;
    for (const auto& [v, da] : from_a) {
      const auto it = from_b.find(v);
      if (it != from_b.end() && da + it->second <= reach) dipole.vertices.push_back(v);
    }
    growByRings(graph, kDipoleRings, &dipole.vertices);
    dipoles.push_back(std::move(dipole));
  }
  return dipoles;
}

// Faces with a corner among the vertices (sorted).
std::vector<int> facesTouching(const Topology& topology, const std::vector<int>& vertices) {
  std::vector<int> faces;
  for (int v : vertices)
    for (int h : topology.outgoing(v)) faces.push_back(Topology::face(h));
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  return faces;
}

int indexSumAmong(const std::vector<int>& face_index, const std::vector<int>& faces) {
  int sum = 0;
  for (int f : faces) sum += std::abs(face_index[f]);
  return sum;
}

std::vector<int> faceIndices(int num_faces, const std::vector<FieldSingularity>& singularities) {
  std::vector<int> index(num_faces, 0);
  for (const FieldSingularity& s : singularities) index[s.face] = s.index_quarters;
  return index;
}

// The halfedges a path of faces from face a to face b crosses (each in the
// face it leaves), through edges both of whose ends may move; b = −1: to the
// boundary, the last halfedge a boundary one. Empty if there is none.
std::vector<int> dualPath(const Topology& topology, int a, int b, const std::vector<char>& free) {
  std::unordered_map<int, int> reached_by;  // face -> halfedge crossed into it (-1: start)
  std::vector<int> queue{a};
  reached_by[a] = -1;
  int end = -1, exit = -1;
  for (size_t q = 0; q < queue.size() && end < 0; ++q) {
    const int f = queue[q];
    for (int c = 0; c < 3 && end < 0; ++c) {
      const int h = 3 * f + c, g = topology.twin(h);
      if (!free[topology.from(h)] || !free[topology.to(h)]) continue;
      if (g < 0) {
        if (b < 0) end = f, exit = h;
        continue;
      }
      const int next = Topology::face(g);
      if (reached_by.count(next)) continue;
      reached_by[next] = h;
      queue.push_back(next);
      if (next == b) end = b;
    }
  }
  std::vector<int> path;
  if (end < 0) return path;
  if (exit >= 0) path.push_back(exit);
  for (int f = end; reached_by[f] >= 0; f = Topology::face(reached_by[f]))
    path.push_back(reached_by[f]);
  std::reverse(path.begin(), path.end());
  return path;
}

// Removes the pair of singular faces a (index q) and b (index −q): the
// period jumps (the matchings) of the field are kept on the vertices'
// edges except across a path of faces from a to b, where they change by −q
// (so a's index and b's fall to 0 and the faces between keep theirs), and
// the angles of the vertices not next to the rest of the mesh (nor fixed)
// are solved for the smoothest field with those jumps. Returns false (and
// changes nothing) if no such path exists.
// Per-vertex flags over the whole mesh, set for a pair's vertices and
// cleared after it (a pair touches a few hundred of the mesh's vertices).
struct Scratch {
  std::vector<char> inside, free;
};

bool cancelPair(const Topology& topology, const VertexGraph& graph, const FieldEnergy& system,
                const std::vector<Vec3>& basis, const std::vector<int>& vertices, int a, int b,
                int q, Scratch* scratch, CrossField* field) {
  std::vector<char>& inside = scratch->inside;
  std::vector<char>& free = scratch->free;
  for (int v : vertices) inside[v] = 1;
  for (int v : vertices) {
    bool interior = !system.fixed[v];
    for (int k = graph.start[v]; k < graph.start[v + 1]; ++k)
      interior = interior && inside[graph.neighbour[k]];
    free[v] = interior;
  }
  const std::vector<int> path = dualPath(topology, a, b, free);
  std::unordered_map<int, int> unknown;
  std::vector<int> order;
  for (int v : vertices)
    if (free[v]) {
      unknown[v] = static_cast<int>(order.size());
      order.push_back(v);
    }
  for (int v : vertices) inside[v] = free[v] = 0;
  if (path.empty()) return false;
  auto angleOf = [&](int v) {
    const Vec3& n = field->normals[v];
    const Vec3& d = field->directions[v];
    return std::atan2(d.dot(n.cross(basis[v])), d.dot(basis[v]));
  };
  // Period jumps p_e of the edges at the unknowns: the field's own, then the path's change.
  std::unordered_map<int, int> jump;
  for (int v : order)
    for (int k = graph.start[v]; k < graph.start[v + 1]; ++k) {
      const int e = graph.edge[k];
      if (jump.count(e)) continue;
      const int h = topology.edgeHalfedge(e);
      const double r =
          angleOf(topology.from(h)) + system.transport_angle[e] - angleOf(topology.to(h));
      jump[e] = static_cast<int>(std::lround(r / kHalfPi));
    }
  for (int h : path) {
    const int e = topology.edge(h);
    jump[e] += topology.edgeHalfedge(e) == h ? -q : q;
  }
  // Σ_e w_e (θ_from + τ_e − θ_to − 90° p_e)² over the edges at the unknowns.
  const int n = static_cast<int>(order.size());
  std::vector<Eigen::Triplet<double>> triplets;
  Eigen::VectorXd rhs = Eigen::VectorXd::Zero(n);
  for (int i = 0; i < n; ++i) {
    const int v = order[i];
    for (int k = graph.start[v]; k < graph.start[v + 1]; ++k) {
      const int u = graph.neighbour[k], e = graph.edge[k];
      const double w = system.weight[e];
      const double c = system.transport_angle[e] - kHalfPi * jump[e];
      const bool from_v = topology.from(topology.edgeHalfedge(e)) == v;
      triplets.emplace_back(i, i, w);
      rhs[i] += from_v ? -w * c : w * c;
      const auto it = unknown.find(u);
      if (it != unknown.end())
        triplets.emplace_back(i, it->second, -w);
      else
        rhs[i] += w * angleOf(u);
    }
  }
  Eigen::SparseMatrix<double> matrix(n, n);
  matrix.setFromTriplets(triplets.begin(), triplets.end());
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver(matrix);
  if (solver.info() != Eigen::Success) return false;
  const Eigen::VectorXd theta = solver.solve(rhs);
  if (!theta.allFinite()) return false;
  for (int i = 0; i < n; ++i) {
    const int v = order[i];
    const Vec3& nv_ = field->normals[v];
    field->directions[v] = std::cos(theta[i]) * basis[v] + std::sin(theta[i]) * nv_.cross(basis[v]);
  }
  return true;
}

}  // namespace

// A pair of opposite singularities closer than a cell is noise at the
// output's scale (two irregular vertices, or a cell that does not close,
// for nothing the output can show). Each pair is cancelled (cancelPair);
// where that leaves no fewer singularities around it, the old field stays.
void cancelDipoles(const TriangleMesh& mesh, const Topology& topology, const FieldEnergy& system,
                   const std::vector<Vec3>& basis, double max_distance, CrossField* field) {
  const VertexGraph graph(mesh, topology);
  Scratch scratch{std::vector<char>(mesh.numVertices(), 0),
                  std::vector<char>(mesh.numVertices(), 0)};
  std::vector<char> attempted(mesh.numVertices(), 0);
  for (int round = 0; round < kDipoleRounds; ++round) {
    const std::vector<Dipole> dipoles =
        findDipoles(mesh, topology, graph, field->singularities, max_distance);
    const std::vector<int> before = faceIndices(mesh.numFaces(), field->singularities);
    std::vector<char> touched(mesh.numVertices(), 0);
    struct Change {
      std::vector<int> vertices, faces;
      std::vector<Vec3> old_directions;
    };
    std::vector<Change> changes;
    for (const Dipole& dipole : dipoles) {
      // One try per place: a pair whose surroundings were tried already, or
      // that overlap another pair's this round, waits (or stays).
      bool skip = false;
      for (int v : dipole.vertices) skip = skip || touched[v] || attempted[v];
      if (skip) continue;
      Change change{dipole.vertices, facesTouching(topology, dipole.vertices), {}};
      for (int v : change.vertices) {
        touched[v] = 1;
        change.old_directions.push_back(field->directions[v]);
      }
      if (cancelPair(topology, graph, system, basis, dipole.vertices, dipole.a, dipole.b,
                     dipole.index, &scratch, field))
        changes.push_back(std::move(change));
    }
    if (changes.empty()) return;
    std::vector<int> changed;
    for (const Change& change : changes)
      changed.insert(changed.end(), change.vertices.begin(), change.vertices.end());
    updateMatchingsAndSingularities(mesh, topology, changed, field);
    const std::vector<int> after = faceIndices(mesh.numFaces(), field->singularities);
    std::vector<int> reverted;
    for (const Change& change : changes) {
      if (indexSumAmong(after, change.faces) < indexSumAmong(before, change.faces)) continue;
      for (size_t i = 0; i < change.vertices.size(); ++i) {
        field->directions[change.vertices[i]] = change.old_directions[i];
        attempted[change.vertices[i]] = 1;
      }
      reverted.insert(reverted.end(), change.vertices.begin(), change.vertices.end());
    }
    if (!reverted.empty()) updateMatchingsAndSingularities(mesh, topology, reverted, field);
  }
}

}  // namespace aq
