// OBJ reader/writer: syntax variants, errors, round trips.
#include <gtest/gtest.h>

#include "errors.h"
#include "io.h"
#include "test_util.h"

using aq::test::bytesOf;

namespace {

aq::TriangleMesh parse(const std::string& text) { return aq::readObj(bytesOf(text), "test.obj"); }

std::string errorOf(const std::string& text) {
  try {
    parse(text);
  } catch (const aq::InvalidInputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(ObjReader, PlainTriangle) {
  const aq::TriangleMesh m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  ASSERT_EQ(m.numVertices(), 3);
  ASSERT_EQ(m.numFaces(), 1);
  EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_DOUBLE_EQ(m.positions[1].x(), 1.0);
}

TEST(ObjReader, NegativeIndicesAreRelative) {
  const aq::TriangleMesh m = parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\nv 1 1 0\nf -3 -1 -2\n");
  ASSERT_EQ(m.numFaces(), 2);
  EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2}));
  EXPECT_EQ(m.triangles[1], (std::array<int, 3>{1, 3, 2}));
}

TEST(ObjReader, CornerForms) {
  const std::string head = "v 0 0 0\nv 1 0 0\nv 0 1 0\nvt 0 0\nvt 1 0\nvt 0 1\nvn 0 0 1\n";
  for (const std::string face : {"f 1/1 2/2 3/3\n", "f 1//1 2//1 3//1\n", "f 1/1/1 2/2/1 3/3/1\n"}) {
    const aq::TriangleMesh m = parse(head + face);
    ASSERT_EQ(m.numFaces(), 1) << face;
    EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2})) << face;
  }
}

TEST(ObjReader, PolygonsAreTriangulated) {
  aq::LoadInfo info;
  const aq::TriangleMesh m = aq::readObj(
      bytesOf("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nf 1 2 3 4\nf 1 4 5\n"), "t.obj", &info);
  EXPECT_EQ(m.numFaces(), 3);
  EXPECT_EQ(info.polygons_triangulated, 1);
  // A pentagon gives 3 triangles.
  EXPECT_EQ(parse("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\n").numFaces(), 3);
}

TEST(ObjReader, CommentsCrlfNoTrailingNewlineScientific) {
  const aq::TriangleMesh m = parse(
      "# a comment\r\nmtllib x.mtl\r\no thing\r\nv 1e-3 -2.5E+2 3.\r\nv 1 0 0 # trailing comment\r\n"
      "v 0 1 0\r\ns off\r\ng group\r\nusemtl m\r\nf 1 2 3");
  ASSERT_EQ(m.numFaces(), 1);
  EXPECT_DOUBLE_EQ(m.positions[0].x(), 1e-3);
  EXPECT_DOUBLE_EQ(m.positions[0].y(), -250.0);
  EXPECT_DOUBLE_EQ(m.positions[0].z(), 3.0);
}

TEST(ObjReader, ExtraVertexComponentsIgnored) {
  // "v x y z w" and vertex colours "v x y z r g b" are both in the wild.
  const aq::TriangleMesh m = parse("v 0 0 0 1\nv 1 0 0 0.5 0.5 0.5\nv 0 1 0\nf 1 2 3\n");
  EXPECT_EQ(m.numVertices(), 3);
}

TEST(ObjReader, ErrorsNameTheFileAndProblem) {
  EXPECT_NE(errorOf("").find("test.obj: empty file"), std::string::npos);
  EXPECT_NE(errorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\n").find("no triangles"), std::string::npos);
  EXPECT_NE(errorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n").find("test.obj:4: face index 4 out of range"),
            std::string::npos);
  EXPECT_NE(errorOf("v 0 0 0\nf 1 -2 1\n").find("out of range"), std::string::npos);
  EXPECT_NE(errorOf("v 0 0\n").find("test.obj:1: malformed vertex"), std::string::npos);
  EXPECT_NE(errorOf("v nan 0 0\n").find("not finite"), std::string::npos);
  EXPECT_NE(errorOf("v inf 0 0\n").find("not finite"), std::string::npos);
  EXPECT_NE(errorOf("v 0 0 0\nv 1 0 0\nf 1 2\n").find("fewer than 3"), std::string::npos);
  EXPECT_NE(errorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 x 3\n").find("malformed face corner 'x'"),
            std::string::npos);
  EXPECT_NE(errorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n").find("malformed face corner '0'"),
            std::string::npos);
  std::string garbage = "PK\x03\x04";
  garbage.push_back('\0');
  garbage += "\xff\xfe binary";
  EXPECT_NE(errorOf(garbage).find("binary data"), std::string::npos);
}

TEST(ObjReader, TriangleLimitIsEnforced) {
  aq::LoadLimits limits;
  limits.max_triangles = 1;
  EXPECT_THROW(aq::readObj(bytesOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"), "t.obj",
                           nullptr, limits),
               aq::ResourceLimitError);
}

TEST(ObjWriter, RoundTripKeepsPolygons) {
  aq::PolygonMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0.5, 0.25}};
  mesh.addFace({0, 1, 2, 3});
  mesh.addFace({1, 4, 2});
  const std::vector<uint8_t> bytes = aq::writeObj(mesh);
  aq::LoadInfo info;
  const aq::TriangleMesh back = aq::readObj(bytes, "round.obj", &info);
  ASSERT_EQ(back.numVertices(), 5);
  EXPECT_EQ(back.numFaces(), 3);
  EXPECT_EQ(info.polygons_triangulated, 1);
  for (int i = 0; i < 5; ++i) EXPECT_LT((back.positions[i] - mesh.positions[i]).norm(), 1e-8);
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("f 1 2 3 4\n"), std::string::npos);
}

TEST(ObjWriter, PolylinesAsLElements) {
  const std::vector<aq::PolylineGroup> groups = {
      {"family0", {{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}}}, {"family1", {{{0, 0, 0}, {0, 1, 0}}}}};
  const std::vector<uint8_t> bytes = aq::writeObjPolylines(groups);
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("g family0\n"), std::string::npos);
  EXPECT_NE(text.find("l 1 2 3\n"), std::string::npos);
  EXPECT_NE(text.find("l 4 5\n"), std::string::npos);
}
