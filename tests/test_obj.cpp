// OBJ reader/writer: syntax variants, errors, round trips.
#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <random>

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
  for (const std::string face :
       {"f 1/1 2/2 3/3\n", "f 1//1 2//1 3//1\n", "f 1/1/1 2/2/1 3/3/1\n"}) {
    const aq::TriangleMesh m = parse(head + face);
    ASSERT_EQ(m.numFaces(), 1) << face;
    EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2})) << face;
  }
}

TEST(ObjReader, PolygonsAreTriangulated) {
  aq::LoadInfo info;
  const aq::TriangleMesh m =
      aq::readObj(bytesOf("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nv -1 0.5 0\nf 1 2 3 4\nf 1 4 5\n"),
                  "t.obj", &info);
  EXPECT_EQ(m.numFaces(), 3);
  EXPECT_EQ(info.polygons_triangulated, 1);
  // A pentagon gives 3 triangles.
  EXPECT_EQ(parse("v 0 0 0\nv 1 0 0\nv 2 1 0\nv 1 2 0\nv 0 1 0\nf 1 2 3 4 5\n").numFaces(), 3);
}

TEST(ObjReader, CommentsCrlfNoTrailingNewlineScientific) {
  const aq::TriangleMesh m = parse(
      "# a comment\r\nmtllib x.mtl\r\no thing\r\nv 1e-3 -2.5E+2 3.\r\nv 1 0 0 # trailing "
      "comment\r\n"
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
  EXPECT_NE(
      errorOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n").find("test.obj:4: face index 4 out of range"),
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

TEST(ObjReader, ByteOrderMarksAndUtf16AreRead) {
  const std::string text = "# caf\u00e9\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  auto same = [](const aq::TriangleMesh& m, const std::string& what) {
    ASSERT_EQ(m.numVertices(), 3) << what;
    ASSERT_EQ(m.numFaces(), 1) << what;
    EXPECT_EQ(m.triangles[0], (std::array<int, 3>{0, 1, 2})) << what;
    EXPECT_DOUBLE_EQ(m.positions[1].x(), 1.0) << what;
  };
  // UTF-8 with its mark: the mark once hid the first vertex's keyword.
  same(parse("\xEF\xBB\xBF" + text.substr(text.find('v'))), "UTF-8 with a byte-order mark");
  // UTF-16 in both byte orders, with the mark ("é" is one code unit).
  for (const bool big : {true, false}) {
    std::vector<uint8_t> bytes =
        big ? std::vector<uint8_t>{0xFE, 0xFF} : std::vector<uint8_t>{0xFF, 0xFE};
    for (size_t i = 0; i < text.size(); ++i) {
      unsigned unit = static_cast<unsigned char>(text[i]);
      if (unit == 0xC3) unit = 0xC0 | (static_cast<unsigned char>(text[++i]) & 0x3F);  // é
      bytes.push_back(static_cast<uint8_t>(big ? unit >> 8 : unit & 0xFF));
      bytes.push_back(static_cast<uint8_t>(big ? unit & 0xFF : unit >> 8));
    }
    same(aq::readObj(bytes, "utf16.obj"), big ? "UTF-16BE" : "UTF-16LE");
    bytes.pop_back();
    EXPECT_THROW(aq::readObj(bytes, "odd.obj"), aq::InvalidInputError);
  }
}

TEST(ObjReader, TriangleLimitIsEnforced) {
  aq::LoadLimits limits;
  limits.max_triangles = 1;
  EXPECT_THROW(aq::readObj(bytesOf("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 2 4 3\n"),
                           "t.obj", nullptr, limits),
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
  const std::vector<aq::PolylineGroup> groups = {{"family0", {{{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}}},
                                                 {"family1", {{{0, 0, 0}, {0, 1, 0}}}}};
  const std::vector<uint8_t> bytes = aq::writeObjPolylines(groups);
  const std::string text(bytes.begin(), bytes.end());
  EXPECT_NE(text.find("g family0\n"), std::string::npos);
  EXPECT_NE(text.find("l 1 2 3\n"), std::string::npos);
  EXPECT_NE(text.find("l 4 5\n"), std::string::npos);
}

TEST(ObjReader, NumbersAreExactlyStrtods) {
  // The reader's fast decimal path must give strtod's correctly rounded value
  // bit for bit, and hand everything else to strtod: short and long mantissas,
  // leading and trailing zeros, exponents inside and outside ±22, signs.
  std::mt19937_64 rng(7);
  std::vector<std::string> numbers = {"0",
                                      "-0",
                                      "+1",
                                      "0.1",
                                      "-0.000",
                                      "1e5",
                                      "1.5E-3",
                                      "2e22",
                                      "2e23",
                                      "1e-22",
                                      "1e-23",
                                      "123456789012345",
                                      "1234567890123456",
                                      "0.30000000000000004",
                                      "7.",
                                      ".5",
                                      "-.25e+2",
                                      "9007199254740993",
                                      "1e-320",
                                      "4.9e-324"};
  for (int i = 0; i < 3000; ++i) {
    std::string t = rng() % 2 ? "-" : "";
    const int int_digits = static_cast<int>(rng() % 8), frac_digits = static_cast<int>(rng() % 12);
    for (int d = 0; d < int_digits; ++d) t += static_cast<char>('0' + rng() % 10);
    if (int_digits == 0) t += "0";
    if (frac_digits > 0) t += ".";
    for (int d = 0; d < frac_digits; ++d) t += static_cast<char>('0' + rng() % 10);
    if (rng() % 4 == 0) t += "e" + std::to_string(static_cast<int>(rng() % 60) - 30);
    numbers.push_back(t);
  }
  std::string text;
  for (size_t i = 0; i + 2 < numbers.size(); i += 3)
    text += "v " + numbers[i] + " " + numbers[i + 1] + " " + numbers[i + 2] + "\n";
  text += "f 1 2 3\n";
  aq::LoadInfo info;
  const aq::TriangleMesh m = aq::readObj(bytesOf(text), "numbers.obj", &info);
  ASSERT_EQ(m.numVertices(), static_cast<int>(numbers.size() / 3));
  for (int v = 0; v < m.numVertices(); ++v)
    for (int c = 0; c < 3; ++c) {
      const std::string& t = numbers[3 * v + c];
      const double expected = std::strtod(t.c_str(), nullptr);
      const double got = m.positions[v][c];
      EXPECT_EQ(std::memcmp(&expected, &got, sizeof got), 0)
          << t << ": " << got << " vs " << expected;
    }
}

namespace {

// A 2 x 1 strip of n x n quads per half, folded by `degrees` along x = 0,
// as OBJ text; marks: "groups" (s 1 / s 2 per half), "normals" (one normal
// per half: the left half's own, the right half's tilted 10° further, as a
// smooth-shaded surface has), "flat" (every triangle its face's own normal),
// or none.
std::string foldedStrip(int n, double degrees, const std::string& marks) {
  const double a = degrees * M_PI / 180.0;
  std::string text;
  char buf[160];
  for (int j = 0; j <= n; ++j)
    for (int i = 0; i <= 2 * n; ++i) {
      const double x = double(i - n) / n, y = double(j) / n;
      if (x <= 0)
        std::snprintf(buf, sizeof buf, "v %.17g %.17g 0\n", x, y);
      else
        std::snprintf(buf, sizeof buf, "v %.17g %.17g %.17g\n", x * std::cos(a), y,
                      x * std::sin(a));
      text += buf;
    }
  const double tilted = a + (marks == "normals" ? 10 * M_PI / 180.0 : 0.0);
  std::snprintf(buf, sizeof buf, "vn 0 0 1\nvn %.17g 0 %.17g\n", -std::sin(tilted),
                std::cos(tilted));
  text += buf;
  auto id = [&](int i, int j) { return j * (2 * n + 1) + i + 1; };
  int flat_normal = 3;
  for (int j = 0; j < n; ++j)
    for (int i = 0; i < 2 * n; ++i) {
      const int side = i < n ? 1 : 2;
      const int q[4] = {id(i, j), id(i + 1, j), id(i + 1, j + 1), id(i, j + 1)};
      for (const auto& t :
           {std::array<int, 3>{q[0], q[1], q[2]}, std::array<int, 3>{q[0], q[2], q[3]}}) {
        if (marks == "groups") text += "s " + std::to_string(side) + "\n";
        int k = marks == "normals" ? side : 0;
        if (marks == "flat") {
          text += side == 1 ? "vn 0 0 1\n"
                            : "vn " + std::to_string(-std::sin(a)) + " 0 " +
                                  std::to_string(std::cos(a)) + "\n";
          k = flat_normal++;
        }
        text += "f";
        for (int v : t) text += " " + std::to_string(v) + (k ? "//" + std::to_string(k) : "");
        text += "\n";
      }
    }
  return text;
}

std::vector<std::array<aq::Vec3, 2>> markedIn(const std::string& text) {
  aq::LoadInfo info;
  aq::readObj(bytesOf(text), "fold.obj", &info);
  return info.marked_edges;
}

}  // namespace

// Smoothing-group borders and normals split along an edge mark it sharp: the
// fold's 4 edges, whatever its angle. Flat shading (every face its own
// normal) marks nothing, and nothing is marked without groups or normals.
TEST(ObjReader, SmoothingGroupsAndSplitNormalsMarkSharpEdges) {
  for (const char* marks : {"groups", "normals"}) {
    const auto edges = markedIn(foldedStrip(4, 20, marks));
    ASSERT_EQ(edges.size(), 4u) << marks;
    for (const auto& e : edges) {
      EXPECT_NEAR(e[0].x(), 0.0, 1e-12) << marks;
      EXPECT_NEAR(e[1].x(), 0.0, 1e-12) << marks;
    }
  }
  EXPECT_TRUE(markedIn(foldedStrip(4, 20, "flat")).empty());
  EXPECT_TRUE(markedIn(foldedStrip(4, 20, "")).empty());
  // One group, one normal: nothing split.
  EXPECT_TRUE(markedIn("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvn 0 0 1\ns 1\n"
                       "f 1//1 2//1 3//1\nf 1//1 3//1 4//1\n")
                  .empty());
}

// Flat shading of a curved surface (every triangle its own normal) splits the
// normals at every edge: that says no more than the geometry, and marks none.
TEST(ObjReader, FlatShadingMarksNothing) {
  std::string text;
  const int n = 12;
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * i / n;
    text += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
    text += "v " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 1\n";
  }
  for (int i = 0; i < n; ++i) {
    const double a = 2 * M_PI * (i + 0.5) / n;
    text += "vn " + std::to_string(std::cos(a)) + " " + std::to_string(std::sin(a)) + " 0\n";
  }
  for (int i = 0; i < n; ++i) {
    const int a = 2 * i + 1, b = 2 * i + 2, c = 2 * ((i + 1) % n) + 1, d = 2 * ((i + 1) % n) + 2;
    const std::string k = "//" + std::to_string(i + 1);
    text += "f " + std::to_string(a) + k + " " + std::to_string(c) + k + " " + std::to_string(d) +
            k + "\n";
    text += "f " + std::to_string(a) + k + " " + std::to_string(d) + k + " " + std::to_string(b) +
            k + "\n";
  }
  EXPECT_TRUE(markedIn(text).empty());
}
