// Halfedge connectivity and the polygon-mesh validity check.
#include <gtest/gtest.h>

#include "errors.h"
#include "shapes.h"
#include "topology.h"

TEST(Topology, ClosedSphere) {
  const aq::TriangleMesh m = aq::shapes::icosphere(2);
  const aq::Topology t(m);
  EXPECT_EQ(t.numVertices() - t.numEdges() + t.numFaces(), 2);
  EXPECT_EQ(t.numComponents(), 1);
  EXPECT_TRUE(t.boundaryLoops().empty());
  for (int h = 0; h < t.numHalfedges(); ++h) {
    ASSERT_GE(t.twin(h), 0);
    EXPECT_EQ(t.twin(t.twin(h)), h);
    EXPECT_EQ(t.from(t.twin(h)), t.to(h));
  }
  // Valence-5 original icosahedron vertices, valence 6 elsewhere.
  EXPECT_EQ(t.outgoing(0).size(), 5u);
  EXPECT_EQ(t.outgoing(20).size(), 6u);
}

TEST(Topology, OutgoingIsCounterClockwiseAndBoundaryFirst) {
  // A fan of 4 triangles around vertex 0 in the plane, open between 4 and 1.
  aq::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-1, 0, 0}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {0, 2, 3}, {0, 3, 4}};
  const aq::Topology t(m);
  EXPECT_TRUE(t.isBoundaryVertex(0));
  const std::vector<int> nb = t.neighbours(0);
  EXPECT_EQ(nb, (std::vector<int>{1, 2, 3, 4}));
  ASSERT_EQ(t.boundaryLoops().size(), 1u);
  EXPECT_EQ(t.boundaryLoops()[0].size(), 5u);
  EXPECT_EQ(t.numBoundaryEdges(), 5);
}

TEST(Topology, TorusAndCylinder) {
  const aq::Topology torus(aq::shapes::torus(2, 0.5, 12, 8));
  EXPECT_EQ(torus.numVertices() - torus.numEdges() + torus.numFaces(), 0);
  const aq::Topology cyl(aq::shapes::cylinder(1, 2, 12, 4));
  EXPECT_EQ(cyl.boundaryLoops().size(), 2u);
  EXPECT_EQ(cyl.numVertices() - cyl.numEdges() + cyl.numFaces(), 0);
}

TEST(Topology, RejectsNonManifoldAndInconsistentMeshes) {
  aq::TriangleMesh fin;
  fin.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}};
  fin.triangles = {{0, 1, 2}, {1, 0, 3}, {0, 1, 4}};
  EXPECT_THROW(aq::Topology{fin}, aq::InvalidInputError);
  aq::TriangleMesh flipped;
  flipped.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}};
  flipped.triangles = {{0, 1, 2}, {0, 3, 2}};
  EXPECT_THROW(aq::Topology{flipped}, aq::InvalidInputError);
  aq::TriangleMesh bowtie;
  bowtie.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {-1, 0, 0}, {-1, -1, 0}};
  bowtie.triangles = {{0, 1, 2}, {0, 3, 4}};
  EXPECT_THROW(aq::Topology{bowtie}, aq::InvalidInputError);
}

TEST(PolygonMeshCheck, QuadCubeAndDefects) {
  aq::PolygonMesh cube;
  for (int i = 0; i < 8; ++i) cube.positions.push_back(aq::Vec3(i & 1, (i >> 1) & 1, (i >> 2) & 1));
  for (const auto& q : std::vector<std::vector<int>>{
           {0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}})
    cube.addFace(q);
  aq::PolygonMeshCheck c = aq::checkPolygonMesh(cube);
  EXPECT_TRUE(c.valid());
  EXPECT_EQ(c.euler_characteristic, 2);
  EXPECT_EQ(c.edges, 12);
  EXPECT_EQ(c.components, 1);
  EXPECT_EQ(c.boundary_edges, 0);

  aq::PolygonMesh open = cube;
  open.offsets.pop_back();  // remove the last face: a square hole
  open.indices.resize(open.offsets.back());
  c = aq::checkPolygonMesh(open);
  EXPECT_EQ(c.boundary_edges, 4);
  EXPECT_EQ(c.boundary_loops, 1);
  EXPECT_EQ(c.euler_characteristic, 1);

  aq::PolygonMesh bad = cube;
  bad.addFace({0, 0, 1});  // degenerate
  bad.addFace({0, 2, 3, 1});  // duplicate: its edges are used three times
  c = aq::checkPolygonMesh(bad);
  EXPECT_EQ(c.degenerate_faces, 1);
  EXPECT_EQ(c.nonmanifold_edges, 4);
  EXPECT_FALSE(c.valid());

  aq::PolygonMesh inconsistent = cube;
  std::reverse(inconsistent.indices.begin(), inconsistent.indices.begin() + 4);
  c = aq::checkPolygonMesh(inconsistent);
  EXPECT_EQ(c.inconsistent_edges, 4);
}
