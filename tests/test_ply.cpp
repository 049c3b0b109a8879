// PLY reader: ASCII and both binary byte orders, any numeric types, extra
// properties and elements skipped, and a clear error for lying headers and
// truncated bodies.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstring>

#include "errors.h"
#include "io.h"
#include "test_util.h"

namespace {

using aq::test::bytesOf;

// Unit cube: 8 vertices, 6 quads (outward).
const double kCube[8][3] = {{0, 0, 0}, {0, 0, 1}, {0, 1, 1}, {0, 1, 0},
                            {1, 0, 0}, {1, 0, 1}, {1, 1, 1}, {1, 1, 0}};
const int kCubeFaces[6][4] = {{0, 1, 2, 3}, {7, 6, 5, 4}, {0, 4, 5, 1},
                              {1, 5, 6, 2}, {2, 6, 7, 3}, {3, 7, 4, 0}};

std::string asciiCube(const std::string& newline = "\n") {
  std::string s = "ply" + newline + "format ascii 1.0" + newline + "comment a cube" + newline +
                  "element vertex 8" + newline + "property float x" + newline + "property float y" +
                  newline + "property float z" + newline + "property uchar red" + newline +
                  "element face 6" + newline + "property list uchar int vertex_indices" + newline +
                  "end_header" + newline;
  for (const auto& v : kCube)
    s += std::to_string(int(v[0])) + " " + std::to_string(int(v[1])) + " " +
         std::to_string(int(v[2])) + " 255" + newline;
  for (const auto& f : kCubeFaces)
    s += "4 " + std::to_string(f[0]) + " " + std::to_string(f[1]) + " " + std::to_string(f[2]) +
         " " + std::to_string(f[3]) + newline;
  return s;
}

// Appends v as `type` in the byte order given.
void put(std::vector<uint8_t>& out, const std::string& type, double v, bool big_endian) {
  uint8_t raw[8];
  size_t n = 0;
  auto store = [&](auto x) {
    n = sizeof x;
    std::memcpy(raw, &x, n);
  };
  if (type == "char") store(int8_t(v));
  if (type == "uchar") store(uint8_t(v));
  if (type == "short") store(int16_t(v));
  if (type == "ushort") store(uint16_t(v));
  if (type == "int") store(int32_t(v));
  if (type == "uint") store(uint32_t(v));
  if (type == "float") store(float(v));
  if (type == "double") store(double(v));
  if (big_endian) std::reverse(raw, raw + n);
  out.insert(out.end(), raw, raw + n);
}

// The cube in binary with the given coordinate / count / index types, an
// extra vertex property, an extra list in the face element and extra
// elements before and after the faces.
std::vector<uint8_t> binaryCube(bool big_endian, const std::string& coordinate,
                                const std::string& count, const std::string& index) {
  const std::string header =
      "ply\nformat " + std::string(big_endian ? "binary_big_endian" : "binary_little_endian") +
      " 1.0\nelement vertex 8\nproperty short flags\nproperty " + coordinate + " z\nproperty " +
      coordinate + " y\nproperty " + coordinate +
      " x\nelement material 2\nproperty list uchar float colour\nproperty int id\n"
      "element face 6\nproperty uchar flags\nproperty list " +
      count + " " + index + " vertex_indices\nproperty list uchar float texcoord\n" +
      "element edge 1\nproperty int vertex1\nproperty int vertex2\nend_header\n";
  std::vector<uint8_t> out(header.begin(), header.end());
  for (const auto& v : kCube) {
    put(out, "short", -7, big_endian);
    for (int k = 2; k >= 0; --k) put(out, coordinate, v[k], big_endian);
  }
  for (int m = 0; m < 2; ++m) {
    put(out, "uchar", 3, big_endian);
    for (int k = 0; k < 3; ++k) put(out, "float", 0.5, big_endian);
    put(out, "int", m, big_endian);
  }
  for (const auto& f : kCubeFaces) {
    put(out, "uchar", 1, big_endian);
    put(out, count, 4, big_endian);
    for (int c : f) put(out, index, c, big_endian);
    put(out, "uchar", 2, big_endian);
    put(out, "float", 0.25, big_endian);
    put(out, "float", 0.75, big_endian);
  }
  put(out, "int", 0, big_endian);
  put(out, "int", 1, big_endian);
  return out;
}

void expectCube(const aq::TriangleMesh& m, const std::string& what) {
  ASSERT_EQ(m.numVertices(), 8) << what;
  ASSERT_EQ(m.numFaces(), 12) << what;
  for (int v = 0; v < 8; ++v)
    EXPECT_EQ(m.positions[v], aq::Vec3(kCube[v][0], kCube[v][1], kCube[v][2])) << what;
  // Fan triangulation of each quad, in file order.
  for (int f = 0; f < 6; ++f) {
    const std::array<int, 3> a{kCubeFaces[f][0], kCubeFaces[f][1], kCubeFaces[f][2]};
    const std::array<int, 3> b{kCubeFaces[f][0], kCubeFaces[f][2], kCubeFaces[f][3]};
    EXPECT_EQ(m.triangles[2 * f], a) << what;
    EXPECT_EQ(m.triangles[2 * f + 1], b) << what;
  }
}

std::string errorOf(const std::vector<uint8_t>& bytes, const std::string& name = "scan.ply") {
  try {
    aq::readPly(bytes, name);
  } catch (const aq::Error& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(PlyReader, AsciiCube) {
  aq::LoadInfo info;
  expectCube(aq::readPly(bytesOf(asciiCube()), "cube.ply", &info), "ascii");
  EXPECT_EQ(info.polygons_triangulated, 6);
  expectCube(aq::readPly(bytesOf(asciiCube("\r\n")), "cube.ply"), "ascii crlf");
  std::string no_final_newline = asciiCube();
  no_final_newline.pop_back();
  expectCube(aq::readPly(bytesOf(no_final_newline), "cube.ply"), "no final newline");
  EXPECT_EQ(aq::detectFormat(bytesOf(asciiCube())), aq::MeshFormat::Ply);
}

TEST(PlyReader, BinaryCubeInEveryByteOrderAndType) {
  for (bool big : {false, true})
    for (const char* coordinate : {"float", "double", "char", "uchar", "short", "int", "uint"})
      for (const auto& [count, index] : {std::pair<const char*, const char*>{"uchar", "int"},
                                         {"uchar", "uint"},
                                         {"ushort", "ushort"},
                                         {"int", "uchar"},
                                         {"uint", "short"},
                                         {"char", "int"}}) {
        const std::string what =
            std::string(big ? "BE " : "LE ") + coordinate + " " + count + " " + index;
        expectCube(aq::readPly(binaryCube(big, coordinate, count, index), "cube.ply"), what);
      }
}

TEST(PlyReader, FacesBeforeVerticesAndShortFacesSkipped) {
  const std::string text =
      "ply\nformat ascii 1.0\nelement face 3\nproperty list uchar int vertex_index\n"
      "element vertex 3\nproperty double x\nproperty double y\nproperty double z\nend_header\n"
      "3 0 1 2\n2 0 1\n0\n0 0 0\n1 0 0\n0 1 0\n";
  aq::LoadInfo info;
  const aq::TriangleMesh m = aq::readPly(bytesOf(text), "t.ply", &info);
  EXPECT_EQ(m.numFaces(), 1);
  EXPECT_EQ(m.numVertices(), 3);
  EXPECT_EQ(m.positions[1], aq::Vec3(1, 0, 0));
  EXPECT_EQ(info.skipped_faces, 2);
}

TEST(PlyReader, LyingHeadersAndTruncatedBodies) {
  const std::vector<uint8_t> binary = binaryCube(false, "float", "uchar", "int");
  // Truncated anywhere in the body: a clear error, never a crash.
  const size_t body = std::string(binary.begin(), binary.end()).find("end_header\n") + 11;
  for (size_t cut = body; cut < binary.size(); cut += 7) {
    const std::string e = errorOf(std::vector<uint8_t>(binary.begin(), binary.begin() + cut));
    EXPECT_NE(e.find("scan.ply: "), std::string::npos) << cut;
    EXPECT_TRUE(e.find("truncated") != std::string::npos ||
                e.find("announces") != std::string::npos)
        << cut << ": " << e;
  }
  // A count past the file, checked before anything is allocated.
  std::string huge = asciiCube();
  huge.replace(huge.find("vertex 8"), 8, "vertex 4000000000");
  EXPECT_NE(errorOf(bytesOf(huge)).find("announces 4000000000 vertex elements"), std::string::npos)
      << errorOf(bytesOf(huge));
  std::string faces = asciiCube();
  faces.replace(faces.find("face 6"), 6, "face 600");
  EXPECT_NE(errorOf(bytesOf(faces)).find("announces 600 face elements"), std::string::npos);
  // A list length past the file (binary uint count 4294967295).
  std::vector<uint8_t> long_list = binaryCube(false, "float", "uint", "int");
  const std::string as_text(long_list.begin(), long_list.end());
  const size_t first_face = as_text.find("end_header\n") + 11 + 8 * (2 + 12) + 2 * (1 + 12 + 4);
  std::fill(long_list.begin() + first_face + 1, long_list.begin() + first_face + 5, 0xFF);
  EXPECT_NE(errorOf(long_list).find("truncated"), std::string::npos) << errorOf(long_list);
  // Malformed header lines.
  std::string count = asciiCube();
  count.replace(count.find("vertex 8"), 8, "vertex -8");
  EXPECT_NE(errorOf(bytesOf(count)).find("not a non-negative integer"), std::string::npos);
  std::string no_end = asciiCube();
  no_end.resize(no_end.find("end_header"));
  EXPECT_NE(errorOf(bytesOf(no_end)).find("no 'end_header'"), std::string::npos);
  std::string format = asciiCube();
  format.replace(format.find("ascii"), 5, "utf16");
  EXPECT_NE(errorOf(bytesOf(format)).find("unknown PLY format"), std::string::npos);
  std::string type = asciiCube();
  type.replace(type.find("float x"), 5, "half");
  EXPECT_NE(errorOf(bytesOf(type)).find("scan.ply:5: malformed 'property' line"), std::string::npos)
      << errorOf(bytesOf(type));
  EXPECT_NE(errorOf(bytesOf("plyx\n")).find("not a PLY file"), std::string::npos);
  EXPECT_NE(errorOf({}).find("empty file"), std::string::npos);
}

TEST(PlyReader, BadContentIsNamed) {
  std::string index = asciiCube();
  index.replace(index.rfind("4 3 7 4 0"), 9, "4 3 7 4 8");
  EXPECT_NE(errorOf(bytesOf(index)).find("face 5 has vertex index 8 out of range (8 vertices)"),
            std::string::npos)
      << errorOf(bytesOf(index));
  std::string negative = asciiCube();
  negative.replace(negative.rfind("4 3 7 4 0"), 9, "4 3 7 4 -1");
  EXPECT_NE(errorOf(bytesOf(negative)).find("out of range"), std::string::npos);
  std::string nan = asciiCube();
  nan.replace(nan.find("\n0 0 0 255") + 1, 1, "nan");
  EXPECT_NE(errorOf(bytesOf(nan)).find("not finite"), std::string::npos) << errorOf(bytesOf(nan));
  std::string word = asciiCube();
  word.replace(word.find("\n0 0 1 255") + 1, 1, "zero");
  EXPECT_NE(errorOf(bytesOf(word)).find("malformed number 'zero'"), std::string::npos);
  const std::string points =
      "ply\nformat ascii 1.0\nelement vertex 1\nproperty float x\nproperty float y\n"
      "property float z\nend_header\n0 0 0\n";
  EXPECT_NE(errorOf(bytesOf(points)).find("no faces"), std::string::npos);
  std::string no_z = points;
  no_z.replace(no_z.find("float z"), 7, "float w");
  EXPECT_NE(errorOf(bytesOf(no_z)).find("no scalar 'z'"), std::string::npos);
}

TEST(PlyReader, LimitsAsForObj) {
  aq::LoadLimits limits;
  limits.max_triangles = 11;
  EXPECT_THROW(aq::readPly(bytesOf(asciiCube()), "c.ply", nullptr, limits), aq::ResourceLimitError);
  limits.max_triangles = 12;
  EXPECT_EQ(aq::readPly(bytesOf(asciiCube()), "c.ply", nullptr, limits).numFaces(), 12);
  limits.max_bytes = 100;
  EXPECT_THROW(aq::readPly(bytesOf(asciiCube()), "c.ply", nullptr, limits), aq::ResourceLimitError);
}
