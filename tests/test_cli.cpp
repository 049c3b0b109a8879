// The anisoquad command: exit codes, messages, outputs, statistics schema.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "io.h"
#include "shapes.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace {

struct RunResult {
  int code;
  std::string err;
};

class Cli : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("aq_cli_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string file(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(file(name)) << text;
  }

  RunResult run(const std::string& args) const {
    const std::string err = file("stderr.txt");
    const std::string command =
        std::string(AQ_CLI_PATH) + " " + args + " >" + file("stdout.txt") + " 2>" + err;
    const int status = std::system(command.c_str());
    std::ifstream in(err);
    std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    return {WIFEXITED(status) ? WEXITSTATUS(status) : -1, text};
  }

  fs::path dir_;
};

}  // namespace

TEST_F(Cli, ConvertsAndWritesStatistics) {
  const aq::PolygonMesh sphere = aq::toPolygonMesh(aq::shapes::icosphere(3));
  aq::writeFileAtomic(file("sphere.obj"), aq::writeObj(sphere));
  const RunResult r = run(file("sphere.obj") + " -o " + file("out.obj") + " --stats " +
                          file("s.json") + " --target-vertices 300");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_TRUE(fs::exists(file("out.obj")));
  std::ifstream in(file("s.json"));
  const nlohmann::json s = nlohmann::json::parse(in);
  for (const char* key : {"input", "dense", "eliminated_lines", "singularities", "output", "error",
                          "timings_ms", "peak_memory_mb"})
    EXPECT_TRUE(s.contains(key)) << key;
  for (const char* key : {"vertices", "faces", "components", "boundary_loops", "repairs"})
    EXPECT_TRUE(s["input"].contains(key)) << key;
  for (const char* key : {"vertices", "faces", "quads", "triangles", "other_polygons",
                          "boundary_edges", "nonmanifold_edges"})
    EXPECT_TRUE(s["output"].contains(key)) << key;
  for (const char* key : {"load", "clean", "curvature", "cross_field", "parameterization",
                          "tracing", "elimination", "extraction", "metrics", "total"})
    EXPECT_TRUE(s["timings_ms"].contains(key)) << key;
  EXPECT_EQ(s["input"]["vertices"], sphere.numVertices());
  EXPECT_EQ(s["input"]["components"], 1);
  EXPECT_GT(s["peak_memory_mb"].get<double>(), 0.0);
}

TEST_F(Cli, WritesGltfAndGlb) {
  aq::writeFileAtomic(file("sphere.obj"),
                      aq::writeObj(aq::toPolygonMesh(aq::shapes::icosphere(2))));
  for (const char* ext : {"glb", "gltf"}) {
    const std::string out = file(std::string("out.") + ext);
    ASSERT_EQ(run(file("sphere.obj") + " --quiet -o " + out).code, 0);
    const aq::TriangleMesh back = aq::readMeshFile(out);
    EXPECT_GT(back.numFaces(), 0);
  }
}

TEST_F(Cli, BadUsageExitsTwo) {
  EXPECT_EQ(run("").code, 2);
  EXPECT_EQ(run("a.obj --bogus").code, 2);
  EXPECT_EQ(run("a.obj --target-vertices").code, 2);
  EXPECT_EQ(run("a.obj --target-vertices abc").code, 2);
  EXPECT_EQ(run("a.obj --mode sideways").code, 2);
  EXPECT_EQ(run("a.obj -o out.stl").code, 2);
  const RunResult r = run("a.obj --spacing 7");
  EXPECT_EQ(r.code, 2);
  EXPECT_NE(r.err.find("--spacing"), std::string::npos) << r.err;
}

TEST_F(Cli, BadInputExitsOneWithOneLineAndNoOutput) {
  write("empty.obj", "");
  write("garbage.obj", std::string("\x7f"
                                   "ELF\x02\x01\x01",
                                   7) +
                           std::string(100, '\0'));
  write("range.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 5\n");
  write("nan.obj", "v 0 0 nan\nv 1 0 0\nv 0 1 0\nf 1 2 3\n");
  write("lines.obj", "v 0 0 0\nv 1 0 0\nl 1 2\n");
  write("truncated.glb", "glTF\x02\x00\x00\x00\xff\xff\x00\x00");
  write("missing_bin.gltf",
        R"({"asset":{"version":"2.0"},"buffers":[{"uri":"nowhere.bin","byteLength":36}],)"
        R"("bufferViews":[{"buffer":0,"byteLength":36}],)"
        R"("accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3"}],)"
        R"("meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}]})");
  write("notes.txt", "hello");
  for (const char* name :
       {"empty.obj", "garbage.obj", "range.obj", "nan.obj", "lines.obj", "truncated.glb",
        "missing_bin.gltf", "does_not_exist.obj", "notes.txt"}) {
    const std::string out = file(std::string(name) + ".out.obj");
    const RunResult r = run(file(name) + " --quiet -o " + out + " --stats " + out + ".json");
    EXPECT_EQ(r.code, 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(name), std::string::npos) << "message must name the file: " << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_FALSE(fs::exists(out)) << name << ": partial output written";
    EXPECT_FALSE(fs::exists(out + ".json")) << name << ": partial statistics written";
    EXPECT_FALSE(fs::exists(out + ".partial")) << name;
  }
}

// Issue 17: hostile glTF files end with exit 1 and one line naming the file.
TEST_F(Cli, HostileGltfFilesExitOneWithOneLine) {
  const std::string tetra =
      aq::test::textOf(aq::writeGltf(aq::toPolygonMesh(aq::shapes::icosphere(0)), false));
  auto withAsset = [&](const std::string& asset) {
    nlohmann::json doc = nlohmann::json::parse(tetra);
    doc["asset"] = nlohmann::json::parse(asset);
    return doc.dump();
  };
  write("version7.gltf", withAsset(R"({"version":"7.0"})"));
  write("minversion.gltf", withAsset(R"({"version":"2.0","minVersion":"2.5"})"));
  std::string nested = tetra;
  nested.insert(nested.size() - 1,
                ",\"extras\":" + std::string(100'000, '[') + std::string(100'000, ']'));
  write("nested.gltf", nested);
  nlohmann::json cycle = nlohmann::json::parse(tetra);
  cycle["nodes"][0]["children"] = {0};
  write("cycle.gltf", cycle.dump());
  const struct {
    const char* name;
    const char* message;
  } cases[] = {{"version7.gltf", "glTF version 7.0 is not supported"},
               {"minversion.gltf", "requires glTF 2.5 (asset.minVersion)"},
               {"nested.gltf", "JSON nested more than 64 levels deep"},
               {"cycle.gltf", "node hierarchy contains a cycle"}};
  for (const auto& c : cases) {
    const std::string out = file(std::string(c.name) + ".out.glb");
    const RunResult r = run(file(c.name) + " --quiet -o " + out);
    EXPECT_EQ(r.code, 1) << c.name << ": " << r.err;
    EXPECT_NE(r.err.find(file(c.name) + ": " + c.message), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << "one line: " << r.err;
    EXPECT_FALSE(fs::exists(out)) << c.name << ": partial output written";
  }
}

// A sphere under a chain of 100 000 nodes (once a segmentation fault) is remeshed.
TEST_F(Cli, DeepNodeChainIsRemeshed) {
  nlohmann::json doc = nlohmann::json::parse(
      aq::test::textOf(aq::writeGltf(aq::toPolygonMesh(aq::shapes::icosphere(2)), false)));
  nlohmann::json nodes = nlohmann::json::array();
  for (int i = 0; i < 100'000; ++i) nodes.push_back({{"children", {i + 1}}});
  nodes.push_back({{"mesh", 0}});
  doc["nodes"] = nodes;
  write("chain.gltf", doc.dump());
  const RunResult r = run(file("chain.gltf") + " --quiet --mode uniform --target-vertices 150 -o " +
                          file("out.obj") + " --stats " + file("s.json"));
  ASSERT_EQ(r.code, 0) << r.err;
  std::ifstream in(file("s.json"));
  const nlohmann::json s = nlohmann::json::parse(in);
  EXPECT_EQ(s["input"]["faces"], 320);
  EXPECT_GT(s["output"]["vertices"].get<int>(), 100);
}

TEST_F(Cli, UnwritableOutputIsAnError) {
  aq::writeFileAtomic(file("sphere.obj"),
                      aq::writeObj(aq::toPolygonMesh(aq::shapes::icosphere(1))));
  const RunResult r = run(file("sphere.obj") + " -o " + file("no/such/dir/out.obj"));
  EXPECT_EQ(r.code, 1);
  EXPECT_NE(r.err.find("out.obj: cannot write file"), std::string::npos) << r.err;
  // Refused before any work: no stage ran (the progress is on stderr).
  EXPECT_EQ(r.err.find("load"), std::string::npos) << r.err;
  // Every output is checked, and nothing is left behind.
  const RunResult stats = run(file("sphere.obj") + " --quiet -o " + file("out.obj") + " --stats " +
                              file("no/such/dir/stats.json"));
  EXPECT_EQ(stats.code, 1);
  EXPECT_NE(stats.err.find("stats.json: cannot write file"), std::string::npos) << stats.err;
  EXPECT_FALSE(std::ifstream(file("out.obj")).good());
  EXPECT_FALSE(std::ifstream(file("out.obj.partial")).good());
}

TEST_F(Cli, ProgressGoesToStderrAndQuietSilencesIt) {
  aq::writeFileAtomic(file("sphere.obj"),
                      aq::writeObj(aq::toPolygonMesh(aq::shapes::icosphere(2))));
  const RunResult loud = run(file("sphere.obj") + " -o " + file("o.obj"));
  EXPECT_NE(loud.err.find("load"), std::string::npos) << loud.err;
  EXPECT_NE(loud.err.find("clean"), std::string::npos) << loud.err;
  const RunResult quiet = run(file("sphere.obj") + " --quiet -o " + file("o.obj"));
  EXPECT_EQ(quiet.err, "");
}

TEST_F(Cli, StlAndPlyInQuadsOnlyOut) {
  // A sphere as ASCII STL and as binary little-endian PLY.
  const aq::TriangleMesh sphere = aq::shapes::icosphere(3);
  std::string stl = "solid ball\n";
  char buf[160];
  for (const auto& t : sphere.triangles) {
    stl += "facet normal 0 0 0\nouter loop\n";
    for (int c : t) {
      const aq::Vec3& p = sphere.positions[c];
      std::snprintf(buf, sizeof buf, "vertex %.9g %.9g %.9g\n", p.x(), p.y(), p.z());
      stl += buf;
    }
    stl += "endloop\nendfacet\n";
  }
  stl += "endsolid ball\n";
  write("ball.stl", stl);
  std::string ply = "ply\nformat binary_little_endian 1.0\nelement vertex " +
                    std::to_string(sphere.numVertices()) +
                    "\nproperty float x\nproperty float y\nproperty float z\nelement face " +
                    std::to_string(sphere.numFaces()) +
                    "\nproperty list uchar int vertex_indices\nend_header\n";
  for (const aq::Vec3& p : sphere.positions)
    for (int k = 0; k < 3; ++k) {
      const float f = static_cast<float>(p[k]);
      ply.append(reinterpret_cast<const char*>(&f), 4);
    }
  for (const auto& t : sphere.triangles) {
    ply += '\3';
    ply.append(reinterpret_cast<const char*>(t.data()), 12);
  }
  { std::ofstream(file("ball.ply"), std::ios::binary) << ply; }
  for (const char* name : {"ball.stl", "ball.ply"}) {
    const RunResult r = run(file(name) + " --quiet --quads-only --target-vertices 1000 -o " +
                            file(std::string(name) + ".obj") + " --stats " + file("s.json"));
    ASSERT_EQ(r.code, 0) << name << ": " << r.err;
    std::ifstream in(file("s.json"));
    const nlohmann::json s = nlohmann::json::parse(in);
    EXPECT_EQ(s["input"]["vertices"], sphere.numVertices()) << name << ": welded";
    EXPECT_EQ(s["output"]["quads"], s["output"]["faces"]) << name;
    EXPECT_EQ(s["output"]["quads_only"], true) << name;
    EXPECT_NEAR(s["output"]["vertices"].get<int>(), 1000, 50) << name;
  }
}

TEST_F(Cli, BadStlAndPlyExitOneWithOneLine) {
  std::string binary(80, '\0');
  const uint32_t count = 1000;  // a count past the file
  binary.append(reinterpret_cast<const char*>(&count), 4);
  binary.append(50, '\0');
  { std::ofstream(file("lying.stl"), std::ios::binary) << binary; }
  write("cut.stl", "solid x\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0");
  write("lying.ply",
        "ply\nformat ascii 1.0\nelement vertex 99\nproperty float x\nproperty float y\n"
        "property float z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");
  write("cut.ply",
        "ply\nformat binary_little_endian 1.0\nelement vertex 3\nproperty float x\nproperty "
        "float y\nproperty float z\nelement face 1\nproperty list uchar int vertex_indices\n"
        "end_header\n0123456789ab");
  for (const char* name : {"lying.stl", "cut.stl", "lying.ply", "cut.ply"}) {
    const std::string out = file(std::string(name) + ".out.obj");
    const RunResult r = run(file(name) + " --quiet -o " + out);
    EXPECT_EQ(r.code, 1) << name << ": " << r.err;
    EXPECT_NE(r.err.find(file(name) + ": "), std::string::npos) << r.err;
    EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
    EXPECT_FALSE(fs::exists(out)) << name;
  }
}
