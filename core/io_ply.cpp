// PLY reader (Turk's polygon file format): ASCII, binary little- and
// big-endian. The vertex element's x, y, z may have any numeric type; the face
// element's index list any count and index types; every other property and
// element is skipped. Polygons are fan-triangulated.
//
// Nothing the header claims is trusted: before an element is read, its count
// times the smallest size one element can have must fit in the bytes that
// follow, so no loop or allocation grows with a count the file does not hold.
#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

#include "errors.h"
#include "io.h"
#include "io_text.h"

namespace aq {
namespace {

enum class PlyType { Int8, Uint8, Int16, Uint16, Int32, Uint32, Float32, Float64 };

bool parseType(const std::string& s, PlyType* type) {
  static const struct {
    const char* name;
    PlyType type;
  } kTypes[] = {
      {"char", PlyType::Int8},      {"int8", PlyType::Int8},       {"uchar", PlyType::Uint8},
      {"uint8", PlyType::Uint8},    {"short", PlyType::Int16},     {"int16", PlyType::Int16},
      {"ushort", PlyType::Uint16},  {"uint16", PlyType::Uint16},   {"int", PlyType::Int32},
      {"int32", PlyType::Int32},    {"uint", PlyType::Uint32},     {"uint32", PlyType::Uint32},
      {"float", PlyType::Float32},  {"float32", PlyType::Float32}, {"double", PlyType::Float64},
      {"float64", PlyType::Float64}};
  for (const auto& t : kTypes)
    if (s == t.name) {
      *type = t.type;
      return true;
    }
  return false;
}

size_t sizeOf(PlyType type) {
  switch (type) {
    case PlyType::Int8:
    case PlyType::Uint8:
      return 1;
    case PlyType::Int16:
    case PlyType::Uint16:
      return 2;
    case PlyType::Int32:
    case PlyType::Uint32:
    case PlyType::Float32:
      return 4;
    case PlyType::Float64:
      return 8;
  }
  return 1;
}

struct PlyProperty {
  std::string name;
  PlyType type = PlyType::Float32;  // of the value, or of a list's entries
  bool list = false;
  PlyType count_type = PlyType::Uint8;
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  std::vector<PlyProperty> properties;
};

enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

struct PlyHeader {
  PlyEncoding encoding = PlyEncoding::Ascii;
  std::vector<PlyElement> elements;
  size_t body = 0;  // offset of the first byte after "end_header"'s line
};

std::vector<std::string> words(const char* b, const char* e) {
  std::vector<std::string> out;
  detail::TextTokens tokens(b, e);
  std::string w;
  while (tokens.next(&w)) out.push_back(w);
  return out;
}

PlyHeader parseHeader(const std::vector<uint8_t>& bytes, const std::string& name) {
  const char* begin = reinterpret_cast<const char*>(bytes.data());
  const char* end = begin + bytes.size();
  PlyHeader header;
  bool have_format = false;
  int line_number = 0;
  const char* p = begin;
  auto fail = [&](const std::string& what) {
    return InvalidInputError(name + ":" + std::to_string(line_number) + ": " + what);
  };
  while (p < end) {
    const char* line_end = static_cast<const char*>(std::memchr(p, '\n', end - p));
    const char* next = line_end ? line_end + 1 : end;
    if (!line_end) line_end = end;
    ++line_number;
    const std::vector<std::string> w = words(p, line_end);
    p = next;
    if (line_number == 1) {
      if (w.size() != 1 || w[0] != "ply") throw fail("not a PLY file (no 'ply' magic)");
      continue;
    }
    if (w.empty() || w[0] == "comment" || w[0] == "obj_info") continue;
    if (w[0] == "end_header") {
      if (!have_format) throw fail("PLY header without a 'format' line");
      header.body = static_cast<size_t>(p - begin);
      return header;
    }
    if (w[0] == "format") {
      if (w.size() < 2) throw fail("malformed 'format' line");
      if (w[1] == "ascii")
        header.encoding = PlyEncoding::Ascii;
      else if (w[1] == "binary_little_endian")
        header.encoding = PlyEncoding::BinaryLittleEndian;
      else if (w[1] == "binary_big_endian")
        header.encoding = PlyEncoding::BinaryBigEndian;
      else
        throw fail("unknown PLY format '" + w[1].substr(0, 40) + "'");
      have_format = true;
    } else if (w[0] == "element") {
      if (w.size() != 3) throw fail("malformed 'element' line (expected: element NAME COUNT)");
      PlyElement element;
      element.name = w[1];
      char* stop = nullptr;
      const char* digits = w[2].c_str();
      element.count = std::strtoull(digits, &stop, 10);
      if (*stop != '\0' || w[2].empty() || w[2][0] == '-' || w[2].size() > 19)
        throw fail("element count '" + w[2].substr(0, 40) + "' is not a non-negative integer");
      header.elements.push_back(std::move(element));
    } else if (w[0] == "property") {
      if (header.elements.empty()) throw fail("'property' before any 'element'");
      PlyProperty property;
      const bool ok = w.size() >= 2 && w[1] == "list"
                          ? w.size() == 5 && parseType(w[2], &property.count_type) &&
                                parseType(w[3], &property.type)
                          : w.size() == 3 && parseType(w[1], &property.type);
      if (!ok) throw fail("malformed 'property' line");
      property.list = w[1] == "list";
      property.name = w.back();
      if (property.list &&
          (property.count_type == PlyType::Float32 || property.count_type == PlyType::Float64))
        throw fail("a list's count type must be an integer type");
      header.elements.back().properties.push_back(std::move(property));
    }
    // Any other line is ignored like a comment: Blender 2.4x writes a bare
    // "Created by ..." line there. What matters (elements, properties) is checked.
  }
  throw InvalidInputError(name + ": truncated PLY header (no 'end_header')");
}

// Reads the body's values in order, whatever the encoding.
class PlyBody {
 public:
  PlyBody(const std::vector<uint8_t>& bytes, const PlyHeader& header, const std::string& name)
      : p_(bytes.data() + header.body),
        end_(bytes.data() + bytes.size()),
        encoding_(header.encoding),
        tokens_(reinterpret_cast<const char*>(p_), reinterpret_cast<const char*>(end_)),
        name_(name) {}

  bool ascii() const { return encoding_ == PlyEncoding::Ascii; }
  /// Bytes not yet read (ASCII: from the current token on).
  size_t remaining() const {
    const uint8_t* at = ascii() ? reinterpret_cast<const uint8_t*>(tokens_.position()) : p_;
    return static_cast<size_t>(end_ - at);
  }

  double value(PlyType type, const char* what) {
    if (ascii()) {
      const char *b, *e;
      if (!tokens_.next(&b, &e)) throw truncated(what);
      double v = 0;
      if (!detail::parseNumber(b, e, &v))
        throw InvalidInputError(name_ + ": malformed number '" + std::string(b, e).substr(0, 40) +
                                "' in " + what + " (line " + std::to_string(tokens_.line()) +
                                " of the file)");
      // The declared precision, as the binary encodings store it: the ASCII and
      // the binary file of one mesh give the same mesh.
      return type == PlyType::Float32 && std::isfinite(v) ? static_cast<float>(v) : v;
    }
    const size_t n = sizeOf(type);
    if (static_cast<size_t>(end_ - p_) < n) throw truncated(what);
    uint8_t raw[8];
    std::memcpy(raw, p_, n);
    p_ += n;
    if (encoding_ == PlyEncoding::BinaryBigEndian) std::reverse(raw, raw + n);
    switch (type) {
      case PlyType::Int8:
        return static_cast<int8_t>(raw[0]);
      case PlyType::Uint8:
        return raw[0];
      case PlyType::Int16: {
        int16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case PlyType::Uint16: {
        uint16_t v;
        std::memcpy(&v, raw, 2);
        return v;
      }
      case PlyType::Int32: {
        int32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::Uint32: {
        uint32_t v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::Float32: {
        float v;
        std::memcpy(&v, raw, 4);
        return v;
      }
      case PlyType::Float64: {
        double v;
        std::memcpy(&v, raw, 8);
        return v;
      }
    }
    return 0;
  }

  /// A list's length: a whole number that the remaining bytes can hold.
  uint64_t listCount(const PlyProperty& property, const char* what) {
    const double c = value(property.count_type, what);
    if (!(c >= 0) || c != std::floor(c) || c > 4294967295.0)
      throw InvalidInputError(name_ + ": invalid list length in " + what);
    const uint64_t count = static_cast<uint64_t>(c);
    // ASCII entries take at least two bytes (a digit and a separator) but the last.
    const uint64_t min_bytes = ascii() ? 2 * count - (count > 0) : count * sizeOf(property.type);
    if (min_bytes > remaining()) throw truncated(what);
    return count;
  }

  /// Skips one value of every kind of property.
  void skip(const PlyProperty& property, const char* what) {
    if (!property.list) {
      value(property.type, what);
      return;
    }
    const uint64_t count = listCount(property, what);
    if (ascii()) {
      for (uint64_t i = 0; i < count; ++i) value(property.type, what);
    } else {
      p_ += count * sizeOf(property.type);  // listCount checked that they are there
    }
  }

  /// Throws unless `count` elements of at least this size fit in the rest of the file.
  void checkCount(const PlyElement& element) const {
    uint64_t min_bytes = 0;  // binary: fixed sizes and list counts; ASCII: one token each
    for (const PlyProperty& property : element.properties)
      min_bytes += ascii() ? 2 : sizeOf(property.list ? property.count_type : property.type);
    if (min_bytes == 0) return;
    // ASCII: the last token needs no separator.
    const uint64_t available = remaining() + (ascii() ? 1 : 0);
    if (element.count > available / min_bytes)
      throw InvalidInputError(name_ + ": the PLY header announces " +
                              std::to_string(element.count) + " " + element.name +
                              " elements, more than the " + std::to_string(remaining()) +
                              " bytes after the header can hold");
  }

 private:
  InvalidInputError truncated(const char* what) const {
    return InvalidInputError(name_ + ": truncated PLY body (the file ends in " + what + ")");
  }

  const uint8_t* p_;
  const uint8_t* end_;
  PlyEncoding encoding_;
  detail::TextTokens tokens_;
  const std::string& name_;
};

// A bad index as the file gave it (a double may hold any value: no cast to an integer).
std::string indexText(double v) {
  char text[32];
  std::snprintf(text, sizeof text, "%.17g", v);
  return text;
}

int findProperty(const PlyElement& element, const char* name) {
  for (size_t i = 0; i < element.properties.size(); ++i)
    if (element.properties[i].name == name) return static_cast<int>(i);
  return -1;
}

// The face element's index list: vertex_indices (or vertex_index), else its only list.
int faceIndexList(const PlyElement& face) {
  for (const char* n : {"vertex_indices", "vertex_index"}) {
    const int i = findProperty(face, n);
    if (i >= 0 && face.properties[i].list) return i;
  }
  int found = -1;
  for (size_t i = 0; i < face.properties.size(); ++i)
    if (face.properties[i].list) {
      if (found >= 0) return -1;
      found = static_cast<int>(i);
    }
  return found;
}

}  // namespace

bool looksLikePly(const std::vector<uint8_t>& bytes) {
  return bytes.size() >= 4 && std::memcmp(bytes.data(), "ply", 3) == 0 &&
         (bytes[3] == '\n' || (bytes[3] == '\r' && bytes.size() >= 5 && bytes[4] == '\n'));
}

TriangleMesh readPly(const std::vector<uint8_t>& bytes, const std::string& name, LoadInfo* info,
                     const LoadLimits& limits) {
  if (bytes.empty()) throw InvalidInputError(name + ": empty file");
  if (bytes.size() > limits.max_bytes)
    throw ResourceLimitError(name + ": file is larger than the limit of " +
                             std::to_string(limits.max_bytes >> 20) + " MiB");
  const PlyHeader header = parseHeader(bytes, name);
  int vertex_element = -1, face_element = -1;
  for (size_t i = 0; i < header.elements.size(); ++i) {
    const std::string& n = header.elements[i].name;
    if (n == "vertex" && vertex_element < 0) vertex_element = static_cast<int>(i);
    if (n == "face" && face_element < 0) face_element = static_cast<int>(i);
  }
  if (vertex_element < 0) throw InvalidInputError(name + ": PLY file without a 'vertex' element");
  const PlyElement& vertices = header.elements[vertex_element];
  int xyz[3];
  for (int k = 0; k < 3; ++k) {
    xyz[k] = findProperty(vertices, k == 0 ? "x" : k == 1 ? "y" : "z");
    if (xyz[k] < 0 || vertices.properties[xyz[k]].list)
      throw InvalidInputError(name + ": the PLY vertex element has no scalar '" +
                              std::string(1, "xyz"[k]) + "' property");
  }
  if (face_element < 0 || header.elements[face_element].count == 0)
    throw InvalidInputError(name + ": no faces in the PLY file (a point cloud?)");
  const int index_list = faceIndexList(header.elements[face_element]);
  if (index_list < 0)
    throw InvalidInputError(name + ": the PLY face element has no 'vertex_indices' list");
  PlyBody body(bytes, header, name);
  // Every count must fit in the body before anything is read or allocated.
  for (const PlyElement& element : header.elements) body.checkCount(element);
  if (vertices.count > static_cast<uint64_t>(INT_MAX) ||
      vertices.count > 3 * static_cast<uint64_t>(limits.max_triangles))
    throw ResourceLimitError(name + ": " + std::to_string(vertices.count) +
                             " vertices, more than the limit of 3 per allowed triangle");
  const long long num_vertices = static_cast<long long>(vertices.count);

  TriangleMesh mesh;
  LoadInfo local_info;
  std::vector<int> corners;
  for (size_t e = 0; e < header.elements.size(); ++e) {
    const PlyElement& element = header.elements[e];
    if (element.properties.empty()) continue;  // holds no bytes
    body.checkCount(element);
    const std::string what = "a '" + element.name + "' element";
    const bool is_vertex = static_cast<int>(e) == vertex_element;
    const bool is_face = static_cast<int>(e) == face_element;
    if (is_vertex) mesh.positions.reserve(element.count);  // bounded by checkCount
    for (uint64_t i = 0; i < element.count; ++i) {
      if (is_vertex) {
        double p[3] = {0, 0, 0};
        for (size_t k = 0; k < element.properties.size(); ++k) {
          const PlyProperty& property = element.properties[k];
          if (property.list) {
            body.skip(property, what.c_str());
            continue;
          }
          const double v = body.value(property.type, what.c_str());
          for (int c = 0; c < 3; ++c)
            if (xyz[c] == static_cast<int>(k)) p[c] = v;
        }
        if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2]))
          throw InvalidInputError(name + ": vertex " + std::to_string(i) +
                                  " has a coordinate that is not finite");
        mesh.positions.emplace_back(p[0], p[1], p[2]);
      } else if (is_face) {
        for (size_t k = 0; k < element.properties.size(); ++k) {
          const PlyProperty& property = element.properties[k];
          if (static_cast<int>(k) != index_list) {
            body.skip(property, what.c_str());
            continue;
          }
          const uint64_t count = body.listCount(property, what.c_str());
          corners.clear();
          for (uint64_t c = 0; c < count; ++c) {
            const double v = body.value(property.type, what.c_str());
            if (!(v >= 0 && v < static_cast<double>(num_vertices)) || v != std::floor(v))
              throw InvalidInputError(name + ": face " + std::to_string(i) + " has vertex index " +
                                      indexText(v) + " out of range (" +
                                      std::to_string(num_vertices) + " vertices)");
            // A polygon is kept whole only up to the size any real file uses.
            if (corners.size() < 65536) corners.push_back(static_cast<int>(v));
          }
          if (count > 65536)
            throw InvalidInputError(name + ": face " + std::to_string(i) +
                                    " has more than 65536 corners");
          if (corners.size() < 3) {
            ++local_info.skipped_faces;
            continue;
          }
          if (corners.size() > 3) ++local_info.polygons_triangulated;
          for (size_t c = 1; c + 1 < corners.size(); ++c)
            mesh.triangles.push_back({corners[0], corners[c], corners[c + 1]});
          if (mesh.triangles.size() > limits.max_triangles)
            throw ResourceLimitError(name + ": more than " + std::to_string(limits.max_triangles) +
                                     " triangles (the limit)");
        }
      } else {
        for (const PlyProperty& property : element.properties) body.skip(property, what.c_str());
      }
    }
  }
  if (mesh.triangles.empty())
    throw InvalidInputError(name + ": no faces with 3 or more corners in the PLY file");
  if (info) *info = local_info;
  return mesh;
}

}  // namespace aq
