#include "topology.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>
#include <unordered_map>

#include "errors.h"

namespace aq {
namespace {

struct UnionFind {
  std::vector<int> parent;
  explicit UnionFind(int n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  int find(int x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  }
  void unite(int a, int b) { parent[find(a)] = find(b); }
};

}  // namespace

Topology::Topology(const TriangleMesh& mesh) : num_vertices_(mesh.numVertices()) {
  const int nf = mesh.numFaces();
  const int nh = 3 * nf;
  from_.resize(nh);
  twin_.assign(nh, -1);
  edge_of_.assign(nh, -1);
  for (int f = 0; f < nf; ++f)
    for (int i = 0; i < 3; ++i) from_[3 * f + i] = mesh.triangles[f][i];

  // Pair halfedges by sorting on their undirected key.
  std::vector<std::pair<uint64_t, int>> keys(nh);
  for (int h = 0; h < nh; ++h) {
    const uint64_t a = static_cast<uint32_t>(from_[h]);
    const uint64_t b = static_cast<uint32_t>(to(h));
    keys[h] = {std::min(a, b) << 32 | std::max(a, b), h};
  }
  std::sort(keys.begin(), keys.end());
  for (size_t i = 0; i < keys.size();) {
    size_t j = i;
    while (j < keys.size() && keys[j].first == keys[i].first) ++j;
    const int e = static_cast<int>(edge_halfedge_.size());
    if (j - i > 2)
      throw InvalidInputError("edge shared by " + std::to_string(j - i) + " faces (not manifold)");
    const int h0 = keys[i].second;
    edge_halfedge_.push_back(h0);
    edge_of_[h0] = e;
    if (j - i == 2) {
      const int h1 = keys[i + 1].second;
      if (from_[h0] == from_[h1]) throw InvalidInputError("faces not consistently oriented");
      twin_[h0] = h1;
      twin_[h1] = h0;
      edge_of_[h1] = e;
    }
    i = j;
  }

  // Vertex halfedges: prefer a boundary one, where the counter-clockwise fan starts.
  vertex_halfedge_.assign(num_vertices_, -1);
  for (int h = 0; h < nh; ++h) {
    const int v = from_[h];
    if (vertex_halfedge_[v] < 0 || twin_[h] < 0) vertex_halfedge_[v] = h;
  }
  // Reject non-manifold vertices: the fan from vertexHalfedge must reach every face.
  std::vector<int> valence(num_vertices_, 0);
  for (int h = 0; h < nh; ++h) ++valence[from_[h]];
  for (int v = 0; v < num_vertices_; ++v)
    if (vertex_halfedge_[v] >= 0 && static_cast<int>(outgoing(v).size()) != valence[v])
      throw InvalidInputError("vertex " + std::to_string(v) + " is not manifold");

  UnionFind uf(nf);
  for (int h = 0; h < nh; ++h)
    if (twin_[h] >= 0) uf.unite(face(h), face(twin_[h]));
  face_component_.assign(nf, -1);
  std::unordered_map<int, int> root_id;
  for (int f = 0; f < nf; ++f) {
    auto it = root_id.emplace(uf.find(f), static_cast<int>(root_id.size())).first;
    face_component_[f] = it->second;
  }
  num_components_ = static_cast<int>(root_id.size());

  // Boundary loops: follow boundary halfedges; the next boundary halfedge
  // leaving to(h) is found by rotating around to(h).
  std::vector<char> visited(nh, 0);
  for (int h = 0; h < nh; ++h) {
    if (twin_[h] >= 0 || visited[h]) continue;
    std::vector<int> loop;
    int cur = h;
    while (!visited[cur]) {
      visited[cur] = 1;
      loop.push_back(cur);
      int n = next(cur);
      while (twin_[n] >= 0) n = next(twin_[n]);
      cur = n;
    }
    boundary_loops_.push_back(std::move(loop));
  }
}

std::vector<int> Topology::outgoing(int v) const {
  std::vector<int> result;
  const int start = vertex_halfedge_[v];
  if (start < 0) return result;
  int h = start;
  do {
    result.push_back(h);
    const int t = twin_[prev(h)];  // next outgoing halfedge counter-clockwise
    if (t < 0) break;
    h = t;
  } while (h != start);
  return result;
}

std::vector<int> Topology::neighbours(int v) const {
  std::vector<int> result;
  const std::vector<int> out = outgoing(v);
  for (int h : out) result.push_back(to(h));
  if (!out.empty() && twin_[prev(out.back())] < 0) result.push_back(from_[prev(out.back())]);
  return result;
}

int Topology::numBoundaryEdges() const {
  int count = 0;
  for (int h : edge_halfedge_) count += twin_[h] < 0;
  return count;
}

int eulerCharacteristic(const PolygonMesh& mesh) { return checkPolygonMesh(mesh).euler_characteristic; }

PolygonMeshCheck checkPolygonMesh(const PolygonMesh& mesh) {
  PolygonMeshCheck check;
  const int nv = mesh.numVertices();
  const int nf = mesh.numFaces();
  check.faces = nf;
  std::vector<char> referenced(nv, 0);
  // Directed edges: key (min,max) -> list of (face, forward?).
  struct Use {
    int face;
    bool forward;
  };
  std::unordered_map<uint64_t, std::vector<Use>> edges;
  edges.reserve(mesh.indices.size());
  for (int f = 0; f < nf; ++f) {
    const int* v = mesh.face(f);
    const int n = mesh.faceSize(f);
    bool degenerate = n < 3;
    for (int i = 0; i < n; ++i) {
      if (v[i] < 0 || v[i] >= nv) {
        degenerate = true;
        continue;
      }
      referenced[v[i]] = 1;
      for (int j = i + 1; j < n; ++j) degenerate |= v[i] == v[j];
    }
    check.degenerate_faces += degenerate;
    if (degenerate) continue;
    for (int i = 0; i < n; ++i) {
      const uint64_t a = static_cast<uint32_t>(v[i]), b = static_cast<uint32_t>(v[(i + 1) % n]);
      edges[std::min(a, b) << 32 | std::max(a, b)].push_back({f, a < b});
    }
  }
  check.referenced_vertices = static_cast<int>(std::count(referenced.begin(), referenced.end(), 1));
  check.edges = static_cast<int>(edges.size());
  UnionFind faces_uf(std::max(nf, 1));
  // Per vertex, union the incident faces that are joined through a manifold edge
  // at that vertex, to count fans.
  std::unordered_map<uint64_t, int> corner_id;  // (vertex, face) -> corner index
  std::vector<int> corner_vertex;
  auto corner = [&](int vtx, int f) {
    const uint64_t key = static_cast<uint64_t>(vtx) << 32 | static_cast<uint32_t>(f);
    auto it = corner_id.emplace(key, static_cast<int>(corner_vertex.size()));
    if (it.second) corner_vertex.push_back(vtx);
    return it.first->second;
  };
  std::vector<std::pair<int, int>> corner_links;
  for (const auto& [key, uses] : edges) {
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    for (const Use& u : uses) {
      corner(a, u.face);
      corner(b, u.face);
    }
    if (uses.size() == 1) {
      ++check.boundary_edges;
    } else if (uses.size() == 2) {
      if (uses[0].forward == uses[1].forward) ++check.inconsistent_edges;
      faces_uf.unite(uses[0].face, uses[1].face);
      corner_links.push_back({corner(a, uses[0].face), corner(a, uses[1].face)});
      corner_links.push_back({corner(b, uses[0].face), corner(b, uses[1].face)});
    } else {
      ++check.nonmanifold_edges;
      for (size_t i = 1; i < uses.size(); ++i) faces_uf.unite(uses[0].face, uses[i].face);
    }
  }
  UnionFind corners_uf(static_cast<int>(corner_vertex.size()) + 1);
  for (auto [c0, c1] : corner_links) corners_uf.unite(c0, c1);
  std::vector<int> fans(nv, 0);
  std::vector<char> root_seen(corner_vertex.size(), 0);
  for (size_t c = 0; c < corner_vertex.size(); ++c) {
    const int r = corners_uf.find(static_cast<int>(c));
    if (!root_seen[r]) {
      root_seen[r] = 1;
      ++fans[corner_vertex[c]];
    }
  }
  for (int v = 0; v < nv; ++v) check.nonmanifold_vertices += fans[v] > 1;
  std::vector<char> comp_seen(std::max(nf, 1), 0);
  for (int f = 0; f < nf; ++f) {
    const int r = faces_uf.find(f);
    if (!comp_seen[r]) {
      comp_seen[r] = 1;
      ++check.components;
    }
  }
  // Boundary loops: boundary edges form cycles; count connected components of
  // the boundary-edge graph split at vertices (one loop per cycle is exact when
  // boundary vertices are manifold, which valid() requires).
  std::unordered_map<int, std::vector<int>> boundary_adj;
  for (const auto& [key, uses] : edges) {
    if (uses.size() != 1) continue;
    const int a = static_cast<int>(key >> 32), b = static_cast<int>(key & 0xffffffffu);
    boundary_adj[a].push_back(b);
    boundary_adj[b].push_back(a);
  }
  UnionFind bnd_uf(nv + 1);
  for (const auto& [a, nbrs] : boundary_adj)
    for (int b : nbrs) bnd_uf.unite(a, b);
  std::vector<char> bnd_seen(nv + 1, 0);
  for (const auto& [a, nbrs] : boundary_adj) {
    const int r = bnd_uf.find(a);
    if (!bnd_seen[r]) {
      bnd_seen[r] = 1;
      ++check.boundary_loops;
    }
  }
  check.euler_characteristic = check.referenced_vertices - check.edges + (nf - check.degenerate_faces);
  return check;
}

}  // namespace aq
