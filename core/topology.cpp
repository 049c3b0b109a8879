#include "topology.h"

#include <algorithm>
#include <cstdint>
#include <numeric>
#include <string>

#include "edge_sort.h"
#include "union_find.h"
#include "errors.h"

namespace aq {
namespace {

using detail::UnionFind;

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
  for (int h = 0; h < nh; ++h) keys[h] = {detail::undirectedKey(from_[h], to(h)), h};
  detail::sortByEdgeKey(keys, num_vertices_, [](const std::pair<uint64_t, int>& k) { return k.first; });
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
  for (int v = 0; v < num_vertices_; ++v) {
    const int start = vertex_halfedge_[v];
    if (start < 0) continue;
    int count = 0;
    for (int h = start; h >= 0 && count <= valence[v];) {
      ++count;
      h = twin_[prev(h)];
      if (h == start) break;
    }
    if (count != valence[v]) throw InvalidInputError("vertex " + std::to_string(v) + " is not manifold");
  }

  UnionFind uf(nf);
  for (int h = 0; h < nh; ++h)
    if (twin_[h] >= 0) uf.unite(face(h), face(twin_[h]));
  face_component_.assign(nf, -1);
  std::vector<int> root_id(nf, -1);
  for (int f = 0; f < nf; ++f) {
    int& id = root_id[uf.find(f)];
    if (id < 0) id = num_components_++;
    face_component_[f] = id;
  }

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
  // One record per face side, sorted by undirected edge: no hashing.
  struct Use {
    uint64_t key;
    int face;
    int from_corner;  // index into mesh.indices of the side's first vertex
    int to_corner;
  };
  std::vector<Use> uses;
  uses.reserve(mesh.indices.size());
  std::vector<char> referenced(nv, 0);
  for (int f = 0; f < nf; ++f) {
    const int* v = mesh.face(f);
    const int n = mesh.faceSize(f);
    bool degenerate = n < 3;
    for (int i = 0; i < n && !degenerate; ++i) {
      degenerate |= v[i] < 0 || v[i] >= nv;
      for (int j = i + 1; j < n && !degenerate; ++j) degenerate |= v[i] == v[j];
    }
    check.degenerate_faces += degenerate;
    if (degenerate) continue;
    for (int i = 0; i < n; ++i) {
      referenced[v[i]] = 1;
      const uint64_t a = static_cast<uint32_t>(v[i]), b = static_cast<uint32_t>(v[(i + 1) % n]);
      uses.push_back({std::min(a, b) << 32 | std::max(a, b), f, mesh.offsets[f] + i,
                      mesh.offsets[f] + (i + 1) % n});
    }
  }
  detail::sortByEdgeKey(uses, nv, [](const Use& u) { return u.key; });
  check.referenced_vertices = static_cast<int>(std::count(referenced.begin(), referenced.end(), 1));
  UnionFind faces_uf(std::max(nf, 1));
  UnionFind corners_uf(static_cast<int>(mesh.indices.size()) + 1);
  UnionFind boundary_uf(nv + 1);
  std::vector<char> on_boundary(nv, 0);
  for (size_t i = 0; i < uses.size();) {
    size_t j = i;
    while (j < uses.size() && uses[j].key == uses[i].key) ++j;
    ++check.edges;
    const size_t count = j - i;
    if (count == 1) {
      ++check.boundary_edges;
      const int a = mesh.indices[uses[i].from_corner], b = mesh.indices[uses[i].to_corner];
      boundary_uf.unite(a, b);
      on_boundary[a] = on_boundary[b] = 1;
    } else if (count == 2) {
      const Use& u = uses[i];
      const Use& w = uses[i + 1];
      faces_uf.unite(u.face, w.face);
      if (mesh.indices[u.from_corner] == mesh.indices[w.from_corner]) {
        ++check.inconsistent_edges;
        corners_uf.unite(u.from_corner, w.from_corner);
        corners_uf.unite(u.to_corner, w.to_corner);
      } else {
        corners_uf.unite(u.from_corner, w.to_corner);
        corners_uf.unite(u.to_corner, w.from_corner);
      }
    } else {
      ++check.nonmanifold_edges;
      for (size_t k = i + 1; k < j; ++k) faces_uf.unite(uses[i].face, uses[k].face);
    }
    i = j;
  }
  // A vertex is manifold when all its corners form one fan (one union class).
  std::vector<int> fan_root(nv, -1);
  std::vector<char> counted(nv, 0);
  for (int f = 0; f < nf; ++f) {
    if (mesh.faceSize(f) < 3) continue;
    for (int c = mesh.offsets[f]; c < mesh.offsets[f + 1]; ++c) {
      const int v = mesh.indices[c];
      if (v < 0 || v >= nv) continue;
      const int root = corners_uf.find(c);
      if (fan_root[v] < 0) fan_root[v] = root;
      else if (fan_root[v] != root && !counted[v]) {
        counted[v] = 1;
        ++check.nonmanifold_vertices;
      }
    }
  }
  std::vector<char> seen(std::max(nf, nv) + 1, 0);
  for (int f = 0; f < nf; ++f) {
    const int r = faces_uf.find(f);
    if (!seen[r]) {
      seen[r] = 1;
      ++check.components;
    }
  }
  std::fill(seen.begin(), seen.end(), 0);
  for (int v = 0; v < nv; ++v) {
    if (!on_boundary[v]) continue;
    const int r = boundary_uf.find(v);
    if (!seen[r]) {
      seen[r] = 1;
      ++check.boundary_loops;
    }
  }
  check.euler_characteristic = check.referenced_vertices - check.edges + (nf - check.degenerate_faces);
  return check;
}

}  // namespace aq
