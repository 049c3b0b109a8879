// The real models of ../shared/models (skipped when absent) and the
// assimp-testmodels corpus (skipped when the package is not installed).
#include <gtest/gtest.h>

#include <filesystem>
#include <set>

#include "clean.h"
#include "errors.h"
#include "io.h"
#include "test_util.h"
#include "topology.h"

namespace fs = std::filesystem;

namespace {

struct ModelExpectation {
  const char* file;
  int euler;       // of the repaired mesh
  int components;  // of the repaired mesh
};

class SharedModel : public ::testing::TestWithParam<ModelExpectation> {};

}  // namespace

TEST_P(SharedModel, LoadsAndRepairsToManifoldOrientedMesh) {
  AQ_REQUIRE_SHARED_MODEL(path, GetParam().file);
  const aq::TriangleMesh soup = aq::readMeshFile(path);
  aq::RepairReport report;
  const aq::TriangleMesh mesh = aq::clean(soup, &report);
  const aq::PolygonMeshCheck check = aq::checkPolygonMesh(aq::toPolygonMesh(mesh));
  EXPECT_TRUE(check.valid()) << path;
  EXPECT_EQ(check.nonmanifold_vertices, 0);
  EXPECT_EQ(check.inconsistent_edges, 0);
  EXPECT_NO_THROW(aq::Topology{mesh});
  EXPECT_EQ(check.euler_characteristic, GetParam().euler) << path;
  EXPECT_EQ(check.components, GetParam().components) << path;
  EXPECT_EQ(report.components, GetParam().components);
  EXPECT_GT(mesh.numFaces(), 0.95 * soup.numFaces()) << "repair must not throw away the mesh";
}

INSTANTIATE_TEST_SUITE_P(Models, SharedModel,
                         ::testing::Values(ModelExpectation{"spot.obj", 2, 1}, ModelExpectation{"fandisk.obj", 2, 1},
                                           ModelExpectation{"rocker-arm.obj", 0, 1},
                                           ModelExpectation{"cheburashka.obj", 2, 1},
                                           ModelExpectation{"stanford-bunny.obj", -3, 1},
                                           ModelExpectation{"teapot.obj", 2, 4},
                                           ModelExpectation{"suzanne.obj", 1, 3}),
                         [](const auto& info) {
                           std::string name = info.param.file;
                           name = name.substr(0, name.find('.'));
                           for (char& c : name)
                             if (c == '-') c = '_';
                           return name;
                         });

TEST(SharedModels, TeapotWeldingClosesSeams) {
  AQ_REQUIRE_SHARED_MODEL(path, "teapot.obj");
  const aq::TriangleMesh soup = aq::readMeshFile(path);
  // Raw boundary edges (before welding) vs after repair.
  const aq::PolygonMeshCheck raw = aq::checkPolygonMesh(aq::toPolygonMesh(soup));
  aq::RepairReport report;
  const aq::TriangleMesh mesh = aq::clean(soup, &report);
  const aq::PolygonMeshCheck repaired = aq::checkPolygonMesh(aq::toPolygonMesh(mesh));
  EXPECT_EQ(raw.boundary_edges, 1036);
  EXPECT_LT(repaired.boundary_edges, raw.boundary_edges / 4);
  EXPECT_GT(report.welded_vertices, 0);
}

TEST(SharedModels, BunnyUnreferencedVerticesAndHoles) {
  AQ_REQUIRE_SHARED_MODEL(path, "stanford-bunny.obj");
  aq::RepairReport report;
  const aq::TriangleMesh mesh = aq::clean(aq::readMeshFile(path), &report);
  EXPECT_EQ(report.unreferenced_vertices, 1113);
  EXPECT_EQ(aq::checkPolygonMesh(aq::toPolygonMesh(mesh)).boundary_edges, 223);
  EXPECT_EQ(report.boundary_loops, 5);
}

TEST(SharedModels, GltfAndGlbOfAModelMatchItsObj) {
  AQ_REQUIRE_SHARED_MODEL(path, "spot.obj");
  const aq::TriangleMesh obj = aq::readMeshFile(path);
  const aq::PolygonMesh poly = aq::toPolygonMesh(obj);
  for (aq::MeshFormat f : {aq::MeshFormat::Glb, aq::MeshFormat::Gltf}) {
    const aq::TriangleMesh back = aq::readMesh(aq::writeMesh(poly, f), f, "spot");
    ASSERT_EQ(back.numVertices(), obj.numVertices());
    ASSERT_EQ(back.triangles, obj.triangles);
  }
}

// Every file of Debian's assimp-testmodels corpus (OBJ, glTF2, invalid) must
// load or fail with an aq::Error, never crash or throw anything else.
TEST(AssimpCorpus, LoaderNeverCrashes) {
  const fs::path root = "/usr/share/assimp/models";
  if (!fs::exists(root)) GTEST_SKIP() << "assimp-testmodels not installed: skipping corpus test";
  int loaded = 0, rejected = 0;
  for (const char* folder : {"OBJ", "glTF2", "invalid"}) {
    if (!fs::exists(root / folder)) continue;
    for (const auto& entry : fs::recursive_directory_iterator(root / folder)) {
      if (!entry.is_regular_file()) continue;
      const std::string path = entry.path().string();
      if (aq::formatFromName(path) == aq::MeshFormat::Unknown && std::string(folder) != "invalid") continue;
      if (entry.file_size() > (64u << 20)) continue;
      try {
        const std::vector<uint8_t> bytes = aq::readFileBytes(path);
        const aq::MeshFormat format = aq::formatFromName(path);
        if (format == aq::MeshFormat::Unknown) {
          aq::readMesh(bytes, aq::MeshFormat::Unknown, path);
        } else {
          const aq::TriangleMesh soup = aq::readMeshFile(path);
          aq::clean(soup);
        }
        ++loaded;
      } catch (const aq::Error&) {
        ++rejected;
      } catch (const std::exception& e) {
        ADD_FAILURE() << path << ": unexpected exception " << e.what();
      }
    }
  }
  std::printf("assimp corpus: %d loaded, %d rejected with a clear error\n", loaded, rejected);
  EXPECT_GT(loaded, 20);
}

// The STL and PLY files of the corpus (and its invalid folder): each loads
// and repairs, or fails with one line naming the file; which do is known.
TEST(AssimpCorpus, StlAndPlyLoadOrFailClearly) {
  const fs::path root = "/usr/share/assimp/models";
  if (!fs::exists(root / "STL")) GTEST_SKIP() << "assimp-testmodels not installed: skipping";
  // Rejected on purpose: point clouds (no face element; issue623's header
  // puts the face list in the vertex element) and an empty file.
  const std::set<std::string> rejected_expected = {"issue623.ply", "points.ply", "pond.0.ply",
                                                   "empty.ply"};
  int loaded = 0;
  for (const char* folder : {"STL", "PLY", "invalid"}) {
    for (const auto& entry : fs::directory_iterator(root / folder)) {
      const std::string path = entry.path().string(), file = entry.path().filename().string();
      const aq::MeshFormat format = aq::formatFromName(path);
      if (std::string(folder) == "invalid" && format != aq::MeshFormat::Ply &&
          format != aq::MeshFormat::Stl)
        continue;
      try {
        // STL/formatDetection has no extension: the content says STL.
        const aq::TriangleMesh mesh = aq::clean(aq::readMeshFile(path));
        EXPECT_GT(mesh.numFaces(), 0) << path;
        EXPECT_EQ(rejected_expected.count(file), 0u) << path << " loaded";
        ++loaded;
      } catch (const aq::Error& e) {
        const std::string message = e.what();
        EXPECT_EQ(rejected_expected.count(file), 1u) << path << ": " << message;
        EXPECT_EQ(message.rfind(path + ": ", 0), 0u) << "names the file: " << message;
        EXPECT_EQ(message.find('\n'), std::string::npos) << message;
      }
    }
  }
  EXPECT_EQ(loaded, 9 + 5);  // 9 STL files, 5 PLY meshes
}

// Spider_ascii.stl and Spider_binary.stl are one part; the ASCII one holds
// 6 decimals, the binary one the full float32 values: the same mesh up to
// that rounding.
TEST(AssimpCorpus, SpiderAsciiAndBinaryAreTheSamePart) {
  const std::string dir = "/usr/share/assimp/models/STL/";
  if (!fs::exists(dir + "Spider_ascii.stl")) GTEST_SKIP() << "assimp-testmodels not installed";
  const aq::TriangleMesh ascii = aq::readMeshFile(dir + "Spider_ascii.stl");
  const aq::TriangleMesh binary = aq::readMeshFile(dir + "Spider_binary.stl");
  ASSERT_EQ(ascii.triangles, binary.triangles);
  ASSERT_EQ(ascii.numVertices(), binary.numVertices());
  double worst = 0;
  for (int v = 0; v < ascii.numVertices(); ++v)
    worst = std::max(worst, (ascii.positions[v] - binary.positions[v]).lpNorm<Eigen::Infinity>());
  EXPECT_LE(worst, 6e-7);
}

// Every input a fuzzer once crashed on (fuzz/regressions/obj-*, stl-*, ply-* and gltf-*,
// the latter with libFuzzer's selector byte first) must now load or fail cleanly.
TEST(FuzzRegressions, ReplayWithoutCrash) {
  const fs::path dir = fs::path(AQ_SOURCE_DIR) / "fuzz" / "regressions";
  ASSERT_TRUE(fs::exists(dir)) << dir;
  int replayed = 0;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    std::vector<uint8_t> bytes = aq::readFileBytes(entry.path().string());
    try {
      if (name.rfind("obj-", 0) == 0) {
        aq::clean(aq::readObj(bytes, name));
      } else if (name.rfind("stl-", 0) == 0) {
        aq::clean(aq::readStl(bytes, name));
      } else if (name.rfind("ply-", 0) == 0) {
        aq::clean(aq::readPly(bytes, name));
      } else if (name.rfind("gltf-", 0) == 0 && !bytes.empty()) {
        const bool binary = bytes[0] & 1;
        bytes.erase(bytes.begin());
        aq::clean(aq::readGltf(bytes, binary, name, {}));
      } else {
        continue;
      }
    } catch (const aq::Error&) {
    }
    ++replayed;
  }
  EXPECT_GE(replayed, 2);
}
