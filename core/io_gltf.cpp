// glTF 2.0 / GLB reader (tinygltf parses the container; accessors are decoded
// and bounds-checked here) and writer (written directly, no images).
#include <tiny_gltf.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstring>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>

#include "errors.h"
#include "io.h"

namespace aq {
namespace {

using Matrix4 = Eigen::Matrix4d;

// Filesystem callbacks that route every file access through the resolver, so
// the browser (no filesystem) and the CLI (disk) share one code path.
struct ResolverContext {
  const ResourceResolver* resolver;
};

bool resolverFileExists(const std::string& path, void* user) {
  auto* ctx = static_cast<ResolverContext*>(user);
  std::vector<uint8_t> ignored;
  return ctx->resolver && *ctx->resolver && (*ctx->resolver)(path, &ignored);
}
std::string resolverExpand(const std::string& path, void*) { return path; }
bool resolverRead(std::vector<unsigned char>* out, std::string* err, const std::string& path,
                  void* user) {
  auto* ctx = static_cast<ResolverContext*>(user);
  if (ctx->resolver && *ctx->resolver && (*ctx->resolver)(path, out)) return true;
  if (err) *err += "missing file '" + path + "'";
  return false;
}
bool resolverWrite(std::string*, const std::string&, const std::vector<unsigned char>&, void*) {
  return false;
}
// Images are irrelevant for geometry: accept them without decoding.
bool ignoreImage(tinygltf::Image*, const int, std::string*, std::string*, int, int,
                 const unsigned char*, int, void*) {
  return true;
}

size_t componentSize(int type) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return 1;
    case TINYGLTF_COMPONENT_TYPE_SHORT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT:
      return 2;
    case TINYGLTF_COMPONENT_TYPE_INT:
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
    case TINYGLTF_COMPONENT_TYPE_FLOAT:
      return 4;
    case TINYGLTF_COMPONENT_TYPE_DOUBLE:
      return 8;
    default:
      return 0;
  }
}

double readComponent(const unsigned char* p, int type, bool normalized) {
  switch (type) {
    case TINYGLTF_COMPONENT_TYPE_BYTE: {
      int8_t v;
      std::memcpy(&v, p, 1);
      return normalized ? std::max(v / 127.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE:
      return normalized ? p[0] / 255.0 : p[0];
    case TINYGLTF_COMPONENT_TYPE_SHORT: {
      int16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? std::max(v / 32767.0, -1.0) : v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
      uint16_t v;
      std::memcpy(&v, p, 2);
      return normalized ? v / 65535.0 : v;
    }
    case TINYGLTF_COMPONENT_TYPE_INT: {
      int32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
      uint32_t v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_FLOAT: {
      float v;
      std::memcpy(&v, p, 4);
      return v;
    }
    case TINYGLTF_COMPONENT_TYPE_DOUBLE: {
      double v;
      std::memcpy(&v, p, 8);
      return v;
    }
  }
  return 0.0;
}

class AccessorReader {
 public:
  // `max_zero_elements` bounds accessors without a buffer view (zeros plus a
  // sparse override): their count is not backed by any bytes of the file.
  AccessorReader(const tinygltf::Model& model, const std::string& name, size_t max_zero_elements)
      : model_(model), name_(name), max_zero_elements_(max_zero_elements) {}

  // Decodes accessor `index` into count x components doubles (row-major).
  std::vector<double> read(int index, int expected_components, const char* what) const {
    if (index < 0 || index >= static_cast<int>(model_.accessors.size()))
      fail(std::string(what) + " accessor " + std::to_string(index) + " does not exist");
    const tinygltf::Accessor& acc = model_.accessors[index];
    const int components = tinygltf::GetNumComponentsInType(acc.type);
    if (components != expected_components)
      fail(std::string(what) + " accessor " + std::to_string(index) + " has " +
           std::to_string(components) + " components, expected " +
           std::to_string(expected_components));
    const size_t csize = componentSize(acc.componentType);
    if (csize == 0) fail(std::string(what) + " accessor has an invalid component type");
    const size_t count = acc.count;
    if (count > (size_t(1) << 31)) fail(std::string(what) + " accessor count is absurd");
    std::vector<double> values;
    if (acc.bufferView >= 0) {
      values = readView(acc.bufferView, acc.byteOffset, count, components, acc.componentType,
                        acc.normalized, what);
    } else {
      // No buffer view: all zeros (only meaningful with a sparse override).
      if (!acc.sparse.isSparse) fail(std::string(what) + " accessor has no buffer view");
      if (count > max_zero_elements_)
        throw ResourceLimitError(name_ + ": " + what + " sparse accessor claims " + std::to_string(count) +
                                 " elements, more than the limits allow");
      values.assign(count * components, 0.0);
    }
    if (acc.sparse.isSparse) {
      const auto& sp = acc.sparse;
      if (sp.count < 0 || static_cast<size_t>(sp.count) > count)
        fail(std::string(what) + " sparse accessor count out of range");
      const std::vector<double> indices =
          readView(sp.indices.bufferView, sp.indices.byteOffset, sp.count, 1,
                   sp.indices.componentType, false, "sparse indices");
      const std::vector<double> sparse_values =
          readView(sp.values.bufferView, sp.values.byteOffset, sp.count, components,
                   acc.componentType, acc.normalized, "sparse values");
      for (int i = 0; i < sp.count; ++i) {
        const double target = indices[i];
        if (target < 0 || target >= static_cast<double>(count))
          fail(std::string(what) + " sparse index out of range");
        for (int c = 0; c < components; ++c)
          values[static_cast<size_t>(target) * components + c] = sparse_values[i * components + c];
      }
    }
    return values;
  }

  [[noreturn]] void fail(const std::string& message) const {
    throw InvalidInputError(name_ + ": " + message);
  }

 private:
  std::vector<double> readView(int view_index, size_t byte_offset, size_t count, int components,
                               int component_type, bool normalized, const char* what) const {
    if (view_index < 0 || view_index >= static_cast<int>(model_.bufferViews.size()))
      fail(std::string(what) + ": buffer view " + std::to_string(view_index) + " does not exist");
    const tinygltf::BufferView& view = model_.bufferViews[view_index];
    if (view.buffer < 0 || view.buffer >= static_cast<int>(model_.buffers.size()))
      fail(std::string(what) + ": buffer " + std::to_string(view.buffer) + " does not exist");
    const std::vector<unsigned char>& data = model_.buffers[view.buffer].data;
    const size_t csize = componentSize(component_type);
    if (csize == 0) fail(std::string(what) + ": invalid component type");
    const size_t element = csize * components;
    const size_t stride = view.byteStride ? view.byteStride : element;
    if (stride < element) fail(std::string(what) + ": byte stride smaller than an element");
    if (view.byteOffset > data.size() || view.byteLength > data.size() - view.byteOffset)
      fail(std::string(what) + ": buffer view lies outside its buffer (missing or truncated data)");
    if (count > 0) {
      const size_t needed = byte_offset + stride * (count - 1) + element;
      if (byte_offset > view.byteLength || needed > view.byteLength || (count - 1) > view.byteLength)
        fail(std::string(what) + ": accessor reads past the end of its buffer view (" +
             std::to_string(count) + " elements claimed)");
    }
    std::vector<double> values(count * components);
    const unsigned char* base = data.data() + view.byteOffset + byte_offset;
    for (size_t i = 0; i < count; ++i)
      for (int c = 0; c < components; ++c)
        values[i * components + c] =
            readComponent(base + i * stride + c * csize, component_type, normalized);
    return values;
  }

  const tinygltf::Model& model_;
  const std::string& name_;
  size_t max_zero_elements_;
};

Matrix4 nodeMatrix(const tinygltf::Node& node) {
  Matrix4 m = Matrix4::Identity();
  if (node.matrix.size() == 16) {
    for (int c = 0; c < 4; ++c)
      for (int r = 0; r < 4; ++r) m(r, c) = node.matrix[c * 4 + r];  // column-major
    return m;
  }
  Eigen::Affine3d t = Eigen::Affine3d::Identity();
  if (node.translation.size() == 3)
    t.translate(Eigen::Vector3d(node.translation[0], node.translation[1], node.translation[2]));
  if (node.rotation.size() == 4) {
    Eigen::Quaterniond q(node.rotation[3], node.rotation[0], node.rotation[1], node.rotation[2]);
    if (q.norm() > 0) t.rotate(q.normalized());
  }
  if (node.scale.size() == 3) t.scale(Eigen::Vector3d(node.scale[0], node.scale[1], node.scale[2]));
  return t.matrix();
}

}  // namespace

TriangleMesh readGltf(const std::vector<uint8_t>& bytes, bool binary, const std::string& name,
                      const ResourceResolver& resolver, LoadInfo* info, const LoadLimits& limits) {
  if (bytes.empty()) throw InvalidInputError(name + ": empty file");
  if (bytes.size() > limits.max_bytes)
    throw ResourceLimitError(name + ": file is larger than the limit of " +
                             std::to_string(limits.max_bytes >> 20) + " MiB");
  if (binary) {
    if (bytes.size() < 20 || std::memcmp(bytes.data(), "glTF", 4) != 0)
      throw InvalidInputError(name + ": not a GLB file (bad header)");
    uint32_t declared = 0;
    std::memcpy(&declared, bytes.data() + 8, 4);
    if (declared > bytes.size())
      throw InvalidInputError(name + ": truncated GLB (header says " + std::to_string(declared) +
                              " bytes, file has " + std::to_string(bytes.size()) + ")");
  }
  tinygltf::TinyGLTF loader;
  ResolverContext ctx{&resolver};
  loader.SetFsCallbacks({&resolverFileExists, &resolverExpand, &resolverRead, &resolverWrite, &ctx});
  loader.SetImageLoader(&ignoreImage, nullptr);
  tinygltf::Model model;
  std::string err, warn;
  bool ok;
  if (binary) {
    ok = loader.LoadBinaryFromMemory(&model, &err, &warn, bytes.data(),
                                     static_cast<unsigned int>(bytes.size()), "");
  } else {
    ok = loader.LoadASCIIFromString(&model, &err, &warn, reinterpret_cast<const char*>(bytes.data()),
                                    static_cast<unsigned int>(bytes.size()), "");
  }
  if (!ok) {
    // Compressed primitives often have accessors without buffer views, which
    // tinygltf rejects first: name the real reason.
    const std::string text(bytes.begin(), bytes.begin() + std::min<size_t>(bytes.size(), 1 << 20));
    if (text.find("KHR_draco_mesh_compression") != std::string::npos)
      throw InvalidInputError(name + ": uses Draco mesh compression (KHR_draco_mesh_compression), "
                              "which this reader cannot decode");
    std::string message = err.empty() ? "cannot parse glTF" : err;
    while (!message.empty() && (message.back() == '\n' || message.back() == ' ')) message.pop_back();
    for (char& c : message)
      if (c == '\n') c = ';';
    throw InvalidInputError(name + ": " + message);
  }
  for (const std::string& ext : model.extensionsRequired) {
    if (ext == "KHR_draco_mesh_compression")
      throw InvalidInputError(name + ": uses Draco mesh compression (KHR_draco_mesh_compression), "
                              "which this reader cannot decode");
    if (ext == "EXT_meshopt_compression")
      throw InvalidInputError(name + ": uses meshopt compression (EXT_meshopt_compression), "
                              "which this reader cannot decode");
  }

  // At most 3 vertices per allowed triangle, and 3 doubles each within the memory limit.
  AccessorReader reader(model, name,
                        static_cast<size_t>(std::min(3.0 * static_cast<double>(limits.max_triangles),
                                                     static_cast<double>(limits.max_memory_mb) * (1 << 20) / 24)));
  TriangleMesh mesh;
  LoadInfo local;
  auto appendMesh = [&](int mesh_index, const Matrix4& transform) {
    if (mesh_index < 0 || mesh_index >= static_cast<int>(model.meshes.size()))
      reader.fail("node refers to mesh " + std::to_string(mesh_index) + ", which does not exist");
    for (const tinygltf::Primitive& prim : model.meshes[mesh_index].primitives) {
      const int mode = prim.mode < 0 ? TINYGLTF_MODE_TRIANGLES : prim.mode;
      if (mode != TINYGLTF_MODE_TRIANGLES && mode != TINYGLTF_MODE_TRIANGLE_STRIP &&
          mode != TINYGLTF_MODE_TRIANGLE_FAN) {
        ++local.skipped_primitives;
        continue;
      }
      auto it = prim.attributes.find("POSITION");
      if (it == prim.attributes.end()) reader.fail("triangle primitive without POSITION");
      const std::vector<double> pos = reader.read(it->second, 3, "POSITION");
      const size_t nv = pos.size() / 3;
      std::vector<uint32_t> idx;
      if (prim.indices >= 0) {
        if (prim.indices < static_cast<int>(model.accessors.size())) {
          const int type = model.accessors[prim.indices].componentType;
          if (type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE && type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
              type != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            reader.fail("index accessor must hold unsigned bytes, shorts or ints");
        }
        const std::vector<double> raw = reader.read(prim.indices, 1, "index");
        idx.reserve(raw.size());
        for (double v : raw) {
          if (!(v >= 0 && v < static_cast<double>(nv)))
            reader.fail("index " + std::to_string(static_cast<unsigned long long>(v)) + " out of range (" +
                        std::to_string(nv) + " vertices)");
          idx.push_back(static_cast<uint32_t>(v));
        }
      } else {
        idx.resize(nv);
        for (size_t i = 0; i < nv; ++i) idx[i] = static_cast<uint32_t>(i);
      }
      const int base = mesh.numVertices();
      const Eigen::Matrix3d linear = transform.topLeftCorner<3, 3>();
      const Eigen::Vector3d offset = transform.topRightCorner<3, 1>();
      for (size_t i = 0; i < nv; ++i) {
        const Eigen::Vector3d p = linear * Eigen::Vector3d(pos[3 * i], pos[3 * i + 1], pos[3 * i + 2]) + offset;
        if (!p.allFinite()) reader.fail("vertex coordinate is not finite");
        mesh.positions.push_back(p);
      }
      const bool mirrored = linear.determinant() < 0;  // keep outward orientation
      auto addTriangle = [&](uint32_t a, uint32_t b, uint32_t c) {
        if (mirrored) std::swap(b, c);
        mesh.triangles.push_back({base + int(a), base + int(b), base + int(c)});
      };
      if (mode == TINYGLTF_MODE_TRIANGLES) {
        for (size_t i = 0; i + 2 < idx.size(); i += 3) addTriangle(idx[i], idx[i + 1], idx[i + 2]);
      } else if (mode == TINYGLTF_MODE_TRIANGLE_STRIP) {
        for (size_t i = 0; i + 2 < idx.size(); ++i) {
          if (i % 2 == 0) addTriangle(idx[i], idx[i + 1], idx[i + 2]);
          else addTriangle(idx[i + 1], idx[i], idx[i + 2]);
        }
      } else {
        for (size_t i = 1; i + 1 < idx.size(); ++i) addTriangle(idx[0], idx[i], idx[i + 1]);
      }
      if (mesh.triangles.size() > limits.max_triangles)
        throw ResourceLimitError(name + ": more than " + std::to_string(limits.max_triangles) +
                                 " triangles (the limit)");
      ++local.primitives;
    }
  };

  // Walk the scene graph (default scene, else every scene), applying transforms.
  std::vector<int> roots;
  if (!model.scenes.empty()) {
    const int scene = model.defaultScene >= 0 && model.defaultScene < int(model.scenes.size())
                          ? model.defaultScene
                          : 0;
    roots = model.scenes[scene].nodes;
  }
  if (roots.empty() && model.scenes.empty()) {
    if (model.nodes.empty()) {
      for (int m = 0; m < static_cast<int>(model.meshes.size()); ++m) appendMesh(m, Matrix4::Identity());
    } else {
      // No scene: use every node that is nobody's child.
      std::vector<char> is_child(model.nodes.size(), 0);
      for (const auto& n : model.nodes)
        for (int c : n.children)
          if (c >= 0 && c < static_cast<int>(model.nodes.size())) is_child[c] = 1;
      for (int i = 0; i < static_cast<int>(model.nodes.size()); ++i)
        if (!is_child[i]) roots.push_back(i);
    }
  }
  std::vector<char> on_path(model.nodes.size(), 0);
  std::function<void(int, const Matrix4&)> visit = [&](int node_index, const Matrix4& parent) {
    if (node_index < 0 || node_index >= static_cast<int>(model.nodes.size()))
      reader.fail("scene refers to node " + std::to_string(node_index) + ", which does not exist");
    if (on_path[node_index]) reader.fail("node hierarchy contains a cycle");
    on_path[node_index] = 1;
    const tinygltf::Node& node = model.nodes[node_index];
    const Matrix4 world = parent * nodeMatrix(node);
    if (node.mesh >= 0) appendMesh(node.mesh, world);
    for (int child : node.children) visit(child, world);
    on_path[node_index] = 0;
  };
  for (int r : roots) visit(r, Matrix4::Identity());

  if (mesh.triangles.empty()) {
    throw InvalidInputError(name + (local.skipped_primitives
                                        ? ": no triangles (only points or lines primitives)"
                                        : ": no triangles"));
  }
  if (info) *info = local;
  return mesh;
}

std::vector<uint8_t> writeGltf(const PolygonMesh& mesh, bool binary) {
  const TriangleMesh tris = triangulate(mesh);
  // Unique polygon edges for the LINES primitive.
  std::vector<uint32_t> line_indices;
  {
    std::vector<std::pair<uint64_t, int>> keys;
    for (int f = 0; f < mesh.numFaces(); ++f) {
      const int n = mesh.faceSize(f);
      for (int i = 0; i < n; ++i) {
        const uint64_t a = static_cast<uint32_t>(mesh.face(f)[i]);
        const uint64_t b = static_cast<uint32_t>(mesh.face(f)[(i + 1) % n]);
        keys.push_back({std::min(a, b) << 32 | std::max(a, b), 0});
      }
    }
    std::sort(keys.begin(), keys.end());
    keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
    for (const auto& k : keys) {
      line_indices.push_back(static_cast<uint32_t>(k.first >> 32));
      line_indices.push_back(static_cast<uint32_t>(k.first & 0xffffffffu));
    }
  }
  std::vector<uint8_t> bin;
  auto append = [&bin](const void* data, size_t size) {
    const auto* p = static_cast<const uint8_t*>(data);
    bin.insert(bin.end(), p, p + size);
    while (bin.size() % 4) bin.push_back(0);
  };
  std::vector<float> positions;
  Eigen::Vector3f lo = Eigen::Vector3f::Constant(0), hi = Eigen::Vector3f::Constant(0);
  for (size_t i = 0; i < mesh.positions.size(); ++i) {
    const Eigen::Vector3f p = mesh.positions[i].cast<float>();
    if (i == 0) lo = hi = p;
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
    positions.insert(positions.end(), {p.x(), p.y(), p.z()});
  }
  std::vector<uint32_t> tri_indices;
  for (const auto& t : tris.triangles) tri_indices.insert(tri_indices.end(), {uint32_t(t[0]), uint32_t(t[1]), uint32_t(t[2])});
  const size_t pos_offset = 0;
  append(positions.data(), positions.size() * 4);
  const size_t tri_offset = bin.size();
  append(tri_indices.data(), tri_indices.size() * 4);
  const size_t line_offset = bin.size();
  append(line_indices.data(), line_indices.size() * 4);

  using nlohmann::json;
  json doc;
  doc["asset"] = {{"version", "2.0"}, {"generator", "AnisoQuad"}};
  doc["scene"] = 0;
  doc["scenes"] = json::array({{{"nodes", {0}}}});
  doc["nodes"] = json::array({{{"mesh", 0}, {"name", "anisoquad"}}});
  json primitives = json::array();
  if (!tri_indices.empty()) primitives.push_back({{"attributes", {{"POSITION", 0}}}, {"indices", 1}, {"mode", 4}});
  if (!line_indices.empty()) primitives.push_back({{"attributes", {{"POSITION", 0}}}, {"indices", 2}, {"mode", 1}});
  doc["meshes"] = json::array({{{"primitives", primitives}, {"name", "quad-dominant"}}});
  doc["bufferViews"] = json::array({
      {{"buffer", 0}, {"byteOffset", pos_offset}, {"byteLength", positions.size() * 4}, {"target", 34962}},
      {{"buffer", 0}, {"byteOffset", tri_offset}, {"byteLength", tri_indices.size() * 4}, {"target", 34963}},
      {{"buffer", 0}, {"byteOffset", line_offset}, {"byteLength", line_indices.size() * 4}, {"target", 34963}},
  });
  doc["accessors"] = json::array({
      {{"bufferView", 0}, {"componentType", 5126}, {"count", mesh.positions.size()}, {"type", "VEC3"},
       {"min", {lo.x(), lo.y(), lo.z()}}, {"max", {hi.x(), hi.y(), hi.z()}}},
      {{"bufferView", 1}, {"componentType", 5125}, {"count", tri_indices.size()}, {"type", "SCALAR"}},
      {{"bufferView", 2}, {"componentType", 5125}, {"count", line_indices.size()}, {"type", "SCALAR"}},
  });
  json buffer = {{"byteLength", bin.size()}};
  if (!binary) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string b64;
    b64.reserve((bin.size() + 2) / 3 * 4);
    for (size_t i = 0; i < bin.size(); i += 3) {
      const uint32_t n = (uint32_t(bin[i]) << 16) | (i + 1 < bin.size() ? uint32_t(bin[i + 1]) << 8 : 0) |
                         (i + 2 < bin.size() ? uint32_t(bin[i + 2]) : 0);
      b64 += table[(n >> 18) & 63];
      b64 += table[(n >> 12) & 63];
      b64 += i + 1 < bin.size() ? table[(n >> 6) & 63] : '=';
      b64 += i + 2 < bin.size() ? table[n & 63] : '=';
    }
    buffer["uri"] = "data:application/octet-stream;base64," + b64;
  }
  doc["buffers"] = json::array({buffer});
  std::string text = doc.dump();
  if (!binary) return std::vector<uint8_t>(text.begin(), text.end());
  while (text.size() % 4) text += ' ';
  std::vector<uint8_t> out;
  auto put32 = [&out](uint32_t v) {
    for (int i = 0; i < 4; ++i) out.push_back(static_cast<uint8_t>(v >> (8 * i)));
  };
  const uint32_t total = 12 + 8 + static_cast<uint32_t>(text.size()) + 8 + static_cast<uint32_t>(bin.size());
  out.insert(out.end(), {'g', 'l', 'T', 'F'});
  put32(2);
  put32(total);
  put32(static_cast<uint32_t>(text.size()));
  put32(0x4E4F534A);  // JSON
  out.insert(out.end(), text.begin(), text.end());
  put32(static_cast<uint32_t>(bin.size()));
  put32(0x004E4942);  // BIN
  out.insert(out.end(), bin.begin(), bin.end());
  return out;
}

}  // namespace aq
