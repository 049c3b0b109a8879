// glTF / GLB reader and writer: index types, strides, sparse accessors,
// transforms, external and embedded buffers, malformed files.
#include <gtest/gtest.h>

#include <cstring>
#include <map>
#include <nlohmann/json.hpp>

#include "errors.h"
#include "io.h"
#include "test_util.h"

using nlohmann::json;

namespace {

// Builds small glTF documents with one binary buffer.
struct GltfBuilder {
  std::vector<uint8_t> bin;
  json doc = {{"asset", {{"version", "2.0"}}}};

  template <typename T>
  int addView(const std::vector<T>& data, int stride = 0) {
    while (bin.size() % 4) bin.push_back(0);
    const size_t offset = bin.size();
    const auto* p = reinterpret_cast<const uint8_t*>(data.data());
    bin.insert(bin.end(), p, p + data.size() * sizeof(T));
    json view = {{"buffer", 0}, {"byteOffset", offset}, {"byteLength", data.size() * sizeof(T)}};
    if (stride) view["byteStride"] = stride;
    doc["bufferViews"].push_back(view);
    return static_cast<int>(doc["bufferViews"].size()) - 1;
  }
  int addAccessor(int view, int component_type, size_t count, const std::string& type, size_t offset = 0) {
    json acc = {{"componentType", component_type}, {"count", count}, {"type", type}};
    if (view >= 0) acc["bufferView"] = view;
    if (offset) acc["byteOffset"] = offset;
    doc["accessors"].push_back(acc);
    return static_cast<int>(doc["accessors"].size()) - 1;
  }
  void addMesh(json primitives) { doc["meshes"].push_back({{"primitives", primitives}}); }

  std::vector<uint8_t> glb() {
    json d = doc;
    d["buffers"] = json::array({{{"byteLength", bin.size()}}});
    std::string text = d.dump();
    while (text.size() % 4) text += ' ';
    std::vector<uint8_t> b = bin;
    while (b.size() % 4) b.push_back(0);
    std::vector<uint8_t> out = {'g', 'l', 'T', 'F'};
    auto put = [&out](uint32_t v) {
      for (int i = 0; i < 4; ++i) out.push_back(uint8_t(v >> (8 * i)));
    };
    put(2);
    put(uint32_t(12 + 8 + text.size() + 8 + b.size()));
    put(uint32_t(text.size()));
    put(0x4E4F534A);
    out.insert(out.end(), text.begin(), text.end());
    put(uint32_t(b.size()));
    put(0x004E4942);
    out.insert(out.end(), b.begin(), b.end());
    return out;
  }
  std::vector<uint8_t> gltfWithExternalBin(const std::string& uri) {
    json d = doc;
    d["buffers"] = json::array({{{"byteLength", bin.size()}, {"uri", uri}}});
    return aq::test::bytesOf(d.dump());
  }
};

const std::vector<float> kSquare = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0};

aq::TriangleMesh readGlb(const std::vector<uint8_t>& bytes) {
  return aq::readMesh(bytes, aq::MeshFormat::Glb, "test.glb");
}

std::string glbError(const std::vector<uint8_t>& bytes) {
  try {
    readGlb(bytes);
  } catch (const aq::Error& e) {
    return e.what();
  }
  return "";
}

template <typename Index>
aq::TriangleMesh squareWithIndices(int component_type) {
  GltfBuilder b;
  const int pos = b.addAccessor(b.addView(kSquare), 5126, 4, "VEC3");
  const int idx = b.addAccessor(b.addView(std::vector<Index>{0, 1, 2, 0, 2, 3}), component_type, 6, "SCALAR");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}, {"indices", idx}}}));
  return readGlb(b.glb());
}

}  // namespace

TEST(GltfReader, IndexComponentTypes) {
  for (const aq::TriangleMesh& m : {squareWithIndices<uint8_t>(5121), squareWithIndices<uint16_t>(5123),
                                    squareWithIndices<uint32_t>(5125)}) {
    ASSERT_EQ(m.numVertices(), 4);
    ASSERT_EQ(m.numFaces(), 2);
    EXPECT_EQ(m.triangles[1], (std::array<int, 3>{0, 2, 3}));
    EXPECT_DOUBLE_EQ(m.positions[2].y(), 1.0);
  }
}

TEST(GltfReader, NonIndexed) {
  GltfBuilder b;
  const std::vector<float> soup = {0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 0, 0, 1, 1, 0, 0, 1, 0};
  const int pos = b.addAccessor(b.addView(soup), 5126, 6, "VEC3");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}}}));
  const aq::TriangleMesh m = readGlb(b.glb());
  EXPECT_EQ(m.numVertices(), 6);
  EXPECT_EQ(m.numFaces(), 2);
}

TEST(GltfReader, InterleavedStridedAccessor) {
  // Position (3 floats) interleaved with a normal (3 floats): stride 24, position at offset 0.
  std::vector<float> interleaved;
  for (int i = 0; i < 4; ++i) {
    interleaved.insert(interleaved.end(), {kSquare[3 * i], kSquare[3 * i + 1], kSquare[3 * i + 2]});
    interleaved.insert(interleaved.end(), {0.f, 0.f, 1.f});
  }
  GltfBuilder b;
  const int view = b.addView(interleaved, 24);
  const int pos = b.addAccessor(view, 5126, 4, "VEC3");
  const int nrm = b.addAccessor(view, 5126, 4, "VEC3", 12);
  const int idx = b.addAccessor(b.addView(std::vector<uint16_t>{0, 1, 2, 0, 2, 3}), 5123, 6, "SCALAR");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}, {"NORMAL", nrm}}}, {"indices", idx}}}));
  const aq::TriangleMesh m = readGlb(b.glb());
  ASSERT_EQ(m.numVertices(), 4);
  EXPECT_DOUBLE_EQ(m.positions[2].x(), 1.0);
  EXPECT_DOUBLE_EQ(m.positions[2].z(), 0.0);
}

TEST(GltfReader, SparseAccessorOverridesValues) {
  GltfBuilder b;
  const int pos = b.addAccessor(b.addView(kSquare), 5126, 4, "VEC3");
  const int sparse_idx_view = b.addView(std::vector<uint16_t>{2});
  const int sparse_val_view = b.addView(std::vector<float>{5, 6, 7});
  b.doc["accessors"][pos]["sparse"] = {{"count", 1},
                                       {"indices", {{"bufferView", sparse_idx_view}, {"componentType", 5123}}},
                                       {"values", {{"bufferView", sparse_val_view}}}};
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}, {"mode", 6}}}));  // triangle fan
  const aq::TriangleMesh m = readGlb(b.glb());
  ASSERT_EQ(m.numVertices(), 4);
  EXPECT_EQ(m.numFaces(), 2);
  EXPECT_DOUBLE_EQ(m.positions[2].x(), 5.0);
  EXPECT_DOUBLE_EQ(m.positions[2].z(), 7.0);
  EXPECT_DOUBLE_EQ(m.positions[1].x(), 1.0);
}

TEST(GltfReader, NodeHierarchyTransformsAndInstancing) {
  GltfBuilder b;
  const int pos = b.addAccessor(b.addView(kSquare), 5126, 4, "VEC3");
  const int idx = b.addAccessor(b.addView(std::vector<uint16_t>{0, 1, 2, 0, 2, 3}), 5123, 6, "SCALAR");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}, {"indices", idx}}}));
  // Root translates by (10,0,0) and scales by 2; child rotates 90° about z then holds the mesh;
  // a second root places the mesh again with a column-major matrix translating by (0,0,5).
  b.doc["nodes"] = json::array(
      {{{"translation", {10, 0, 0}}, {"scale", {2, 2, 2}}, {"children", {1}}},
       {{"rotation", {0, 0, std::sqrt(0.5), std::sqrt(0.5)}}, {"mesh", 0}},
       {{"matrix", {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, 0, 0, 0, 5, 1}}, {"mesh", 0}}});
  b.doc["scenes"] = json::array({{{"nodes", {0, 2}}}});
  b.doc["scene"] = 0;
  const aq::TriangleMesh m = readGlb(b.glb());
  ASSERT_EQ(m.numVertices(), 8);
  ASSERT_EQ(m.numFaces(), 4);
  // Vertex (1,0,0): rotated to (0,1,0), scaled to (0,2,0), translated to (10,2,0).
  EXPECT_NEAR((m.positions[1] - aq::Vec3(10, 2, 0)).norm(), 0, 1e-6);
  EXPECT_NEAR((m.positions[4 + 2] - aq::Vec3(1, 1, 5)).norm(), 0, 1e-6);
}

TEST(GltfReader, MirroringTransformKeepsOrientation) {
  GltfBuilder b;
  const int pos = b.addAccessor(b.addView(kSquare), 5126, 4, "VEC3");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}, {"mode", 6}}}));
  b.doc["nodes"] = json::array({{{"scale", {-1, 1, 1}}, {"mesh", 0}}});
  b.doc["scenes"] = json::array({{{"nodes", {0}}}});
  const aq::TriangleMesh m = readGlb(b.glb());
  const aq::Vec3 n = (m.positions[m.triangles[0][1]] - m.positions[m.triangles[0][0]])
                         .cross(m.positions[m.triangles[0][2]] - m.positions[m.triangles[0][0]]);
  EXPECT_GT(n.z(), 0);  // mirrored geometry, triangle winding swapped: normal still +z
}

TEST(GltfReader, ExternalBinThroughResolverAndMissingBin) {
  GltfBuilder b;
  const int pos = b.addAccessor(b.addView(kSquare), 5126, 4, "VEC3");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}, {"mode", 6}}}));
  const std::vector<uint8_t> text = b.gltfWithExternalBin("square.bin");
  std::map<std::string, std::vector<uint8_t>> files = {{"square.bin", b.bin}};
  aq::ResourceResolver resolver = [&files](const std::string& uri, std::vector<uint8_t>* out) {
    auto it = files.find(uri);
    if (it == files.end()) return false;
    *out = it->second;
    return true;
  };
  const aq::TriangleMesh m = aq::readMesh(text, aq::MeshFormat::Gltf, "square.gltf", resolver);
  EXPECT_EQ(m.numFaces(), 2);
  files.clear();
  try {
    aq::readMesh(text, aq::MeshFormat::Gltf, "square.gltf", resolver);
    FAIL() << "missing .bin must be an error";
  } catch (const aq::InvalidInputError& e) {
    EXPECT_NE(std::string(e.what()).find("square.gltf"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("square.bin"), std::string::npos) << e.what();
  }
}

TEST(GltfReader, MalformedFilesGiveClearErrors) {
  GltfBuilder b;
  const int pos = b.addAccessor(b.addView(kSquare), 5126, 4, "VEC3");
  const int idx = b.addAccessor(b.addView(std::vector<uint16_t>{0, 1, 2, 0, 2, 9}), 5123, 6, "SCALAR");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}, {"indices", idx}}}));
  EXPECT_NE(glbError(b.glb()).find("index 9 out of range"), std::string::npos) << glbError(b.glb());

  GltfBuilder lies;  // accessor claims a billion vertices
  const int big = lies.addAccessor(lies.addView(kSquare), 5126, 1000000000, "VEC3");
  lies.addMesh(json::array({{{"attributes", {{"POSITION", big}}}}}));
  EXPECT_NE(glbError(lies.glb()), "");

  GltfBuilder points;
  const int p = points.addAccessor(points.addView(kSquare), 5126, 4, "VEC3");
  points.addMesh(json::array({{{"attributes", {{"POSITION", p}}}, {"mode", 0}}}));
  EXPECT_NE(glbError(points.glb()).find("no triangles"), std::string::npos) << glbError(points.glb());

  GltfBuilder nan;
  const int np = nan.addAccessor(nan.addView(std::vector<float>{0, 0, 0, NAN, 0, 0, 0, 1, 0}), 5126, 3, "VEC3");
  nan.addMesh(json::array({{{"attributes", {{"POSITION", np}}}}}));
  EXPECT_NE(glbError(nan.glb()).find("not finite"), std::string::npos);

  GltfBuilder draco;
  const int dp = draco.addAccessor(draco.addView(kSquare), 5126, 4, "VEC3");
  draco.addMesh(json::array({{{"attributes", {{"POSITION", dp}}}}}));
  draco.doc["extensionsRequired"] = {"KHR_draco_mesh_compression"};
  draco.doc["extensionsUsed"] = {"KHR_draco_mesh_compression"};
  EXPECT_NE(glbError(draco.glb()).find("Draco"), std::string::npos) << glbError(draco.glb());

  GltfBuilder good;
  const int gp = good.addAccessor(good.addView(kSquare), 5126, 4, "VEC3");
  good.addMesh(json::array({{{"attributes", {{"POSITION", gp}}}, {"mode", 6}}}));
  std::vector<uint8_t> glb = good.glb();
  for (size_t cut : {glb.size() - 7, glb.size() / 2, size_t(30), size_t(13), size_t(3)}) {
    const std::vector<uint8_t> truncated(glb.begin(), glb.begin() + cut);
    const std::string message = glbError(truncated);
    EXPECT_NE(message.find("test.glb"), std::string::npos) << "cut at " << cut << ": " << message;
  }
  EXPECT_NE(glbError({}).find("empty"), std::string::npos);
  EXPECT_NE(glbError(aq::test::bytesOf("glTF\x02garbage that is not a glb at all")), "");
  EXPECT_THROW(aq::readMesh(aq::test::bytesOf("{ not json"), aq::MeshFormat::Gltf, "x.gltf"),
               aq::InvalidInputError);
}

TEST(GltfWriter, RoundTripGlbAndGltf) {
  aq::PolygonMesh mesh;
  mesh.positions = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0}, {2, 0.5, 0.25}};
  mesh.addFace({0, 1, 2, 3});
  mesh.addFace({1, 4, 2});
  for (bool binary : {true, false}) {
    const std::vector<uint8_t> bytes = aq::writeGltf(mesh, binary);
    const aq::TriangleMesh back = aq::readMesh(bytes, aq::sniffFormat(bytes), "round");
    ASSERT_EQ(back.numVertices(), 5) << binary;
    EXPECT_EQ(back.numFaces(), 3) << binary;  // the LINES primitive is skipped on reading
    for (int i = 0; i < 5; ++i) EXPECT_LT((back.positions[i] - mesh.positions[i]).norm(), 1e-6);
  }
  EXPECT_EQ(aq::sniffFormat(aq::writeGltf(mesh, true)), aq::MeshFormat::Glb);
  EXPECT_EQ(aq::sniffFormat(aq::writeGltf(mesh, false)), aq::MeshFormat::Gltf);
}

// Found by fuzz_gltf: float indices with huge values overflowed an integer conversion.
TEST(GltfReader, NonIntegerIndexAccessorIsAnError) {
  GltfBuilder b;
  const int pos = b.addAccessor(b.addView(kSquare), 5126, 4, "VEC3");
  const int idx = b.addAccessor(b.addView(std::vector<float>{0, 1, 7.1e22f}), 5126, 3, "SCALAR");
  b.addMesh(json::array({{{"attributes", {{"POSITION", pos}}}, {"indices", idx}}}));
  EXPECT_NE(glbError(b.glb()).find("index accessor must hold unsigned"), std::string::npos) << glbError(b.glb());
}

// Two primitives meet at a 20° fold, each with its own vertices and normals
// there (the right half's tilted as a smooth-shaded surface's): the normals
// split along the fold mark its 3 edges. With the same normal on both sides
// nothing is marked.
TEST(GltfReader, NormalsSplitAlongAnEdgeMarkIt) {
  const int n = 3;
  const double a = 20 * M_PI / 180.0;
  for (const bool split : {true, false}) {
    GltfBuilder b;
    json primitives = json::array();
    for (int half = 0; half < 2; ++half) {
      std::vector<float> pos, nrm;
      std::vector<uint16_t> idx;
      for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) {
          const double x = half == 0 ? double(i - n) / n : double(i) / n, y = double(j) / n;
          pos.insert(pos.end(), {float(half ? x * std::cos(a) : x), float(y),
                                 float(half ? x * std::sin(a) : 0.0)});
          const double t = half && split ? a + 10 * M_PI / 180.0 : 0.0;
          nrm.insert(nrm.end(), {float(-std::sin(t)), 0.f, float(std::cos(t))});
        }
      for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
          const uint16_t q0 = j * (n + 1) + i, q1 = q0 + 1, q2 = q0 + n + 2, q3 = q0 + n + 1;
          idx.insert(idx.end(), {q0, q1, q2, q0, q2, q3});
        }
      const int p = b.addAccessor(b.addView(pos), 5126, pos.size() / 3, "VEC3");
      const int nv = b.addAccessor(b.addView(nrm), 5126, nrm.size() / 3, "VEC3");
      const int ix = b.addAccessor(b.addView(idx), 5123, idx.size(), "SCALAR");
      primitives.push_back({{"attributes", {{"POSITION", p}, {"NORMAL", nv}}}, {"indices", ix}});
    }
    b.addMesh(primitives);
    aq::LoadInfo info;
    aq::readGltf(b.glb(), true, "fold.glb", {}, &info);
    if (!split) {
      EXPECT_TRUE(info.marked_edges.empty());
      continue;
    }
    ASSERT_EQ(info.marked_edges.size(), 3u);
    for (const auto& e : info.marked_edges) {
      EXPECT_NEAR(e[0].x(), 0.0, 1e-6);
      EXPECT_NEAR(e[1].x(), 0.0, 1e-6);
    }
  }
}
