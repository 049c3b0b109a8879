// Hostile, degenerate and huge inputs (issue 8): the whole pipeline must end
// with a valid mesh that has the repaired input's topology, or with a clear
// aq::Error — never a crash, a hang or an invalid result.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <string>
#include <vector>

#include "../fuzz/fuzz_mesh_bytes.h"
#include "clean.h"
#include "errors.h"
#include "io.h"
#include "pipeline.h"
#include "shapes.h"
#include "test_util.h"
#include "topology.h"

namespace aq {
namespace {

using test::append;
using test::translated;

// Boundary surface of a set of unit voxels, each face split into k x k quads
// (two triangles each), outward oriented. The soup is welded by clean().
TriangleMesh voxelSurface(const std::set<std::array<int, 3>>& voxels, int k) {
  TriangleMesh soup;
  for (const auto& v : voxels) {
    for (int axis = 0; axis < 3; ++axis)
      for (int side = 0; side < 2; ++side) {
        std::array<int, 3> n = v;
        n[axis] += side ? 1 : -1;
        if (voxels.count(n)) continue;  // interior face
        const int a = (axis + 1) % 3, b = (axis + 2) % 3;
        for (int i = 0; i < k; ++i)
          for (int j = 0; j < k; ++j) {
            Vec3 corner[4];
            const int du[4] = {0, 1, 1, 0}, dv[4] = {0, 0, 1, 1};
            for (int c = 0; c < 4; ++c) {
              Vec3 p(v[0], v[1], v[2]);
              p[axis] += side;
              p[a] += double(i + du[c]) / k;
              p[b] += double(j + dv[c]) / k;
              corner[c] = p;
            }
            const int base = soup.numVertices();
            // e_a x e_b = +e_axis: counter-clockwise seen from +axis.
            if (side) {
              for (int c : {0, 1, 2, 3}) soup.positions.push_back(corner[c]);
            } else {
              for (int c : {0, 3, 2, 1}) soup.positions.push_back(corner[c]);
            }
            soup.triangles.push_back({base, base + 1, base + 2});
            soup.triangles.push_back({base, base + 2, base + 3});
          }
      }
  }
  return soup;
}

struct Outcome {
  bool ok = false;  // a result (else a clear aq::Error was raised)
  std::string error;
  int vertices = 0;
  Statistics stats;
  PolygonMesh result;
  TriangleMesh input;  // repaired input
};

const char* modeName(RemeshMode mode) {
  return mode == RemeshMode::Uniform ? "uniform" : "anisotropic";
}

// Runs load + remesh; when a result comes back it must be a valid polygon mesh
// with the repaired input's Euler characteristic and components.
Outcome runPipeline(const TriangleMesh& soup, RemeshMode mode, int target, bool error_allowed,
                    const LoadLimits& limits = {}, double spacing = 0.0) {
  Outcome out;
  Pipeline p;
  RemeshOptions options;
  options.mode = mode;
  options.target_vertices = target;
  options.limits = limits;
  options.spacing = spacing;
  const auto start = std::chrono::steady_clock::now();
  try {
    p.loadSoup(soup, "hostile");
    out.input = p.inputMesh();
    p.remesh(options);
  } catch (const Error& e) {
    out.error = e.what();
    EXPECT_FALSE(out.error.empty());
    EXPECT_TRUE(error_allowed) << modeName(mode) << ": unexpected error: " << e.what();
    std::printf("  [%s] error after %.0f ms: %s\n", modeName(mode), elapsedMs(start), e.what());
    std::fflush(stdout);
    return out;
  }
  out.ok = true;
  out.result = p.result();
  out.stats = p.statistics();
  out.vertices = out.result.numVertices();
  const PolygonMeshCheck c = checkPolygonMesh(out.result);
  EXPECT_TRUE(c.valid()) << modeName(mode) << ": nonmanifold edges " << c.nonmanifold_edges
                         << ", inconsistent " << c.inconsistent_edges << ", nonmanifold vertices "
                         << c.nonmanifold_vertices << ", degenerate faces " << c.degenerate_faces;
  EXPECT_GT(c.faces, 0) << modeName(mode);
  EXPECT_EQ(c.euler_characteristic, out.stats.input.euler_characteristic) << modeName(mode);
  EXPECT_EQ(c.components, out.stats.input.components) << modeName(mode);
  EXPECT_EQ(c.boundary_loops, out.stats.input.boundary_loops) << modeName(mode);
  for (const Vec3& q : out.result.positions) EXPECT_TRUE(q.allFinite());
  std::printf("  [%s] %d -> %d vertices, %d faces (%d quads), chi %d, %d components, %.0f ms%s%s\n",
              modeName(mode), out.stats.input.vertices, out.vertices, c.faces,
              out.stats.output.quads, c.euler_characteristic, c.components, elapsedMs(start),
              out.stats.output.note.empty() ? "" : "; ", out.stats.output.note.c_str());
  std::fflush(stdout);
  return out;
}

// Both modes.
std::vector<Outcome> runBoth(const TriangleMesh& soup, int target, bool error_allowed = false) {
  return {runPipeline(soup, RemeshMode::Anisotropic, target, error_allowed),
          runPipeline(soup, RemeshMode::Uniform, target, error_allowed)};
}

// ---- tiny and degenerate surfaces ----------------------------------------

TEST(Hostile, SingleTriangle) {
  TriangleMesh m;
  m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0)};
  m.triangles = {{0, 1, 2}};
  for (const Outcome& o : runBoth(m, 200, /*error_allowed=*/true)) {
    if (o.ok) {
      EXPECT_EQ(o.stats.input.euler_characteristic, 1);
    }
  }
}

TEST(Hostile, TwoDisconnectedTriangles) {
  TriangleMesh m;
  m.positions = {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(0, 1, 0),
                 Vec3(5, 0, 1), Vec3(6, 0, 1), Vec3(5, 1, 1)};
  m.triangles = {{0, 1, 2}, {3, 4, 5}};
  for (const Outcome& o : runBoth(m, 200, /*error_allowed=*/true)) {
    if (o.ok) {
      EXPECT_EQ(o.stats.input.components, 2);
    }
  }
}

TEST(Hostile, FlatSquare) {
  // All curvature zero: the field has nothing to align to.
  const TriangleMesh m = shapes::grid(12);
  for (const Outcome& o : runBoth(m, 200)) {
    ASSERT_TRUE(o.ok);
    EXPECT_EQ(o.stats.input.boundary_loops, 1);
    for (const Vec3& p : o.result.positions) EXPECT_NEAR(p.z(), 0.0, 1e-12);
  }
}

TEST(Hostile, NeedleThinCylinder) {
  // r = 0.001, h = 1: the diagonal is the height; the circumference is 0.6 % of it.
  const TriangleMesh m = shapes::cylinder(0.001, 1.0, 12, 300);
  for (const Outcome& o : runBoth(m, 300)) {
    ASSERT_TRUE(o.ok);
    EXPECT_EQ(o.stats.input.boundary_loops, 2);
    for (const Vec3& p : o.result.positions) {
      EXPECT_LE(std::hypot(p.x(), p.y()), 0.001 * (1 + 1e-9));
      EXPECT_GE(p.z(), -1e-9);
      EXPECT_LE(p.z(), 1 + 1e-9);
    }
  }
}

TEST(Hostile, MillionDuplicateVertices) {
  // A sphere whose every triangle has its own vertices, each face repeated 16
  // times (rotated corners), plus unreferenced duplicates: 1,000,000 vertices.
  const TriangleMesh sphere = shapes::icosphere(5);  // 20480 faces, 10242 vertices
  TriangleMesh soup;
  for (int copy = 0; copy < 16; ++copy)
    for (const auto& t : sphere.triangles) {
      const int base = soup.numVertices();
      for (int i = 0; i < 3; ++i) soup.positions.push_back(sphere.positions[t[(i + copy) % 3]]);
      soup.triangles.push_back({base, base + 1, base + 2});
    }
  for (int i = 0; soup.numVertices() < 1'000'000; ++i)
    soup.positions.push_back(sphere.positions[i % sphere.numVertices()]);
  ASSERT_EQ(soup.numVertices(), 1'000'000);
  for (const Outcome& o : runBoth(soup, 400)) {
    ASSERT_TRUE(o.ok);
    EXPECT_EQ(o.stats.input.vertices, sphere.numVertices());
    EXPECT_EQ(o.stats.input.faces, sphere.numFaces());
    EXPECT_EQ(o.stats.input.repairs.duplicate_faces, 15 * sphere.numFaces());
    EXPECT_EQ(o.stats.input.euler_characteristic, 2);
  }
}

TEST(Hostile, SelfIntersectingSpheres) {
  // Two interpenetrating spheres in one soup: two closed components crossing each other.
  TriangleMesh m = shapes::icosphere(3);
  append(m, translated(shapes::icosphere(3), Vec3(0.8, 0.3, 0.1)));
  for (const Outcome& o : runBoth(m, 400)) {
    ASSERT_TRUE(o.ok);
    EXPECT_EQ(o.stats.input.components, 2);
    EXPECT_EQ(o.stats.input.euler_characteristic, 4);
  }
}

TEST(Hostile, NonManifoldFan) {
  // Five faces on one edge (0, 1), fanned around it.
  TriangleMesh m;
  m.positions = {Vec3(0, 0, 0), Vec3(0, 0, 1)};
  for (int i = 0; i < 5; ++i) {
    const double a = 2 * M_PI * i / 5;
    m.positions.emplace_back(std::cos(a), std::sin(a), 0.5);
    m.triangles.push_back({0, 1, 2 + i});
  }
  for (const Outcome& o : runBoth(m, 200, /*error_allowed=*/true)) {
    if (!o.ok) continue;
    EXPECT_GT(o.stats.input.repairs.nonmanifold_edges, 0);
    const PolygonMeshCheck c = checkPolygonMesh(toPolygonMesh(o.input));
    EXPECT_TRUE(c.valid());
  }
}

TEST(Hostile, NonManifoldFanOnSurface) {
  // A closed surface (octahedron-like fan of a sphere) with three extra fins on one edge.
  TriangleMesh m = shapes::icosphere(2);
  const auto t = m.triangles[0];
  for (int i = 0; i < 3; ++i) {
    m.positions.push_back(Vec3(0.3 * i, 2.0, 0.5 * i));
    m.triangles.push_back({t[0], t[1], m.numVertices() - 1});
  }
  for (const Outcome& o : runBoth(m, 300)) {
    ASSERT_TRUE(o.ok);
    EXPECT_GT(o.stats.input.repairs.nonmanifold_edges, 0);
  }
}

// ---- loaders: lying headers, zero normals --------------------------------

const char* kTetraObj =
    "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
    "f 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n";

TEST(Hostile, ObjCommentClaimsBillionVertices) {
  const std::string text = "# 1000000000 vertices, 2000000000 faces\n# vertex count: 1000000000\n" +
                           std::string(kTetraObj);
  const TriangleMesh m = readObj(test::bytesOf(text), "liar.obj");
  EXPECT_EQ(m.numVertices(), 4);
  EXPECT_EQ(m.numFaces(), 4);
  // A face that refers to vertex 1000000000 (as if the claim were true).
  EXPECT_THROW(readObj(test::bytesOf(std::string(kTetraObj) + "f 1 2 1000000000\n"), "liar.obj"),
               InvalidInputError);
  EXPECT_THROW(
      readObj(test::bytesOf(std::string(kTetraObj) + "f 1 2 99999999999999999999\n"), "liar.obj"),
      InvalidInputError);
}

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

// A tetrahedron as glTF: positions (48 bytes), normals (48 bytes, all zero),
// indices (24 bytes, uint16). `accessors_json` may override the accessors.
std::string tetraGltf(const std::string& accessors_json = "") {
  std::vector<uint8_t> buf;
  for (float f : {0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f}) put(buf, f);
  for (int i = 0; i < 12; ++i) put(buf, 0.0f);
  for (uint16_t i : {0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3}) put(buf, i);
  const std::string accessors =
      accessors_json.empty()
          ? R"([{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3","min":[0,0,0],"max":[1,1,1]},
               {"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"},
               {"bufferView":2,"componentType":5123,"count":12,"type":"SCALAR"}])"
          : accessors_json;
  return R"({"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0]}],"nodes":[{"mesh":0}],
    "meshes":[{"primitives":[{"attributes":{"POSITION":0,"NORMAL":1},"indices":2}]}],
    "buffers":[{"byteLength":120,"uri":"data:application/octet-stream;base64,)" +
         base64(buf) + R"("}],
    "bufferViews":[{"buffer":0,"byteOffset":0,"byteLength":48},{"buffer":0,"byteOffset":48,"byteLength":48},
                   {"buffer":0,"byteOffset":96,"byteLength":24}],
    "accessors":)" +
         accessors + "}";
}

TEST(Hostile, GltfAccessorCountBeyondBuffer) {
  // Sanity: the well-formed file loads.
  EXPECT_EQ(readGltf(test::bytesOf(tetraGltf()), false, "ok.gltf", {}).numFaces(), 4);
  // Counts past the 4 positions / 12 indices the buffer holds, up to absurd ones.
  for (const char* count : {"1000000000", "4294967295", "2147483648", "13"}) {
    const std::string accessors = std::string(R"([{"bufferView":0,"componentType":5126,"count":)") +
                                  count + R"(,"type":"VEC3"},
               {"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"},
               {"bufferView":2,"componentType":5123,"count":12,"type":"SCALAR"}])";
    EXPECT_THROW(readGltf(test::bytesOf(tetraGltf(accessors)), false, "liar.gltf", {}), Error)
        << "POSITION count " << count;
    const std::string index_accessors =
        std::string(R"([{"bufferView":0,"componentType":5126,"count":4,"type":"VEC3"},
               {"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"},
               {"bufferView":2,"componentType":5123,"count":)") +
        count + R"(,"type":"SCALAR"}])";
    EXPECT_THROW(readGltf(test::bytesOf(tetraGltf(index_accessors)), false, "liar.gltf", {}), Error)
        << "index count " << count;
  }
  // A sparse accessor without a buffer view claims a billion zero positions:
  // it must be refused without allocating them.
  const std::string sparse = R"([{"componentType":5126,"count":1000000000,"type":"VEC3",
      "sparse":{"count":1,"indices":{"bufferView":2,"componentType":5123},"values":{"bufferView":0}}},
               {"bufferView":1,"componentType":5126,"count":4,"type":"VEC3"},
               {"bufferView":2,"componentType":5123,"count":12,"type":"SCALAR"}])";
  EXPECT_THROW(readGltf(test::bytesOf(tetraGltf(sparse)), false, "sparse.gltf", {}), Error);
  // A GLB header that claims 4 GB.
  std::vector<uint8_t> glb = {'g', 'l', 'T', 'F', 2, 0, 0, 0, 0xff, 0xff, 0xff, 0xff};
  glb.resize(64, 0);
  EXPECT_THROW(readGltf(glb, true, "liar.glb", {}), InvalidInputError);
}

TEST(Hostile, ZeroLengthNormals) {
  const std::string obj =
      "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nvn 0 0 0\nvn 0 0 0\n"
      "f 1//1 3//1 2//1\nf 1//2 2//2 4//2\nf 1//1 4//1 3//1\nf 2//2 3//2 4//2\n";
  const TriangleMesh from_obj = readObj(test::bytesOf(obj), "zero-normals.obj");
  const TriangleMesh from_gltf =
      readGltf(test::bytesOf(tetraGltf()), false, "zero-normals.gltf", {});
  // Normals carry no surface: both loaders give the same tetrahedron, which
  // the pipeline then remeshes (once: the soups are identical).
  ASSERT_EQ(from_obj.numFaces(), 4);
  ASSERT_EQ(from_gltf.numFaces(), 4);
  ASSERT_EQ(from_gltf.numVertices(), from_obj.numVertices());
  for (int v = 0; v < from_obj.numVertices(); ++v)
    EXPECT_EQ(from_gltf.positions[v], from_obj.positions[v]);
  EXPECT_EQ(from_gltf.triangles, from_obj.triangles);
  for (const Outcome& o : runBoth(from_gltf, 200, /*error_allowed=*/true)) {
    if (o.ok) {
      EXPECT_EQ(o.stats.input.euler_characteristic, 2);
    }
  }
}

// ---- extreme coordinates -------------------------------------------------

TEST(Hostile, ExtremeMagnitudes) {
  const TriangleMesh unit = shapes::torus(1.0, 0.4, 48, 20);
  std::vector<Outcome> reference = runBoth(unit, 150);
  for (double scale : {1e30, 1e-30}) {
    SCOPED_TRACE(scale);
    const Vec3 offset = Vec3(3, -2, 1) * scale;
    const std::vector<Outcome> scaled = runBoth(translated(unit, offset, scale), 150);
    for (int m = 0; m < 2; ++m) {
      ASSERT_TRUE(scaled[m].ok && reference[m].ok);
      // Normalization makes the work scale-free: the same mesh, scaled back,
      // up to where the last bits of the normalized coordinates decide. On
      // this torus they do: its parameterization has a free global phase and
      // a few line ends whose places rounding picks, which moves a 150-vertex
      // result's lines by a fraction of a cell (its outline by up to ~5 %).
      EXPECT_NEAR(scaled[m].vertices, reference[m].vertices, 0.08 * reference[m].vertices + 2);
      const BoundingBox box = boundingBox(scaled[m].result.positions);
      const BoundingBox ref = boundingBox(reference[m].result.positions);
      const double diag = ref.diagonal();
      EXPECT_LT(((box.min - offset) / scale - ref.min).norm(), 0.06 * diag);
      EXPECT_LT(((box.max - offset) / scale - ref.max).norm(), 0.06 * diag);
      EXPECT_NEAR(box.diagonal() / scale, diag, 0.06 * diag);
      EXPECT_LT(scaled[m].stats.error.hausdorff, 0.06);
      EXPECT_NEAR(scaled[m].stats.error.hausdorff, reference[m].stats.error.hausdorff, 0.025);
    }
  }
}

TEST(Hostile, FarBeyondMagnitudesCleanOrClearError) {
  // 1e-150: squared lengths underflow; the repair must still keep every face
  // (it once dropped them all as "degenerate"). 1e200 / 1e-300: the diagonal
  // itself over/underflows: a clear error.
  const TriangleMesh unit = shapes::torus(1.0, 0.4, 24, 12);
  RepairReport report;
  const TriangleMesh tiny = clean(translated(unit, Vec3::Zero(), 1e-150), &report);
  EXPECT_EQ(tiny.numFaces(), unit.numFaces());
  EXPECT_EQ(report.degenerate_faces, 0);
  for (double scale : {1e200, 1e-300})
    EXPECT_THROW(clean(translated(unit, Vec3::Zero(), scale)), InvalidInputError) << scale;
}

// Every triangle split at a point 2 % of its height from one side: the same surface as long
// needles and fans (CAD exports tessellate flat faces so). The result must be valid, on
// target and mostly quads whatever the tessellation, and its error near the clean input's.
// Not yet as near as it should be (BENCHMARKS.md, session 9): anisotropic, the curl
// correction leaves the parameterization singular faces on the slivered torus that the clean
// one has none of (line ends, so repairs), and the RMS is 1.9 times the clean one (the
// Hausdorff distance 1.5 times); the bounds below guard against worse, the goal is the
// clean result. At 800 vertices the torus is in a regime where one line more or less moves
// the RMS by half: with the anisotropic field of session 11 the clean torus went 0.00161 ->
// 0.00119 and the slivered one 0.00300 -> 0.00352 (2.97x, Hausdorff 3.5x); at 500, 1500 and
// 2000 vertices the slivered one is within 1.0-1.17x of the clean one before and after, and
// at 1000 it was 0.62x before and is 1.46x now.
TriangleMesh slivered(const TriangleMesh& mesh) {
  TriangleMesh out;
  out.positions = mesh.positions;
  for (size_t t = 0; t < mesh.triangles.size(); ++t) {
    const auto& tri = mesh.triangles[t];
    const double u = 0.2 + 0.6 * static_cast<double>((t * 7919) % 101) / 100.0, w = 0.02;
    const Vec3 on_side = (1 - u) * mesh.positions[tri[0]] + u * mesh.positions[tri[1]];
    out.positions.push_back((1 - w) * on_side + w * mesh.positions[tri[2]]);
    const int n = out.numVertices() - 1;
    out.triangles.push_back({tri[0], tri[1], n});
    out.triangles.push_back({tri[1], tri[2], n});
    out.triangles.push_back({tri[2], tri[0], n});
  }
  return out;
}

TEST(Hostile, SliversRemeshLikeTheirSurface) {
  const TriangleMesh clean_torus = shapes::torus(1.0, 0.4, 64, 24);
  const std::vector<Outcome> reference = runBoth(clean_torus, 800);
  const std::vector<Outcome> sliver = runBoth(slivered(clean_torus), 800);
  for (int m = 0; m < 2; ++m) {
    SCOPED_TRACE(m == 0 ? "anisotropic" : "uniform");
    ASSERT_TRUE(sliver[m].ok && reference[m].ok);
    EXPECT_NEAR(sliver[m].vertices, 800, 40);
    EXPECT_GE(sliver[m].stats.output.quads, 0.85 * sliver[m].stats.output.faces);
    std::printf("  rms %.6f (clean %.6f), hausdorff %.5f (clean %.5f)\n",
                sliver[m].stats.error.rms, reference[m].stats.error.rms,
                sliver[m].stats.error.hausdorff, reference[m].stats.error.hausdorff);
    EXPECT_LT(sliver[m].stats.error.rms, 3.2 * reference[m].stats.error.rms);
    EXPECT_LT(sliver[m].stats.error.hausdorff, 4.0 * reference[m].stats.error.hausdorff);
  }
}

// ---- topology at scale ---------------------------------------------------

TEST(Hostile, HolesSmallerThanTheSpacingLeaveTheBudgetFree) {
  // A plate of 120 x 120 x 1 voxels with a 4 x 4 grid of one-voxel holes
  // (genus 16), far smaller than the output's spacing, which the dense lines
  // miss: each lies in a cell to be repaired. Such a cell joins its
  // neighbours up to a bounded area, so the lines beside the holes need not
  // stay to the end of the elimination: at 500 vertices they kept 835
  // before (the sequence could not go lower), then 529; 556 with the
  // anisotropic field of session 11 (more singularities on the holes' rims).
  std::set<std::array<int, 3>> voxels;
  for (int i = 0; i < 120; ++i)
    for (int j = 0; j < 120; ++j)
      if (!(i % 30 == 15 && j % 30 == 15)) voxels.insert({i, j, 0});
  const TriangleMesh plate = voxelSurface(voxels, 1);
  for (int target : {500, 1000}) {
    const Outcome o = runPipeline(plate, RemeshMode::Anisotropic, target, false);
    ASSERT_TRUE(o.ok);
    EXPECT_EQ(o.stats.input.euler_characteristic, 2 - 2 * 16);
    EXPECT_NEAR(o.vertices, target, (target == 500 ? 0.15 : 0.05) * target);
    EXPECT_GE(o.stats.output.quads, 0.85 * o.stats.output.faces);
    EXPECT_LT(o.stats.output.repaired_area_fraction, 0.25);
  }
}

TEST(Hostile, HundredHoles) {
  // A thick plate (21 x 21 x 1 voxels) with a 10 x 10 grid of square holes: genus 100.
  std::set<std::array<int, 3>> voxels;
  for (int i = 0; i < 21; ++i)
    for (int j = 0; j < 21; ++j)
      if (i % 2 == 0 || j % 2 == 0) voxels.insert({i, j, 0});
  const TriangleMesh plate = voxelSurface(voxels, 1);
  for (const Outcome& o : runBoth(plate, 1000)) {
    ASSERT_TRUE(o.ok);
    EXPECT_EQ(o.stats.input.components, 1);
    EXPECT_EQ(o.stats.input.euler_characteristic, 2 - 2 * 100);
  }
}

TEST(Hostile, PartTooSmallForTheLinesIsKeptAsTrianglesAlone) {
  // A unit sphere and one 50 times smaller: no dense line set closes the small
  // one, so every prefix near the target is invalid there. Only that part
  // falls back to its input triangles; the large one is still quads near the
  // budget (it used to shrink to 151 vertices, the nearest valid line set).
  const TriangleMesh big = shapes::icosphere(4), tiny = shapes::icosphere(2);
  TriangleMesh m = big;
  append(m, translated(tiny, Vec3(3, 0, 0), 0.02));
  Pipeline p;
  p.loadSoup(m, "big-and-tiny.obj");
  RemeshOptions options;
  options.target_vertices = 500;
  p.remesh(options);
  const Statistics& s = p.statistics();
  test::expectSameTopologyAsInput(p, "big and tiny sphere");
  // The tiny sphere as a few triangles of its own (coarsened towards the
  // spacing: the 162 vertices of its input would spend a third of the
  // budget on a part smaller than a cell), the big one quads near the budget.
  EXPECT_NE(s.output.note.find("remeshed from their own triangles"), std::string::npos)
      << s.output.note;
  EXPECT_NEAR(s.output.vertices, 500, 25) << s.output.note;
  const auto& repaired = p.repairedFaces();
  const int tiny_faces = static_cast<int>(std::count(repaired.begin(), repaired.end(), 1));
  EXPECT_GE(tiny_faces, 4);  // a tetrahedron at least
  EXPECT_LE(tiny_faces, 40);
  EXPECT_GE(s.output.quads, 0.9 * (s.output.faces - tiny_faces)) << s.output.note;
  EXPECT_LT(s.error.rms, 0.01);
}

TEST(Hostile, ThousandSmallSpheres) {
  TriangleMesh m;
  for (int i = 0; i < 10; ++i)
    for (int j = 0; j < 10; ++j)
      for (int k = 0; k < 10; ++k)
        append(m, translated(shapes::icosphere(0), Vec3(3 * i, 3 * j, 3 * k)));
  for (const Outcome& o : runBoth(m, 500)) {
    ASSERT_TRUE(o.ok);
    EXPECT_EQ(o.stats.input.components, 1000);
    EXPECT_EQ(o.stats.input.euler_characteristic, 2000);
    EXPECT_EQ(o.stats.input.faces, 20000);
    // 1000 closed parts need at least 4000 vertices: the note says why the
    // budget is missed, beside what else it reports.
    EXPECT_GE(o.stats.output.vertices, 4000);
    EXPECT_FALSE(o.stats.output.target_reached);
    EXPECT_NE(o.stats.output.note.find("target 500 not reached: " +
                                       std::to_string(o.stats.output.vertices) +
                                       " vertices are the fewest found for an input of 1000 "
                                       "part(s), 0 boundary loop(s) and genus 0"),
              std::string::npos)
        << o.stats.output.note;
  }
}

}  // namespace
}  // namespace aq

// ---- resource limits -----------------------------------------------------

namespace aq {
namespace {

TEST(HostileLimits, MemoryEstimateGrowsWithSize) {
  EXPECT_GT(estimatePeakMemoryMb(1'000'000), 1200.0);  // measured 876 MB for a 1M-triangle torus
  EXPECT_LT(estimatePeakMemoryMb(1'000'000), 2400.0);
  EXPECT_GT(estimatePeakMemoryMb(2'000'000), 1.9 * estimatePeakMemoryMb(1'000'000) - 20);
  EXPECT_GT(estimatePeakMemoryMb(1000, 1'000'000), estimatePeakMemoryMb(1000, 1000));
  // The default limit admits the real models and the issue's 1M-triangle meshes.
  EXPECT_LT(estimatePeakMemoryMb(1'000'000, 100'000),
            static_cast<double>(LoadLimits().max_memory_mb));
}

TEST(HostileLimits, RemeshRefusedBeforeWork) {
  const TriangleMesh sphere = shapes::icosphere(4);  // 5120 triangles
  LoadLimits limits;
  limits.max_memory_mb = 30;
  ASSERT_GT(estimatePeakMemoryMb(sphere.triangles.size(), 300), 30.0);
  bool progressed_past_clean = false;
  Pipeline p([&](const std::string& stage, double) {
    if (stage != "load" && stage != "clean") progressed_past_clean = true;
    return true;
  });
  p.loadSoup(sphere, "big.obj");
  RemeshOptions options;
  options.target_vertices = 300;
  options.limits = limits;
  try {
    p.remesh(options);
    FAIL() << "no ResourceLimitError";
  } catch (const ResourceLimitError& e) {
    const std::string message = e.what();
    EXPECT_NE(message.find("big.obj: 5120 triangles"), std::string::npos) << message;
    EXPECT_NE(message.find("MB, more than the limit of 30 MB"), std::string::npos) << message;
  }
  EXPECT_FALSE(progressed_past_clean);
  // A huge target on a small mesh is refused too (the dense lines would not fit).
  options.limits = LoadLimits();
  options.target_vertices = 100'000'000;
  EXPECT_THROW(p.remesh(options), ResourceLimitError);
  // Within the limit the same pipeline works.
  options.target_vertices = 300;
  p.remesh(options);
  EXPECT_GT(p.result().numFaces(), 0);
}

TEST(HostileLimits, LoadRefusedBeforeClean) {
  const TriangleMesh sphere = shapes::icosphere(4);
  const std::vector<uint8_t> obj = writeObj(toPolygonMesh(sphere));
  LoadLimits limits;
  limits.max_memory_mb = 16;
  Pipeline p;
  EXPECT_THROW(p.load(obj, MeshFormat::Obj, "big.obj", {}, limits), ResourceLimitError);
  EXPECT_FALSE(p.loaded());
  p.load(obj, MeshFormat::Obj, "big.obj", {}, LoadLimits());
  EXPECT_EQ(p.inputMesh().numFaces(), 5120);
}

std::string readText(const std::string& path) {
  std::ifstream in(path);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

TEST(HostileLimits, CliMaxMemory) {
  const std::string dir = ::testing::TempDir();
  const std::string input = dir + "hostile_sphere.obj", output = dir + "hostile_out.obj",
                    err = dir + "hostile_err.txt", stats = dir + "hostile_stats.json";
  writeFileAtomic(input, writeObj(toPolygonMesh(shapes::icosphere(4))));
  std::remove(output.c_str());
  const std::string cli = AQ_CLI_PATH;
  int rc = std::system(
      (cli + " " + input + " -o " + output + " --max-memory 1 --quiet 2>" + err).c_str());
  ASSERT_TRUE(WIFEXITED(rc));
  EXPECT_EQ(WEXITSTATUS(rc), 1);
  const std::string message = readText(err);
  EXPECT_NE(message.find("more than the limit of 1 MB"), std::string::npos) << message;
  EXPECT_FALSE(std::ifstream(output).good()) << "partial output written";
  rc = std::system((cli + " " + input + " --max-memory 0 --quiet 2>" + err).c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 2);
  // Within the default limit: the measured peak stays below the estimate.
  rc = std::system((cli + " " + input + " -o " + output + " --target-vertices 500 --stats " +
                    stats + " --quiet 2>" + err)
                       .c_str());
  ASSERT_EQ(WEXITSTATUS(rc), 0) << readText(err);
  const std::string json = readText(stats);
  const size_t at = json.find("\"peak_memory_mb\"");
  ASSERT_NE(at, std::string::npos);
  const double peak = std::atof(json.c_str() + json.find(':', at) + 1);
  EXPECT_GT(peak, 0.0);
  // The estimate is fitted to uninstrumented builds (28 MB measured here, 45
  // estimated); AddressSanitizer's shadow memory, redzones and quarantine add
  // a multiple plus a fixed part (194 MB measured for this run).
#if defined(__has_feature)
#if __has_feature(address_sanitizer)  // clang's spelling of __SANITIZE_ADDRESS__
#define AQ_ADDRESS_SANITIZER 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(AQ_ADDRESS_SANITIZER)
  const double instrumentation = 4.0, fixed_mb = 256.0;
#else
  const double instrumentation = 1.0, fixed_mb = 0.0;
#endif
  EXPECT_LT(peak, instrumentation * estimatePeakMemoryMb(5120, 500) + fixed_mb)
      << "estimate too optimistic";
}

}  // namespace
}  // namespace aq

// ---- replay of whole-pipeline fuzz findings --------------------------------

namespace aq {
namespace {

TEST(HostileFuzz, DecodesSeed) {
  // The tetrahedron seed of scripts/fuzz.sh.
  const std::vector<uint8_t> seed = {0x10, 0x41, 0, 0, 0, 0x10, 0, 0, 0, 0x10, 0, 0, 0,
                                     0x10, 0,    2, 1, 0, 1,    3, 0, 3, 2,    1, 2, 3};
  fuzz::FuzzCase fc;
  ASSERT_TRUE(fuzz::decodeMeshBytes(seed.data(), seed.size(), &fc));
  EXPECT_EQ(fc.soup.numVertices(), 4);
  EXPECT_EQ(fc.soup.numFaces(), 4);
  EXPECT_EQ(fc.options.target_vertices, 8);
  EXPECT_EQ(fc.options.mode, RemeshMode::Anisotropic);
  EXPECT_EQ(fc.options.spacing, 0.15);
  EXPECT_EQ(fc.soup.positions[3], Vec3(0, 0, 1));
}

// fuzz/regressions/pipeline-*: inputs that once crashed fuzz_pipeline. Each
// must now end in a valid result or an aq::Error.
TEST(HostileFuzz, ReplayPipelineRegressions) {
  namespace fs = std::filesystem;
  const fs::path dir = fs::path(AQ_SOURCE_DIR) / "fuzz" / "regressions";
  ASSERT_TRUE(fs::exists(dir)) << dir;
  int replayed = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name.rfind("pipeline-", 0) != 0) continue;
    SCOPED_TRACE(name);
    const std::vector<uint8_t> bytes = readFileBytes(entry.path().string());
    fuzz::FuzzCase fc;
    if (!fuzz::decodeMeshBytes(bytes.data(), bytes.size(), &fc)) continue;
    runPipeline(fc.soup, fc.options.mode, fc.options.target_vertices, /*error_allowed=*/true,
                LoadLimits(), fc.options.spacing);
    ++replayed;
  }
  std::printf("  replayed %d pipeline regressions\n", replayed);
}

}  // namespace
}  // namespace aq
