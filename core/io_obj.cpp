// Wavefront OBJ reader and writers.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <sstream>
#include <string>

#include "errors.h"
#include "io.h"
#include "io_text.h"

namespace aq {
namespace {

bool isSpace(char c) { return c == ' ' || c == '\t' || c == '\r' || c == '\f' || c == '\v'; }

class LineCursor {
 public:
  LineCursor(const char* begin, const char* end) : p_(begin), end_(end) {}
  void skipSpace() {
    while (p_ < end_ && isSpace(*p_)) ++p_;
  }
  bool atEnd() {
    skipSpace();
    return p_ >= end_;
  }
  // Next whitespace-delimited token.
  std::string token() {
    skipSpace();
    const char* s = p_;
    while (p_ < end_ && !isSpace(*p_)) ++p_;
    return std::string(s, p_);
  }
  bool number(double* value) {
    skipSpace();
    if (p_ >= end_) return false;
    const char* fast_stop = nullptr;
    if (detail::fastNumber(p_, end_, value, &fast_stop)) {
      p_ = fast_stop;
      return true;
    }
    char* stop = nullptr;
    // The buffer is NUL-terminated (see readObj), so strtod cannot run past it;
    // it also stops at the '\n' that ends the line.
    *value = std::strtod(p_, &stop);
    if (stop == p_ || stop > end_) return false;
    p_ = stop;
    return true;
  }

 private:
  const char* p_;
  const char* end_;
};

std::string where(const std::string& name, size_t line) {
  return name + ":" + std::to_string(line) + ": ";
}

// Parses the vertex part of a face corner ("7", "7/1", "7//3", "-2/4/5").
bool parseCornerIndex(const std::string& token, long* index) {
  const char* s = token.c_str();
  char* stop = nullptr;
  *index = std::strtol(s, &stop, 10);
  if (stop == s) return false;
  return *stop == '\0' || *stop == '/';
}

// The normal part of a face corner ("7//3", "7/1/-2"): false where it has none.
bool parseCornerNormal(const std::string& token, long* index) {
  const size_t first = token.find('/');
  if (first == std::string::npos) return false;
  const size_t second = token.find('/', first + 1);
  if (second == std::string::npos) return false;
  const char* s = token.c_str() + second + 1;
  char* stop = nullptr;
  *index = std::strtol(s, &stop, 10);
  return stop != s && *stop == '\0' && *index != 0;
}

// The file's text. A UTF-8 byte-order mark is skipped (it would hide the
// first line's keyword). UTF-16 with its mark, as some Windows exporters
// write it, is read as its ASCII subset: other characters occur only in
// names and comments, and become '?'.
std::string objText(const std::vector<uint8_t>& bytes, const std::string& name) {
  const bool utf16be = bytes.size() >= 2 && bytes[0] == 0xFE && bytes[1] == 0xFF;
  const bool utf16le = bytes.size() >= 2 && bytes[0] == 0xFF && bytes[1] == 0xFE;
  if (utf16be || utf16le) {
    if (bytes.size() % 2 != 0)
      throw InvalidInputError(name + ": UTF-16 text with an odd number of bytes");
    std::string text;
    text.reserve(bytes.size() / 2);
    for (size_t i = 2; i + 1 < bytes.size(); i += 2) {
      const unsigned unit = utf16be ? (unsigned(bytes[i]) << 8 | bytes[i + 1])
                                    : (unsigned(bytes[i + 1]) << 8 | bytes[i]);
      if (unit == 0) throw InvalidInputError(name + ": binary data, not an OBJ text file");
      text.push_back(unit < 0x80 ? static_cast<char>(unit) : '?');
    }
    return text;
  }
  const size_t start =
      bytes.size() >= 3 && bytes[0] == 0xEF && bytes[1] == 0xBB && bytes[2] == 0xBF ? 3 : 0;
  const size_t probe = std::min<size_t>(bytes.size(), start + (1 << 16));
  for (size_t i = start; i < probe; ++i)
    if (bytes[i] == 0) throw InvalidInputError(name + ": binary data, not an OBJ text file");
  return std::string(bytes.begin() + static_cast<std::ptrdiff_t>(start), bytes.end());
}

}  // namespace

TriangleMesh readObj(const std::vector<uint8_t>& bytes, const std::string& name, LoadInfo* info,
                     const LoadLimits& limits) {
  if (bytes.empty()) throw InvalidInputError(name + ": empty file");
  if (bytes.size() > limits.max_bytes)
    throw ResourceLimitError(name + ": file is larger than the limit of " +
                             std::to_string(limits.max_bytes >> 20) + " MiB");
  const std::string text = objText(bytes, name);  // NUL-terminated copy for strtod
  TriangleMesh mesh;
  LoadInfo local_info;
  std::vector<int> corners, corner_normals;
  // What marks sharp edges (markedEdges): normals per corner, smoothing groups per face.
  std::vector<Vec3> normals;
  std::vector<std::array<int, 3>> triangle_normals;
  std::vector<int> groups;
  int group = 0;
  bool any_group = false;
  // A 2 GiB file has up to 2^31 lines: more than an int counts.
  size_t line_number = 0;
  const size_t max_vertices = limits.maxVertices();
  const char* p = text.data();
  const char* end = p + text.size();
  while (p < end) {
    const char* line_end = static_cast<const char*>(std::memchr(p, '\n', end - p));
    if (!line_end) line_end = end;
    ++line_number;
    LineCursor cursor(p, line_end);
    p = line_end + 1;
    if (cursor.atEnd()) continue;
    const std::string keyword = cursor.token();
    if (keyword.empty() || keyword[0] == '#') continue;
    if (keyword == "v") {
      double xyz[3];
      for (double& c : xyz)
        if (!cursor.number(&c))
          throw InvalidInputError(where(name, line_number) +
                                  "malformed vertex (expected 3 numbers)");
      for (double c : xyz)
        if (!std::isfinite(c))
          throw InvalidInputError(where(name, line_number) + "vertex coordinate is not finite");
      if (mesh.positions.size() >= max_vertices)
        throw ResourceLimitError(name + ": more than " + std::to_string(max_vertices) +
                                 " vertices (the limit)");
      mesh.positions.emplace_back(xyz[0], xyz[1], xyz[2]);
    } else if (keyword == "vn") {
      // Only sharp edges read them: a malformed normal is no normal.
      double xyz[3] = {0, 0, 0};
      bool ok = true;
      for (double& c : xyz) ok = ok && cursor.number(&c) && std::isfinite(c);
      if (normals.size() < max_vertices)
        normals.emplace_back(ok ? Vec3(xyz[0], xyz[1], xyz[2]) : Vec3::Zero());
    } else if (keyword == "s") {
      const std::string value = cursor.token();
      char* stop = nullptr;
      const long g = std::strtol(value.c_str(), &stop, 10);
      group = stop != value.c_str() && *stop == '\0' && g > 0 && g < (1L << 30)
                  ? static_cast<int>(g)
                  : 0;
      any_group = any_group || group != 0;
    } else if (keyword == "f") {
      corners.clear();
      corner_normals.clear();
      while (!cursor.atEnd()) {
        const std::string token = cursor.token();
        long index = 0;
        if (!parseCornerIndex(token, &index) || index == 0)
          throw InvalidInputError(where(name, line_number) + "malformed face corner '" + token +
                                  "'");
        const long count = static_cast<long>(mesh.positions.size());
        const long resolved = index > 0 ? index - 1 : count + index;
        if (resolved < 0 || resolved >= count)
          throw InvalidInputError(where(name, line_number) + "face index " + std::to_string(index) +
                                  " out of range (" + std::to_string(count) +
                                  " vertices defined so far)");
        // A face of n corners makes n - 2 triangles: bound them while reading
        // (one line may hold millions of corners).
        if (corners.size() >= 2 &&
            mesh.triangles.size() + corners.size() - 1 > limits.max_triangles)
          throw ResourceLimitError(name + ": more than " + std::to_string(limits.max_triangles) +
                                   " triangles (the limit)");
        corners.push_back(static_cast<int>(resolved));
        long normal = 0;
        const long normal_count = static_cast<long>(normals.size());
        const long normal_index = !parseCornerNormal(token, &normal) ? -1
                                  : normal > 0                       ? normal - 1
                                                                     : normal_count + normal;
        corner_normals.push_back(
            normal_index >= 0 && normal_index < normal_count ? static_cast<int>(normal_index) : -1);
      }
      if (corners.size() < 3)
        throw InvalidInputError(where(name, line_number) + "face with fewer than 3 corners");
      if (corners.size() > 3) ++local_info.polygons_triangulated;
      for (size_t i = 1; i + 1 < corners.size(); ++i) {
        mesh.triangles.push_back({corners[0], corners[i], corners[i + 1]});
        if (!normals.empty()) {
          triangle_normals.resize(mesh.triangles.size() - 1, {-1, -1, -1});
          triangle_normals.push_back({corner_normals[0], corner_normals[i], corner_normals[i + 1]});
        }
        if (any_group) {
          groups.resize(mesh.triangles.size() - 1, 0);
          groups.push_back(group);
        }
      }
    }
    // vt, vn, vp, l, p, o, g, s, usemtl, mtllib and unknown keywords carry no surface.
  }
  if (mesh.triangles.empty()) throw InvalidInputError(name + ": no triangles (no 'f' faces found)");
  if (info) {
    if (!triangle_normals.empty()) triangle_normals.resize(mesh.triangles.size(), {-1, -1, -1});
    if (!groups.empty()) groups.resize(mesh.triangles.size(), 0);
    std::vector<int> key(mesh.positions.size());
    for (size_t i = 0; i < key.size(); ++i) key[i] = static_cast<int>(i);
    local_info.marked_edges = markedEdges(mesh, key, normals, triangle_normals, groups);
    *info = std::move(local_info);
  }
  return mesh;
}

std::vector<uint8_t> writeObj(const PolygonMesh& mesh) {
  std::string out;
  out.reserve(mesh.positions.size() * 40 + mesh.indices.size() * 8);
  out += "# AnisoQuad quad-dominant mesh\n";
  char buf[128];
  for (const Vec3& p : mesh.positions) {
    std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", p.x(), p.y(), p.z());
    out += buf;
  }
  for (int f = 0; f < mesh.numFaces(); ++f) {
    out += 'f';
    for (int i = 0; i < mesh.faceSize(f); ++i) {
      out += ' ';
      out += std::to_string(mesh.face(f)[i] + 1);
    }
    out += '\n';
  }
  return std::vector<uint8_t>(out.begin(), out.end());
}

std::vector<uint8_t> writeObjPolylines(const std::vector<PolylineGroup>& groups) {
  std::string out = "# AnisoQuad polylines\n";
  char buf[128];
  long base = 1;
  for (const PolylineGroup& group : groups) {
    out += "g " + group.name + "\n";
    for (const auto& line : group.polylines) {
      if (line.size() < 2) continue;
      for (const Vec3& p : line) {
        std::snprintf(buf, sizeof buf, "v %.9g %.9g %.9g\n", p.x(), p.y(), p.z());
        out += buf;
      }
      out += 'l';
      for (size_t i = 0; i < line.size(); ++i) out += ' ' + std::to_string(base + long(i));
      out += '\n';
      base += static_cast<long>(line.size());
    }
  }
  return std::vector<uint8_t>(out.begin(), out.end());
}

}  // namespace aq
