// Hostile glTF, GLB and OBJ files (issue 17): every structure whose depth or
// size the file controls is walked without recursion or bounded before the
// work it would cause, and each bound gives a clear aq::Error naming the file.
// The files are generated here (the deep ones are megabytes).
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <string>
#include <tuple>
#include <vector>

#include "errors.h"
#include "io.h"
#include "test_util.h"

using nlohmann::json;

namespace aq {
namespace {

std::string base64(const std::vector<uint8_t>& in) {
  static const char* t = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < in.size(); i += 3) {
    const uint32_t n = uint32_t(in[i]) << 16 | (i + 1 < in.size() ? uint32_t(in[i + 1]) << 8 : 0) |
                       (i + 2 < in.size() ? in[i + 2] : 0);
    out += t[n >> 18 & 63];
    out += t[n >> 12 & 63];
    out += i + 1 < in.size() ? t[n >> 6 & 63] : '=';
    out += i + 2 < in.size() ? t[n & 63] : '=';
  }
  return out;
}

template <typename T>
void put(std::vector<uint8_t>& buf, T value) {
  const auto* p = reinterpret_cast<const uint8_t*>(&value);
  buf.insert(buf.end(), p, p + sizeof(T));
}

// A glTF document with one mesh (a tetrahedron: 4 vertices, 4 triangles) and
// no nodes yet; text() embeds the buffer as a data URI, glb() as the BIN chunk.
struct Doc {
  json doc;
  std::vector<uint8_t> bin;

  Doc() {
    for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f}) put(bin, f);
    for (uint16_t i : {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3}) put(bin, i);
    doc = {
        {"asset", {{"version", "2.0"}}},
        {"meshes", json::array({{{"primitives", json::array({{{"attributes", {{"POSITION", 0}}},
                                                              {"indices", 1}}})}}})},
        {"bufferViews", json::array({{{"buffer", 0}, {"byteOffset", 0}, {"byteLength", 48}},
                                     {{"buffer", 0}, {"byteOffset", 48}, {"byteLength", 24}}})},
        {"accessors",
         json::array(
             {{{"bufferView", 0},
               {"componentType", 5126},
               {"count", 4},
               {"type", "VEC3"},
               {"min", {0, 0, 0}},
               {"max", {1, 1, 1}}},
              {{"bufferView", 1}, {"componentType", 5123}, {"count", 12}, {"type", "SCALAR"}}})}};
  }
  void scene(const json& roots) {
    doc["scenes"] = json::array({{{"nodes", roots}}});
    doc["scene"] = 0;
  }
  std::vector<uint8_t> text() const {
    json d = doc;
    d["buffers"] = json::array({{{"byteLength", bin.size()},
                                 {"uri", "data:application/octet-stream;base64," + base64(bin)}}});
    return test::bytesOf(d.dump());
  }
  std::vector<uint8_t> glb() const {
    json d = doc;
    if (!d.contains("buffers")) d["buffers"] = json::array({{{"byteLength", bin.size()}}});
    return glbOf(d.dump(), bin);
  }
  static std::vector<uint8_t> glbOf(std::string text, std::vector<uint8_t> bin) {
    while (text.size() % 4) text += ' ';
    while (bin.size() % 4) bin.push_back(0);
    std::vector<uint8_t> out = {'g', 'l', 'T', 'F'};
    put<uint32_t>(out, 2);
    put<uint32_t>(out, uint32_t(12 + 8 + text.size() + (bin.empty() ? 0 : 8 + bin.size())));
    put<uint32_t>(out, uint32_t(text.size()));
    put<uint32_t>(out, 0x4E4F534A);
    out.insert(out.end(), text.begin(), text.end());
    if (!bin.empty()) {
      put<uint32_t>(out, uint32_t(bin.size()));
      put<uint32_t>(out, 0x004E4942);
      out.insert(out.end(), bin.begin(), bin.end());
    }
    return out;
  }
};

TriangleMesh load(const std::vector<uint8_t>& bytes, bool binary, const LoadLimits& limits = {},
                  const ResourceResolver& resolver = {}) {
  return readGltf(bytes, binary, binary ? "hostile.glb" : "hostile.gltf", resolver, nullptr,
                  limits);
}

// The error a load raises ("" when it loads); `type` must match.
template <typename ErrorType = Error>
std::string errorOf(const std::vector<uint8_t>& bytes, bool binary, const LoadLimits& limits = {},
                    const ResourceResolver& resolver = {}) {
  try {
    load(bytes, binary, limits, resolver);
  } catch (const Error& e) {
    const std::string message = e.what();
    EXPECT_NE(dynamic_cast<const ErrorType*>(&e), nullptr) << "wrong error type: " << message;
    EXPECT_EQ(message.rfind(binary ? "hostile.glb: " : "hostile.gltf: ", 0), 0u) << message;
    EXPECT_EQ(message.find('\n'), std::string::npos) << "one line: " << message;
    return message;
  }
  ADD_FAILURE() << "loaded";
  return "";
}

#define EXPECT_CONTAINS(text, part) \
  EXPECT_NE(std::string(text).find(part), std::string::npos) << "'" << (text) << "'"

double secondsSince(std::chrono::steady_clock::time_point start) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
}

// ---- node trees -----------------------------------------------------------

// A chain root -> ... -> leaf of `depth` nodes, each translating by +1 in z;
// the leaf holds the mesh.
Doc chain(int depth) {
  Doc d;
  json nodes = json::array();
  for (int i = 0; i < depth; ++i) {
    json node = {{"translation", {0, 0, 1}}};
    if (i + 1 < depth)
      node["children"] = {i + 1};
    else
      node["mesh"] = 0;
    nodes.push_back(node);
  }
  d.doc["nodes"] = nodes;
  d.scene({0});
  return d;
}

TEST(HostileGltf, DeepNodeChainsLoadWithTheirTransforms) {
  // 100 000 levels once overflowed the stack (exit 139); the wasm stack is smaller still.
  for (int depth : {10, 10'000, 100'000}) {
    SCOPED_TRACE(depth);
    const Doc d = chain(depth);
    // (The .glb path differs only in its container: not repeated at 100 000.)
    for (bool binary : {false, true}) {
      if (binary && depth > 10'000) continue;
      const auto start = std::chrono::steady_clock::now();
      const TriangleMesh m = load(binary ? d.glb() : d.text(), binary);
      ASSERT_EQ(m.numFaces(), 4);
      ASSERT_EQ(m.numVertices(), 4);
      // Every level's translation applies: the tetrahedron sits at z = depth.
      EXPECT_EQ(m.positions[0], Vec3(0, 0, depth));
      EXPECT_EQ(m.positions[3], Vec3(0, 0, depth + 1));
      std::printf("  %d levels (%s): %.2f s\n", depth, binary ? "glb" : "gltf",
                  secondsSince(start));
    }
  }
}

TEST(HostileGltf, WideAndDeepTreesLoadEveryInstance) {
  // 20 roots, each a chain of 1000 nodes whose leaf holds the mesh.
  Doc wide_deep;
  json nodes = json::array(), roots = json::array();
  for (int r = 0; r < 20; ++r) {
    roots.push_back(nodes.size());
    for (int i = 0; i < 1000; ++i) {
      json node = {{"translation", {r, 0, 0}}};
      if (i + 1 < 1000)
        node["children"] = {nodes.size() + 1};
      else
        node["mesh"] = 0;
      if (i > 0) node["translation"] = {0, 1, 0};
      nodes.push_back(node);
    }
  }
  wide_deep.doc["nodes"] = nodes;
  wide_deep.scene(roots);
  TriangleMesh m = load(wide_deep.text(), false);
  ASSERT_EQ(m.numFaces(), 80);
  for (int r = 0; r < 20; ++r) EXPECT_EQ(m.positions[4 * r], Vec3(r, 999, 0)) << r;

  // One node with 5000 children (a tree 2 deep, 5000 wide), each a mesh instance.
  Doc wide;
  json children = json::array(), flat = json::array({json::object()});
  for (int i = 1; i <= 5000; ++i) {
    children.push_back(i);
    flat.push_back({{"mesh", 0}, {"translation", {0, i, 0}}});
  }
  flat[0]["children"] = children;
  wide.doc["nodes"] = flat;
  wide.scene({0});
  m = load(wide.glb(), true);
  ASSERT_EQ(m.numFaces(), 20'000);
  EXPECT_EQ(m.positions[4 * 4999], Vec3(0, 5000, 0));
}

TEST(HostileGltf, SharedNodesAreBoundedNotExponential) {
  // Node i has node i + 1 as its child twice: 2^40 paths from the root. glTF
  // requires strict trees; shared nodes are tolerated (viewers draw them) up to
  // the instance budget, and this one ends quickly with a clear error (a budget
  // of 100 000 here, for the sanitizer build's sake; the wasm tests use 2 000 000).
  Doc d;
  json nodes = json::array();
  for (int i = 0; i < 40; ++i) nodes.push_back({{"children", {i + 1, i + 1}}});
  nodes.push_back({{"mesh", 0}});
  d.doc["nodes"] = nodes;
  d.scene({0});
  LoadLimits limits;
  limits.max_scene_instances = 100'000;
  const auto start = std::chrono::steady_clock::now();
  const std::string message = errorOf<ResourceLimitError>(d.text(), false, limits);
  EXPECT_CONTAINS(message, "more than 100000 node and primitive instances");
  EXPECT_LT(secondsSince(start), 20.0);
  // The instanced triangles also stop at what the memory limit could remesh
  // (512 MB: about 250 000 triangles), before the 50 M triangle limit.
  limits = LoadLimits();
  limits.max_memory_mb = 512;
  const std::string capped = errorOf<ResourceLimitError>(d.text(), false, limits);
  EXPECT_CONTAINS(capped, "triangles need about 513 MB, more than the limit of 512 MB");
  // A few shared nodes are fine: the diamond 0 -> {1, 2} -> 3 draws the mesh twice.
  Doc diamond;
  diamond.doc["nodes"] = json::array(
      {{{"children", {1, 2}}}, {{"children", {3}}}, {{"children", {3}}}, {{"mesh", 0}}});
  diamond.scene({0});
  EXPECT_EQ(load(diamond.text(), false).numFaces(), 8);
}

TEST(HostileGltf, CyclesAndDanglingChildrenAreErrors) {
  Doc loop;
  loop.doc["nodes"] = json::array({{{"children", {1}}}, {{"children", {2}}}, {{"children", {0}}}});
  loop.scene({0});
  EXPECT_CONTAINS(errorOf<InvalidInputError>(loop.text(), false),
                  "node hierarchy contains a cycle");
  Doc self;
  self.doc["nodes"] = json::array({{{"mesh", 0}, {"children", {0}}}});
  self.scene({0});
  EXPECT_CONTAINS(errorOf<InvalidInputError>(self.text(), false), "cycle");
  Doc dangling;
  dangling.doc["nodes"] = json::array({{{"children", {1}}}, {{"children", {99}}, {"mesh", 0}}});
  dangling.scene({0});
  EXPECT_CONTAINS(errorOf<InvalidInputError>(dangling.text(), false),
                  "node 1 refers to node 99, which does not exist");
  // A cycle deep in a long chain is found without recursion too.
  Doc deep = chain(10'000);
  deep.doc["nodes"][9999]["children"] = {5000};
  EXPECT_CONTAINS(errorOf<InvalidInputError>(deep.glb(), true), "cycle");
}

TEST(HostileGltf, PrimitiveInstancesAreBounded) {
  // 2000 nodes each instancing a mesh of 100 POINTS primitives: 2 * 10^5
  // primitive instances against a budget of 10^5 (the default 2 * 10^6 would
  // let such a loop run long, though no primitive has triangles).
  Doc d;
  json prims = json::array();
  for (int i = 0; i < 100; ++i) prims.push_back({{"attributes", {{"POSITION", 0}}}, {"mode", 0}});
  d.doc["meshes"].push_back({{"primitives", prims}});
  json nodes = json::array(), roots = json::array();
  for (int i = 0; i < 2000; ++i) {
    nodes.push_back({{"mesh", 1}});
    roots.push_back(i);
  }
  d.doc["nodes"] = nodes;
  d.scene(roots);
  LoadLimits limits;
  limits.max_scene_instances = 100'000;
  EXPECT_CONTAINS(errorOf<ResourceLimitError>(d.text(), false, limits),
                  "more than 100000 node and primitive instances");
  limits.max_scene_instances = 300'000;
  EXPECT_CONTAINS(errorOf<InvalidInputError>(d.text(), false, limits),
                  "no triangles (only points or lines primitives)");
}

TEST(HostileGltf, VertexAndTriangleTotalsAreBoundedBeforeDecoding) {
  // 1000 instances of a 4-triangle mesh with limits for 10 triangles (30
  // vertices): refused at the third instance, before its accessors are decoded.
  Doc d;
  json nodes = json::array(), roots = json::array();
  for (int i = 0; i < 1000; ++i) {
    nodes.push_back({{"mesh", 0}});
    roots.push_back(i);
  }
  d.doc["nodes"] = nodes;
  d.scene(roots);
  LoadLimits limits;
  limits.max_triangles = 10;
  EXPECT_CONTAINS(errorOf<ResourceLimitError>(d.text(), false, limits),
                  "more than 10 triangles (the limit)");
  // The vertex bound: a non-indexed primitive of 4 vertices makes 1 triangle,
  // so 100 triangles' worth of vertices (300) runs out at the 76th instance.
  Doc soup;
  soup.doc["meshes"][0]["primitives"][0].erase("indices");
  soup.doc["nodes"] = nodes;
  soup.scene(roots);
  limits.max_triangles = 100;
  EXPECT_CONTAINS(errorOf<ResourceLimitError>(soup.text(), false, limits),
                  "more than 300 vertices (the limit)");
}

// ---- JSON nesting and size --------------------------------------------------

// `depth` nested arrays (or objects) as text.
std::string nested(size_t depth, bool objects) {
  std::string s;
  s.reserve(depth * 6);
  for (size_t i = 0; i < depth; ++i) s += objects ? "{\"a\":" : "[";
  s += "0";
  for (size_t i = 0; i < depth; ++i) s += objects ? "}" : "]";
  return s;
}

TEST(HostileGltf, DeepJsonNestingIsRefusedBeforeAnyRecursiveParser) {
  // tinygltf turns extras into Values recursively: 100 000 '[' overflowed the stack.
  for (size_t depth : {size_t(100), size_t(10'000), size_t(100'000)}) {
    for (bool objects : {false, true}) {
      SCOPED_TRACE(std::to_string(depth) + (objects ? " objects" : " arrays"));
      std::string text = chain(1).doc.dump();
      text.insert(text.size() - 1, ",\"extras\":" + nested(depth, objects));
      const std::vector<uint8_t> bytes = test::bytesOf(text);
      EXPECT_CONTAINS(errorOf<InvalidInputError>(bytes, false),
                      "JSON nested more than 64 levels deep");
      EXPECT_CONTAINS(errorOf<InvalidInputError>(Doc::glbOf(text, Doc().bin), true),
                      "JSON nested more than 64 levels deep");
    }
    // The whole document a nest of arrays.
    EXPECT_CONTAINS(errorOf<InvalidInputError>(test::bytesOf(nested(depth, false)), false),
                    "nested more than 64 levels");
  }
  // The bound itself: 64 levels load (the root object is one, extras 63 more).
  Doc at_limit = chain(1);
  at_limit.doc["extras"] = json::parse(nested(63, false));
  EXPECT_EQ(load(at_limit.text(), false).numFaces(), 4);
  at_limit.doc["extras"] = json::parse(nested(64, false));
  EXPECT_CONTAINS(errorOf<InvalidInputError>(at_limit.text(), false), "nested more than 64");
}

TEST(HostileGltf, HugeObjectCountsAreRefusedByTheirMemory) {
  // "nodes":[{},{},...]: 3 bytes of text became ~830 bytes of tinygltf objects
  // (a 15 MB file took 4.2 GB and 25 s). The pre-scan stops at the budget:
  // 1024 MB by default (1.2 M nodes exceed it), 64 MB for the other arrays.
  for (const auto& [array, count, budget_mb] :
       {std::tuple<const char*, int, size_t>{"nodes", 1'200'000, 1024},
        {"materials", 100'000, 64},
        {"accessors", 100'000, 64}}) {
    SCOPED_TRACE(array);
    std::string many = "[";
    for (int i = 0; i < count; ++i) many += i ? ",{}" : "{}";
    many += "]";
    Doc d = chain(1);
    d.doc.erase(array);  // replaced (the tetrahedron is lost: the scan fails first)
    std::string text = d.doc.dump();
    text.insert(text.size() - 1, std::string(",\"") + array + "\":" + many);
    LoadLimits limits;
    limits.max_gltf_structure_mb = budget_mb;
    const auto start = std::chrono::steady_clock::now();
    const std::string message = errorOf<ResourceLimitError>(test::bytesOf(text), false, limits);
    EXPECT_CONTAINS(message, "too many objects to parse within the limit of " +
                                 std::to_string(budget_mb) + " MB (at least");
    EXPECT_CONTAINS(message, array);
    EXPECT_LT(secondsSince(start), 10.0);
  }
  // Extras hold values too (as tinygltf::Value trees).
  std::string extras = "[";
  for (int i = 0; i < 50'000; ++i) extras += i ? ",[0]" : "[0]";
  extras += "]";
  Doc d = chain(1);
  d.doc["extras"] = json::parse(extras);
  LoadLimits limits;
  limits.max_gltf_structure_mb = 16;
  EXPECT_CONTAINS(errorOf<ResourceLimitError>(d.text(), false, limits), "limit of 16 MB");
  limits.max_gltf_structure_mb = 1024;
  EXPECT_EQ(load(d.text(), false, limits).numFaces(), 4);
}

// ---- asset version ------------------------------------------------------------

TEST(HostileGltf, AssetVersionMustBeTwo) {
  auto withAsset = [](const json& asset) {
    Doc d = chain(1);
    d.doc["asset"] = asset;
    return d.text();
  };
  EXPECT_CONTAINS(errorOf<InvalidInputError>(withAsset({{"version", "7.0"}}), false),
                  "hostile.gltf: glTF version 7.0 is not supported (this reader reads glTF 2.x)");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(withAsset({{"version", "1.0"}}), false),
                  "glTF version 1.0 is not supported");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(withAsset({{"version", "20.0"}}), false),
                  "glTF version 20.0");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(withAsset({{"version", "2"}}), false),
                  "asset.version '2' is not a glTF version");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(withAsset({{"version", "two.zero"}}), false),
                  "is not a glTF version");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(withAsset({{"version", 2.0}}), false),
                  "no asset.version");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(withAsset(json::object()), false), "no asset.version");
  EXPECT_CONTAINS(
      errorOf<InvalidInputError>(withAsset({{"version", "99999999999999999999999.0"}}), false),
      "is not supported");
  // minVersion above what this reader reads.
  EXPECT_CONTAINS(
      errorOf<InvalidInputError>(withAsset({{"version", "2.1"}, {"minVersion", "2.1"}}), false),
      "requires glTF 2.1 (asset.minVersion); this reader reads glTF 2.0");
  EXPECT_CONTAINS(
      errorOf<InvalidInputError>(withAsset({{"version", "3.0"}, {"minVersion", "2.0"}}), false),
      "glTF version 3.0 is not supported");
  EXPECT_CONTAINS(
      errorOf<InvalidInputError>(withAsset({{"version", "2.0"}, {"minVersion", "x"}}), false),
      "asset.minVersion 'x'");
  // A later minor version without minVersion is forward compatible; 2.0 as
  // minVersion is what we read.
  EXPECT_EQ(load(withAsset({{"version", "2.1"}}), false).numFaces(), 4);
  EXPECT_EQ(load(withAsset({{"version", "2.0"}, {"minVersion", "2.0"}}), false).numFaces(), 4);
  // GLB too, and the GLB container's own version.
  Doc d = chain(1);
  d.doc["asset"]["version"] = "7.0";
  EXPECT_CONTAINS(errorOf<InvalidInputError>(d.glb(), true), "glTF version 7.0");
  std::vector<uint8_t> v1 = chain(1).glb();
  v1[4] = 1;
  EXPECT_CONTAINS(errorOf<InvalidInputError>(v1, true), "GLB container version 1 is not supported");
}

// ---- GLB container, buffers, accessors -----------------------------------------

TEST(HostileGltf, GlbChunkTableIsCheckedBeforeTinygltf) {
  const std::vector<uint8_t> good = chain(1).glb();
  ASSERT_EQ(load(good, true).numFaces(), 4);
  const size_t json_size = good[12] | good[13] << 8 | good[14] << 16;
  const size_t bin_header = 20 + json_size;
  // BIN chunk and buffer claim 8 bytes more than the file holds: tinygltf 2.7
  // copied them from past the end (heap-buffer-overflow under ASan).
  Doc claims = chain(1);
  claims.doc["buffers"] = json::array({{{"byteLength", claims.bin.size() + 8}}});
  std::vector<uint8_t> bin_past = claims.glb();
  ASSERT_EQ(bin_past[bin_header], 72);
  bin_past[bin_header] += 8;
  EXPECT_CONTAINS(errorOf<InvalidInputError>(bin_past, true),
                  "BIN chunk (80 bytes) runs past the end");
  std::vector<uint8_t> huge_bin = good;
  huge_bin[bin_header + 3] = 0x7f;
  EXPECT_CONTAINS(errorOf<InvalidInputError>(huge_bin, true), "runs past the end of the file");
  // JSON chunk longer than the file.
  std::vector<uint8_t> json_past = good;
  json_past[14] = 0x10;
  EXPECT_CONTAINS(errorOf<InvalidInputError>(json_past, true), "JSON chunk");
  // A chunk header cut off.
  std::vector<uint8_t> cut(good.begin(), good.begin() + bin_header + 4);
  cut[8] = uint8_t(cut.size());
  cut[9] = uint8_t(cut.size() >> 8);
  EXPECT_CONTAINS(errorOf<InvalidInputError>(cut, true), "ends inside a chunk header");
  // First chunk not JSON.
  std::vector<uint8_t> not_json = good;
  not_json[16] = 'X';
  EXPECT_CONTAINS(errorOf<InvalidInputError>(not_json, true), "first chunk is not JSON");
}

TEST(HostileGltf, BuffersCannotMultiplyTheBinChunkOrTheExternalFiles) {
  // 1000 GLB buffers without a uri: tinygltf copies the whole BIN chunk for each.
  Doc d = chain(1);
  d.doc["buffers"] = json::array();
  for (int i = 0; i < 1000; ++i) d.doc["buffers"].push_back({{"byteLength", d.bin.size()}});
  EXPECT_CONTAINS(errorOf<InvalidInputError>(d.glb(), true),
                  "buffer 1 has no uri (only buffer 0 may refer to the GLB's BIN chunk)");
  // 100 buffers that all name the same 1 MB external file: 100 MB of reads
  // against a 4 MB budget.
  Doc ext = chain(1);
  std::vector<uint8_t> big = ext.bin;
  big.resize(1 << 20);
  ext.doc["buffers"] = json::array();
  for (int i = 0; i < 100; ++i)
    ext.doc["buffers"].push_back({{"byteLength", big.size()}, {"uri", "big.bin"}});
  int reads = 0;
  ResourceResolver resolver = [&](const std::string& uri, std::vector<uint8_t>* out) {
    if (uri != "big.bin") return false;
    ++reads;
    *out = big;
    return true;
  };
  LoadLimits limits;
  limits.max_bytes = 4 << 20;
  const std::vector<uint8_t> text = test::bytesOf(ext.doc.dump());
  EXPECT_CONTAINS(errorOf<ResourceLimitError>(text, false, limits, resolver),
                  "external buffers hold more than the limit of 4 MiB (at 'big.bin')");
  EXPECT_LE(reads, 5);
  limits.max_bytes = 128 << 20;
  reads = 0;
  EXPECT_EQ(load(text, false, limits, resolver).numFaces(), 4);
  EXPECT_EQ(reads, 100);  // each buffer read once (exists + read share one fetch)
}

TEST(HostileGltf, ExternalBuffersMustBeRegularFiles) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::temp_directory_path() / ("aq_hostile_" + std::to_string(::getpid()));
  fs::create_directories(dir);
  const std::string fifo = (dir / "pipe.bin").string();
  ASSERT_EQ(::mkfifo(fifo.c_str(), 0600), 0);
  fs::create_directories(dir / "folder.bin");
  // A FIFO would block the read forever, /dev/zero would never end, a folder is no file.
  std::string up;
  for (size_t i = 0; i < 32; ++i) up += "../";
  for (const std::string& uri :
       {std::string("pipe.bin"), up + "dev/zero", std::string("folder.bin")}) {
    SCOPED_TRACE(uri);
    Doc d = chain(1);
    d.doc["buffers"] = json::array({{{"byteLength", 72}, {"uri", uri}}});
    const std::string path = (dir / "scene.gltf").string();
    writeFileAtomic(path, test::bytesOf(d.doc.dump()));
    const auto start = std::chrono::steady_clock::now();
    try {
      readMeshFile(path);
      ADD_FAILURE() << "loaded";
    } catch (const InvalidInputError& e) {
      EXPECT_CONTAINS(e.what(), path + ": buffer '" + uri + "' is not a regular file");
    }
    EXPECT_LT(secondsSince(start), 5.0);
  }
  // A regular file larger than the limit is refused before it is read.
  {
    std::FILE* f = std::fopen((dir / "huge.bin").string().c_str(), "wb");
    ASSERT_TRUE(f);
    std::fseek(f, (8 << 20) - 1, SEEK_SET);
    std::fputc(0, f);
    std::fclose(f);
    Doc d = chain(1);
    d.doc["buffers"] = json::array({{{"byteLength", 8 << 20}, {"uri", "huge.bin"}}});
    const std::string path = (dir / "huge.gltf").string();
    writeFileAtomic(path, test::bytesOf(d.doc.dump()));
    LoadLimits limits;
    limits.max_bytes = 1 << 20;
    EXPECT_THROW(readMeshFile(path, nullptr, limits), ResourceLimitError);
  }
  fs::remove_all(dir);
}

TEST(HostileGltf, AccessorAndSparseLies) {
  // Counts and offsets beyond 32 bits (wasm's size_t would truncate them).
  Doc big = chain(1);
  big.doc["accessors"][0]["count"] = 4294967300ull;
  EXPECT_CONTAINS(errorOf<InvalidInputError>(big.text(), false),
                  "count 4294967300 is larger than any buffer");
  Doc offset = chain(1);
  offset.doc["bufferViews"][0]["byteOffset"] = 1ull << 40;
  EXPECT_CONTAINS(errorOf<InvalidInputError>(offset.glb(), true), "byteOffset");
  // Counts within 32 bits but past the buffer view.
  Doc past = chain(1);
  past.doc["accessors"][1]["count"] = 4000000000ull;
  EXPECT_CONTAINS(errorOf(past.text(), false), "index");
  // Sparse: indices of a float type, out of range, more than the accessor holds.
  auto sparse = [](const json& indices_type, const std::vector<uint16_t>& indices, int count) {
    Doc d = chain(1);
    const size_t at = d.bin.size();
    for (uint16_t i : indices) put(d.bin, i);
    while (d.bin.size() % 4) d.bin.push_back(0);
    const size_t values_at = d.bin.size();
    for (size_t i = 0; i < 3 * indices.size(); ++i) put(d.bin, 0.5f);
    d.doc["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", at}, {"byteLength", values_at - at}});
    d.doc["bufferViews"].push_back(
        {{"buffer", 0}, {"byteOffset", values_at}, {"byteLength", d.bin.size() - values_at}});
    d.doc["accessors"][0]["sparse"] = {
        {"count", count},
        {"indices", {{"bufferView", 2}, {"componentType", indices_type}}},
        {"values", {{"bufferView", 3}}}};
    return d.glb();
  };
  EXPECT_EQ(load(sparse(5123, {1, 3}, 2), true).positions[3],
            Vec3(0.5, 0.5, 1.5));  // z + 1: the node
  EXPECT_CONTAINS(errorOf<InvalidInputError>(sparse(5126, {1, 3}, 1), true),
                  "sparse indices must be unsigned");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(sparse(5123, {1, 60000}, 2), true),
                  "sparse index 60000 out of range (4 elements)");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(sparse(5123, {0, 1, 2, 3, 0}, 5), true),
                  "sparse accessor count out of range");
  EXPECT_CONTAINS(errorOf<InvalidInputError>(sparse(5123, {1, 3}, 3), true),
                  "sparse indices: accessor reads past the end");
}

// ---- OBJ --------------------------------------------------------------------

TEST(HostileObj, OneFaceOfMillionsOfCornersIsBoundedWhileReading) {
  std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf";
  for (int i = 0; i < 500'000; ++i) text += i % 2 ? " 2" : " 3";
  text += " 1\n";
  LoadLimits limits;
  limits.max_triangles = 1000;
  try {
    readObj(test::bytesOf(text), "fan.obj", nullptr, limits);
    FAIL() << "loaded";
  } catch (const ResourceLimitError& e) {
    EXPECT_STREQ(e.what(), "fan.obj: more than 1000 triangles (the limit)");
  }
  // Within the default limits the same face is triangulated.
  EXPECT_EQ(readObj(test::bytesOf(text), "fan.obj").numFaces(), 499'999);
}

TEST(HostileObj, VertexCountIsBounded) {
  std::string text;
  for (int i = 0; i < 40; ++i) text += "v " + std::to_string(i) + " 0 0\n";
  text += "f 1 2 3\n";
  LoadLimits limits;
  limits.max_triangles = 10;  // 30 vertices
  try {
    readObj(test::bytesOf(text), "cloud.obj", nullptr, limits);
    FAIL() << "loaded";
  } catch (const ResourceLimitError& e) {
    EXPECT_STREQ(e.what(), "cloud.obj: more than 30 vertices (the limit)");
  }
  limits.max_triangles = 20;
  EXPECT_EQ(readObj(test::bytesOf(text), "cloud.obj", nullptr, limits).numVertices(), 40);
}

TEST(HostileObj, LongLinesAndDeepLookingTextAreFlat) {
  // The OBJ reader has no recursion: nesting-like text is just tokens.
  std::string text = "v 0 0 0\nv 1 0 0\nv 0 1 0\n# " + std::string(1'000'000, '[') + "\n";
  text += "g " + std::string(1'000'000, '{') + "\n";
  text += "vt " + std::string(1'000'000, '1') + "\nf 1 2 3\n";
  EXPECT_EQ(readObj(test::bytesOf(text), "long.obj").numFaces(), 1);
  // A coordinate of a million digits goes to strtod: infinite, refused.
  const std::string digits =
      "v 1" + std::string(1'000'000, '0') + " 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n";
  EXPECT_THROW(readObj(test::bytesOf(digits), "digits.obj"), InvalidInputError);
}

}  // namespace
}  // namespace aq
