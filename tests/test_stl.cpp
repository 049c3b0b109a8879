// STL reader: binary and ASCII told apart by content, welding, the same mesh
// from both encodings, and a clear error for every malformed file.
#include <gtest/gtest.h>

#include <cstring>
#include <filesystem>
#include <fstream>

#include "errors.h"
#include "io.h"
#include "pipeline.h"
#include "shapes.h"
#include "test_util.h"

namespace {

using aq::test::bytesOf;

void putLe32(std::vector<uint8_t>& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
}
void putFloat(std::vector<uint8_t>& out, float f) {
  uint32_t bits;
  std::memcpy(&bits, &f, 4);
  putLe32(out, bits);
}

// Binary STL of `mesh`: every triangle with its own corners, as exporters write it.
std::vector<uint8_t> binaryStl(const aq::TriangleMesh& mesh, const std::string& header = "test",
                               int count_override = -1) {
  std::vector<uint8_t> out(80, 0);
  std::memcpy(out.data(), header.data(), std::min<size_t>(header.size(), 80));
  putLe32(out, count_override >= 0 ? static_cast<uint32_t>(count_override)
                                   : static_cast<uint32_t>(mesh.numFaces()));
  for (const auto& t : mesh.triangles) {
    for (int k = 0; k < 3; ++k) putFloat(out, 0.0f);  // normal: ignored by readers
    for (int c = 0; c < 3; ++c)
      for (int k = 0; k < 3; ++k) putFloat(out, static_cast<float>(mesh.positions[t[c]][k]));
    out.push_back(0);
    out.push_back(0);
  }
  return out;
}

// ASCII STL with float32 values printed exactly (%.9g round-trips a float).
std::string asciiStl(const aq::TriangleMesh& mesh, const std::string& name = "part",
                     const char* newline = "\n", bool final_newline = true) {
  std::string s = "solid " + name + newline;
  char buf[160];
  for (const auto& t : mesh.triangles) {
    s += std::string("  facet normal 0 0 1") + newline + "    outer loop" + newline;
    for (int c = 0; c < 3; ++c) {
      const aq::Vec3& p = mesh.positions[t[c]];
      std::snprintf(buf, sizeof buf, "      vertex %.9g %.9g %.9g%s", double(float(p.x())),
                    double(float(p.y())), double(float(p.z())), newline);
      s += buf;
    }
    s += std::string("    endloop") + newline + "  endfacet" + newline;
  }
  s += "endsolid " + name;
  if (final_newline) s += newline;
  return s;
}

aq::TriangleMesh tetrahedron() {
  aq::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  m.triangles = {{0, 2, 1}, {0, 1, 3}, {1, 2, 3}, {0, 3, 2}};
  return m;
}

std::string errorOf(const std::vector<uint8_t>& bytes, const std::string& name = "part.stl") {
  try {
    aq::readStl(bytes, name);
  } catch (const aq::InvalidInputError& e) {
    return e.what();
  }
  return "";
}

}  // namespace

TEST(StlReader, BinaryTetrahedronIsWelded) {
  const aq::TriangleMesh m = aq::readStl(binaryStl(tetrahedron()), "tetra.stl");
  // 12 corners in the file, 4 distinct points.
  EXPECT_EQ(m.numVertices(), 4);
  ASSERT_EQ(m.numFaces(), 4);
  for (int f = 0; f < 4; ++f)
    for (int c = 0; c < 3; ++c)
      EXPECT_EQ(m.positions[m.triangles[f][c]],
                tetrahedron().positions[tetrahedron().triangles[f][c]]);
}

TEST(StlReader, AsciiAndBinaryGiveTheSameMesh) {
  const aq::TriangleMesh sphere = aq::shapes::icosphere(3);
  const aq::TriangleMesh binary = aq::readStl(binaryStl(sphere), "sphere.stl");
  const aq::TriangleMesh ascii = aq::readStl(bytesOf(asciiStl(sphere)), "sphere.stl");
  EXPECT_EQ(binary.numVertices(), sphere.numVertices());
  ASSERT_EQ(ascii.triangles, binary.triangles);
  ASSERT_EQ(ascii.positions, binary.positions);
}

// The same part as binary and as ASCII STL gives the same remeshed result,
// bit for bit (ASCII values round to the float32 that binary stores).
TEST(StlReader, AsciiAndBinaryRemeshIdentically) {
  const aq::TriangleMesh torus = aq::shapes::torus(2.0, 0.6, 48, 16);
  aq::Pipeline a, b;
  a.load(binaryStl(torus), aq::MeshFormat::Stl, "torus-binary.stl");
  b.load(bytesOf(asciiStl(torus, "torus", "\r\n", false)), aq::MeshFormat::Stl, "torus.stl");
  aq::RemeshOptions options;
  options.target_vertices = 400;
  a.remesh(options);
  b.remesh(options);
  ASSERT_GT(a.result().numFaces(), 0);
  EXPECT_EQ(a.result().indices, b.result().indices);
  EXPECT_EQ(a.result().positions, b.result().positions);
  EXPECT_EQ(a.statistics().error.rms, b.statistics().error.rms);
}

TEST(StlReader, AsciiVariantsLoad) {
  const aq::TriangleMesh tetra = tetrahedron();
  const aq::TriangleMesh reference = aq::readStl(binaryStl(tetra), "t.stl");
  // CRLF, no final newline, a name with spaces, upper-case keywords, a BOM.
  for (const std::string& text :
       {asciiStl(tetra, "my part v2", "\r\n", false), asciiStl(tetra, "", "\n", true),
        "\xEF\xBB\xBF" + asciiStl(tetra, "bom"), asciiStl(tetra, "x", "\n", false)}) {
    const aq::TriangleMesh m = aq::readStl(bytesOf(text), "t.stl");
    EXPECT_EQ(m.triangles, reference.triangles);
    EXPECT_EQ(m.positions, reference.positions);
  }
  std::string upper = asciiStl(tetra, "P");
  for (const char* w :
       {"solid", "facet", "normal", "outer", "loop", "vertex", "endloop", "endfacet", "endsolid"}) {
    std::string W = w;
    for (char& c : W) c = static_cast<char>(std::toupper(c));
    for (size_t at = upper.find(std::string(w) + " "); at != std::string::npos;
         at = upper.find(std::string(w) + " ", at + 1))
      upper.replace(at, W.size(), W);
  }
  EXPECT_EQ(aq::readStl(bytesOf(upper), "t.stl").numFaces(), 4);
  // Everything on one line, as some tools write it.
  std::string one_line = asciiStl(tetra, "flat");
  for (char& c : one_line)
    if (c == '\n') c = ' ';
  EXPECT_EQ(aq::readStl(bytesOf(one_line), "t.stl").numFaces(), 4);
}

TEST(StlReader, SeveralSolidsAndEmptyOnes) {
  const aq::TriangleMesh tetra = tetrahedron();
  const std::string text = asciiStl(tetra, "a") + "solid empty\nendsolid empty\n" +
                           asciiStl(aq::test::translated(tetra, aq::Vec3(5, 0, 0)), "b");
  const aq::TriangleMesh m = aq::readStl(bytesOf(text), "two.stl");
  EXPECT_EQ(m.numFaces(), 8);
  EXPECT_EQ(m.numVertices(), 8);
}

TEST(StlReader, BinaryWhoseHeaderBeginsWithSolid) {
  // Many exporters write "solid" into the binary header: the size decides.
  const aq::TriangleMesh m =
      aq::readStl(binaryStl(tetrahedron(), "solid exported by a CAD tool"), "b.stl");
  EXPECT_EQ(m.numFaces(), 4);
  EXPECT_EQ(aq::detectFormat(binaryStl(tetrahedron(), "solid x")), aq::MeshFormat::Stl);
  EXPECT_EQ(aq::detectFormat(binaryStl(tetrahedron(), "no keyword")), aq::MeshFormat::Stl);
  EXPECT_EQ(aq::detectFormat(bytesOf(asciiStl(tetrahedron()))), aq::MeshFormat::Stl);
}

TEST(StlReader, NegativeZeroWeldsWithZero) {
  aq::TriangleMesh m;
  m.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {-0.0, -0.0, 0}, {0, -1, 0}};
  m.triangles = {{0, 1, 2}, {3, 4, 1}};
  EXPECT_EQ(aq::readStl(binaryStl(m), "z.stl").numVertices(), 4);
}

TEST(StlReader, PaddingAfterTheTrianglesIsIgnored) {
  std::vector<uint8_t> bytes = binaryStl(tetrahedron());
  bytes.resize(bytes.size() + 7, 0);
  EXPECT_EQ(aq::readStl(bytes, "pad.stl").numFaces(), 4);
}

TEST(StlReader, MalformedFilesGetOneClearLine) {
  const aq::TriangleMesh tetra = tetrahedron();
  std::vector<uint8_t> binary = binaryStl(tetra);
  // A count past the file, a truncated body.
  const std::string lying = errorOf(binaryStl(tetra, "x", 1000), "lying.stl");
  EXPECT_NE(lying.find("lying.stl"), std::string::npos) << lying;
  EXPECT_NE(lying.find("truncated"), std::string::npos) << lying;
  EXPECT_NE(lying.find("1000 triangles"), std::string::npos) << lying;
  std::vector<uint8_t> cut(binary.begin(), binary.end() - 20);
  EXPECT_NE(errorOf(cut).find("truncated binary STL"), std::string::npos);
  // A header announcing no triangle before triangle data.
  EXPECT_NE(errorOf(binaryStl(tetra, "x", 0)).find("no triangles"), std::string::npos);
  std::vector<uint8_t> header_only = binaryStl(aq::TriangleMesh());
  EXPECT_NE(errorOf(header_only).find("no triangles"), std::string::npos);
  EXPECT_NE(errorOf(std::vector<uint8_t>(40, 1)).find("not an STL"), std::string::npos);
  EXPECT_NE(errorOf({}).find("empty"), std::string::npos);
  // Non-finite coordinates.
  aq::TriangleMesh nan = tetra;
  nan.positions[1].x() = std::nan("");
  EXPECT_NE(errorOf(binaryStl(nan)).find("not finite"), std::string::npos);
  // ASCII: truncated inside a facet, without endsolid, a bad number, a bad keyword.
  const std::string text = asciiStl(tetra, "t");
  const std::string mid = text.substr(0, text.find("endloop", text.size() / 2));
  EXPECT_NE(errorOf(bytesOf(mid)).find("truncated ASCII STL"), std::string::npos);
  const std::string no_end = text.substr(0, text.rfind("endsolid"));
  EXPECT_NE(errorOf(bytesOf(no_end)).find("truncated ASCII STL"), std::string::npos);
  std::string bad_number = text;
  bad_number.replace(bad_number.find("vertex 0 1 0") + 7, 1, "x");
  const std::string bad = errorOf(bytesOf(bad_number), "bad.stl");
  EXPECT_NE(bad.find("bad.stl:"), std::string::npos) << bad;
  EXPECT_NE(bad.find("malformed number"), std::string::npos) << bad;
  std::string keyword = text;
  keyword.replace(keyword.find("outer"), 5, "inner");
  EXPECT_NE(errorOf(bytesOf(keyword)).find("expected 'outer'"), std::string::npos);
  EXPECT_NE(errorOf(bytesOf("solid x\n facet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 "
                            "endloop endfacet endsolid"))
                .find("fewer than 3"),
            std::string::npos);
  EXPECT_NE(errorOf(bytesOf("solid x\n facet normal 0 0 1 outer loop vertex 0 0 0 vertex 1 0 0 "
                            "vertex 1e39 0 0 endloop endfacet endsolid"))
                .find("range of a float"),
            std::string::npos);
  // Every message is one line.
  for (const std::string& e : {lying, bad}) EXPECT_EQ(e.find('\n'), std::string::npos) << e;
}

TEST(StlReader, TriangleLimitIsCheckedBeforeReading) {
  aq::LoadLimits limits;
  limits.max_triangles = 3;
  EXPECT_THROW(aq::readStl(binaryStl(tetrahedron()), "t.stl", nullptr, limits),
               aq::ResourceLimitError);
  EXPECT_THROW(aq::readStl(bytesOf(asciiStl(tetrahedron())), "t.stl", nullptr, limits),
               aq::ResourceLimitError);
}

TEST(StlReader, FilesByExtensionAndByContent) {
  const std::filesystem::path dir = std::filesystem::temp_directory_path() / "aq_stl_test";
  std::filesystem::create_directories(dir);
  const std::vector<uint8_t> bytes = binaryStl(tetrahedron(), "solid but binary");
  for (const char* file : {"part.STL", "part_without_extension"}) {
    const std::string path = (dir / file).string();
    aq::writeFileAtomic(path, bytes);
    EXPECT_EQ(aq::readMeshFile(path).numFaces(), 4) << path;
  }
  const std::string junk = (dir / "junk_without_extension").string();
  aq::writeFileAtomic(junk, bytesOf("hello"));
  EXPECT_THROW(aq::readMeshFile(junk), aq::InvalidInputError);
  std::filesystem::remove_all(dir);
}
