// Halfedge connectivity of a manifold, consistently oriented triangle mesh
// (the output of clean()). Halfedge h = 3 f + i runs from corner i of face f
// to corner (i + 1) % 3; its twin runs the other way, or is -1 on a boundary.
#pragma once

#include <vector>

#include "mesh.h"

namespace aq {

class Topology {
 public:
  /// Builds connectivity. Throws InvalidInputError when the mesh is not
  /// edge-manifold or not consistently oriented.
  explicit Topology(const TriangleMesh& mesh);
  Topology() = default;  // no vertices, no faces

  int numVertices() const { return num_vertices_; }
  int numFaces() const { return static_cast<int>(twin_.size()) / 3; }
  int numHalfedges() const { return static_cast<int>(twin_.size()); }
  int numEdges() const { return static_cast<int>(edge_halfedge_.size()); }

  static int face(int h) { return h / 3; }
  static int next(int h) { return h - h % 3 + (h % 3 + 1) % 3; }
  static int prev(int h) { return h - h % 3 + (h % 3 + 2) % 3; }
  int twin(int h) const { return twin_[h]; }
  int from(int h) const { return from_[h]; }
  int to(int h) const { return from_[next(h)]; }
  int edge(int h) const { return edge_of_[h]; }
  /// A halfedge of edge e (the one with the smaller index; twin may be -1).
  int edgeHalfedge(int e) const { return edge_halfedge_[e]; }
  bool isBoundaryEdge(int e) const { return twin_[edge_halfedge_[e]] < 0; }
  /// An outgoing halfedge of v; for boundary vertices the boundary one (no
  /// twin), where the counter-clockwise fan starts. -1 if isolated.
  int vertexHalfedge(int v) const { return vertex_halfedge_[v]; }
  bool isBoundaryVertex(int v) const {
    const int h = vertex_halfedge_[v];
    return h >= 0 && twin_[h] < 0;
  }

  /// Outgoing halfedges of v in counter-clockwise order.
  std::vector<int> outgoing(int v) const;
  /// Vertex neighbours of v (one per outgoing halfedge plus the last boundary one).
  std::vector<int> neighbours(int v) const;

  /// Connected component id per face, and their count.
  const std::vector<int>& faceComponent() const { return face_component_; }
  int numComponents() const { return num_components_; }
  /// Boundary loops as halfedge cycles.
  const std::vector<std::vector<int>>& boundaryLoops() const { return boundary_loops_; }
  int numBoundaryEdges() const;

 private:
  int num_vertices_ = 0;
  std::vector<int> from_;
  std::vector<int> twin_;
  std::vector<int> edge_of_;
  std::vector<int> edge_halfedge_;
  std::vector<int> vertex_halfedge_;
  std::vector<int> face_component_;
  int num_components_ = 0;
  std::vector<std::vector<int>> boundary_loops_;
};

/// Euler characteristic V - E + F of a polygon mesh, counting only referenced vertices.
int eulerCharacteristic(const PolygonMesh& mesh);

/// Validity report of a polygon mesh (used to check every output).
struct PolygonMeshCheck {
  int referenced_vertices = 0;
  int edges = 0;
  int faces = 0;
  int boundary_edges = 0;
  int nonmanifold_edges = 0;      // edges with more than two faces
  int inconsistent_edges = 0;     // two faces traverse the edge in the same direction
  int nonmanifold_vertices = 0;   // more than one fan of faces around the vertex
  int degenerate_faces = 0;       // repeated vertex in a face, or fewer than 3 vertices
  int components = 0;
  int boundary_loops = 0;
  int euler_characteristic = 0;
  bool valid() const {
    return nonmanifold_edges == 0 && inconsistent_edges == 0 && nonmanifold_vertices == 0 &&
           degenerate_faces == 0;
  }
};

PolygonMeshCheck checkPolygonMesh(const PolygonMesh& mesh);

}  // namespace aq
