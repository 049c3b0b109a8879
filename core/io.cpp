#include "io.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "edge_sort.h"
#include "errors.h"

namespace aq {
namespace {

std::string lowerExtension(const std::string& name) {
  const size_t dot = name.find_last_of('.');
  const size_t slash = name.find_last_of("/\\");
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  std::string ext = name.substr(dot + 1);
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext;
}

std::string directoryOf(const std::string& path) {
  const size_t slash = path.find_last_of("/\\");
  return slash == std::string::npos ? std::string() : path.substr(0, slash + 1);
}

}  // namespace

size_t LoadLimits::maxVertices() const {
  // A vertex is a Vec3 (24 bytes) plus its decoded doubles while reading.
  const double by_memory = static_cast<double>(max_memory_mb) * (1 << 20) / 48;
  return static_cast<size_t>(std::min(3.0 * static_cast<double>(max_triangles), by_memory));
}

MeshFormat formatFromName(const std::string& name) {
  const std::string ext = lowerExtension(name);
  if (ext == "obj") return MeshFormat::Obj;
  if (ext == "gltf") return MeshFormat::Gltf;
  if (ext == "glb") return MeshFormat::Glb;
  if (ext == "stl") return MeshFormat::Stl;
  if (ext == "ply") return MeshFormat::Ply;
  return MeshFormat::Unknown;
}

MeshFormat detectFormat(const std::vector<uint8_t>& bytes) {
  if (bytes.size() >= 4 && std::memcmp(bytes.data(), "glTF", 4) == 0) return MeshFormat::Glb;
  if (looksLikePly(bytes)) return MeshFormat::Ply;
  if (looksLikeStl(bytes)) return MeshFormat::Stl;
  for (uint8_t c : bytes) {
    if (c == ' ' || c == '\t' || c == '\r' || c == '\n') continue;
    if (c == 0xEF || c == 0xBB || c == 0xBF) continue;  // UTF-8 byte-order mark
    return c == '{' ? MeshFormat::Gltf : MeshFormat::Unknown;
  }
  return MeshFormat::Unknown;
}

MeshFormat sniffFormat(const std::vector<uint8_t>& bytes) {
  const MeshFormat format = detectFormat(bytes);
  return format == MeshFormat::Unknown ? MeshFormat::Obj : format;
}

TriangleMesh readMesh(const std::vector<uint8_t>& bytes, MeshFormat format, const std::string& name,
                      const ResourceResolver& resolver, LoadInfo* info, const LoadLimits& limits) {
  if (format == MeshFormat::Unknown) format = sniffFormat(bytes);
  switch (format) {
    case MeshFormat::Obj:
      return readObj(bytes, name, info, limits);
    case MeshFormat::Gltf:
      return readGltf(bytes, false, name, resolver, info, limits);
    case MeshFormat::Glb:
      return readGltf(bytes, true, name, resolver, info, limits);
    case MeshFormat::Stl:
      return readStl(bytes, name, info, limits);
    case MeshFormat::Ply:
      return readPly(bytes, name, info, limits);
    default:
      break;
  }
  throw InvalidInputError(name + ": unknown format");
}

std::vector<uint8_t> readFileBytes(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw IOError(path + ": cannot open file: " + std::strerror(errno));
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  if (size < 0) throw IOError(path + ": cannot read file (is it a directory?)");
  in.seekg(0, std::ios::beg);
  std::vector<uint8_t> bytes(static_cast<size_t>(size));
  if (size > 0 && !in.read(reinterpret_cast<char*>(bytes.data()), size))
    throw IOError(path + ": cannot read file");
  return bytes;
}

TriangleMesh readMeshFile(const std::string& path, LoadInfo* info, const LoadLimits& limits) {
  MeshFormat format = formatFromName(path);
  {
    std::ifstream probe(path, std::ios::binary | std::ios::ate);
    if (probe && probe.tellg() > 0 && static_cast<size_t>(probe.tellg()) > limits.max_bytes)
      throw ResourceLimitError(path + ": file is larger than the limit of " +
                               std::to_string(limits.max_bytes >> 20) + " MiB");
  }
  const std::vector<uint8_t> bytes = readFileBytes(path);
  if (format == MeshFormat::Unknown) format = detectFormat(bytes);
  if (format == MeshFormat::Unknown)
    throw InvalidInputError(path +
                            ": unsupported file type (expected .obj, .gltf, .glb, .stl or .ply)");
  const std::string dir = directoryOf(path);
  ResourceResolver resolver = [dir, &path, &limits](const std::string& uri,
                                                    std::vector<uint8_t>* out) {
    // Only regular files: a buffer uri naming a device or a pipe (/dev/zero,
    // a FIFO) would be read forever. The size is checked before reading.
    const std::string file = dir + uri;
    std::error_code error;
    if (!std::filesystem::exists(file, error)) return false;
    if (!std::filesystem::is_regular_file(file, error))
      throw InvalidInputError(path + ": buffer '" + uri + "' is not a regular file");
    const uintmax_t size = std::filesystem::file_size(file, error);
    if (error) return false;
    if (size > limits.max_bytes)
      throw ResourceLimitError(path + ": buffer '" + uri + "' is larger than the limit of " +
                               std::to_string(limits.max_bytes >> 20) + " MiB");
    *out = readFileBytes(file);
    return true;
  };
  return readMesh(bytes, format, path, resolver, info, limits);
}

std::vector<uint8_t> writeMesh(const PolygonMesh& mesh, MeshFormat format) {
  switch (format) {
    case MeshFormat::Obj:
      return writeObj(mesh);
    case MeshFormat::Gltf:
      return writeGltf(mesh, false);
    case MeshFormat::Glb:
      return writeGltf(mesh, true);
    default:
      throw InvalidInputError(
          "unsupported output format (expected .obj, .gltf or .glb; STL and PLY are inputs only)");
  }
}

namespace {

// The temporary file writeFileAtomic writes before it renames it to `path`.
std::string partialPath(const std::string& path) { return path + ".partial"; }

std::ofstream openPartial(const std::string& path) {
  std::ofstream out(partialPath(path), std::ios::binary | std::ios::trunc);
  if (!out) throw IOError(path + ": cannot write file: " + std::strerror(errno));
  return out;
}

}  // namespace

void checkWritable(const std::string& path) {
  openPartial(path).close();
  std::remove(partialPath(path).c_str());
}

void writeFileAtomic(const std::string& path, const std::vector<uint8_t>& bytes) {
  const std::string temp = partialPath(path);
  {
    std::ofstream out = openPartial(path);
    out.write(reinterpret_cast<const char*>(bytes.data()),
              static_cast<std::streamsize>(bytes.size()));
    out.close();
    if (!out) {
      std::remove(temp.c_str());
      throw IOError(path + ": write failed");
    }
  }
  if (std::rename(temp.c_str(), path.c_str()) != 0) {
    std::remove(temp.c_str());
    throw IOError(path + ": cannot write file: " + std::strerror(errno));
  }
}

}  // namespace aq

namespace aq {

std::vector<std::array<Vec3, 2>> markedEdges(const TriangleMesh& soup,
                                             const std::vector<int>& position_key,
                                             const std::vector<Vec3>& normals,
                                             const std::vector<std::array<int, 3>>& corner_normal,
                                             const std::vector<int>& groups) {
  const int nt = soup.numFaces();
  const bool have_groups = static_cast<int>(groups.size()) == nt;
  bool have_normals = static_cast<int>(corner_normal.size()) == nt && !normals.empty();
  const double kSame = std::cos(M_PI / 180.0);  // normals within 1° are one normal
  auto normalAt = [&](int t, int k) -> const Vec3* {
    const int i = corner_normal[t][k];
    return i >= 0 && i < static_cast<int>(normals.size()) ? &normals[i] : nullptr;
  };
  if (have_normals) {  // flat shading: (nearly) every corner carries its face's own normal
    long with = 0, own = 0;
    for (int t = 0; t < nt; ++t) {
      const auto& c = soup.triangles[t];
      const Vec3 n = (soup.positions[c[1]] - soup.positions[c[0]])
                         .cross(soup.positions[c[2]] - soup.positions[c[0]]);
      for (int k = 0; k < 3; ++k)
        if (const Vec3* v = normalAt(t, k)) {
          ++with;
          own += n.norm() > 0 && v->norm() > 0 && n.normalized().dot(v->normalized()) > kSame;
        }
    }
    have_normals = with > 0 && own < 0.99 * with;
  }
  std::vector<std::array<Vec3, 2>> out;
  if (!have_groups && !have_normals) return out;
  // Triangle edges by their end positions' keys, sorted so that the two sides meet.
  struct Side {
    uint64_t key;  // detail::undirectedKey of the end positions' keys
    int t, k;      // the edge from corner k to k + 1 of triangle t
  };
  std::vector<Side> sides;
  sides.reserve(3 * static_cast<size_t>(nt));
  int keys = 0;
  for (int t = 0; t < nt; ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = position_key[soup.triangles[t][k]];
      const int b = position_key[soup.triangles[t][(k + 1) % 3]];
      keys = std::max({keys, a + 1, b + 1});
      if (a != b) sides.push_back({detail::undirectedKey(a, b), t, k});
    }
  detail::sortByEdgeKey(sides, keys, [](const Side& side) { return side.key; });
  auto differ = [&](const Vec3* a, const Vec3* b) {
    return a && b && a->norm() > 0 && b->norm() > 0 && a->normalized().dot(b->normalized()) < kSame;
  };
  std::vector<std::array<Vec3, 2>> by_normals;
  long two_sided = 0;
  for (size_t i = 0; i < sides.size();) {
    size_t j = i;
    while (j < sides.size() && sides[j].key == sides[i].key) ++j;
    if (j - i == 2) {
      ++two_sided;
      const Side& x = sides[i];
      const Side& y = sides[i + 1];
      const std::array<Vec3, 2> ends{soup.positions[soup.triangles[x.t][x.k]],
                                     soup.positions[soup.triangles[x.t][(x.k + 1) % 3]]};
      bool split = false;
      for (int end = 0; end < 2 && have_normals && !split; ++end) {
        const int kx = (x.k + end) % 3;
        const int key = position_key[soup.triangles[x.t][kx]];
        for (int ky = 0; ky < 3; ++ky)
          if (position_key[soup.triangles[y.t][ky]] == key)
            split = split || differ(normalAt(x.t, kx), normalAt(y.t, ky));
      }
      if (have_groups && groups[x.t] != groups[y.t])
        out.push_back(ends);
      else if (split)
        by_normals.push_back(ends);
    }
    i = j;
  }
  // Flat shading of a curved surface splits the normals at (nearly) every edge.
  if (static_cast<double>(by_normals.size()) <= 0.5 * two_sided)
    out.insert(out.end(), by_normals.begin(), by_normals.end());
  return out;
}

}  // namespace aq
