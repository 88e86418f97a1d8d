#include "estimator/internal/pcd.h"

#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/error.h"
#include "core/internal/lzf.h"

namespace cylpose::estimator {
namespace fs = std::filesystem;
namespace {

constexpr std::uint64_t kMaxPoints = std::uint64_t{1} << 31;  // as PCL's int indices
constexpr int kMaxFields = 256;

std::uint64_t WholeNumber(const std::string& word, const std::string& source,
                          const std::string& key) {
  if (word.empty() || word.size() > 19 ||
      word.find_first_not_of("0123456789") != std::string::npos) {
    throw InputError(source, key, "must be a whole number >= 0");
  }
  return std::stoull(word);
}

std::uint64_t WholeNumber(std::istringstream& words, const std::string& source,
                          const std::string& key) {
  std::string word;
  words >> word;
  return WholeNumber(word, source, key);
}

// Where x, y, z and the colour sit in a point (bytes), from the fields.
struct Layout {
  std::uint64_t point_step{0};
  int x{-1}, y{-1}, z{-1}, colour{-1};  // field indices
  std::vector<std::uint64_t> offset;    // each field's byte offset within a point
};

Layout MakeLayout(const PcdHeader& h, const std::string& source) {
  Layout l;
  for (size_t f = 0; f < h.fields.size(); ++f) {
    const PcdField& field = h.fields[f];
    l.offset.push_back(l.point_step);
    l.point_step += static_cast<std::uint64_t>(field.size) * field.count;
    const bool xyz = field.name == "x" || field.name == "y" || field.name == "z";
    if (xyz) {
      if (field.type != 'F' || field.size != 4 || field.count != 1) {
        throw InputError(source, "FIELDS", "'" + field.name + "' must be one 4-byte float (F 4 1)");
      }
      (field.name == "x" ? l.x : field.name == "y" ? l.y : l.z) = static_cast<int>(f);
    }
    if ((field.name == "rgb" || field.name == "rgba") && field.size == 4 && field.count == 1) {
      l.colour = static_cast<int>(f);
    }
  }
  if (l.x < 0 || l.y < 0 || l.z < 0) throw InputError(source, "FIELDS", "must include x, y and z");
  return l;
}

void SetColour(std::uint32_t bits, pcl::PointXYZRGB* p) {
  p->r = static_cast<std::uint8_t>((bits >> 16) & 0xff);
  p->g = static_cast<std::uint8_t>((bits >> 8) & 0xff);
  p->b = static_cast<std::uint8_t>(bits & 0xff);
}

}  // namespace

PcdHeader ReadPcdHeader(const fs::path& path) {
  const std::string source = path.string();
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError(source, "", "cannot open");
  PcdHeader h;
  std::vector<int> sizes, counts;
  std::vector<char> types;
  bool have_width = false, have_height = false, have_points = false;
  std::string line;
  for (int n = 0; n < 64 && std::getline(file, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.empty() || line[0] == '#') continue;
    std::istringstream words(line);
    std::string key;
    words >> key;
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      for (std::string name; words >> name;) {
        if (static_cast<int>(h.fields.size()) == kMaxFields)
          throw InputError(source, key, "more than 256 fields");
        h.fields.push_back({name});
      }
      if (h.fields.empty()) throw InputError(source, key, "no fields");
    } else if (key == "SIZE" || key == "COUNT") {
      std::vector<int>& out = key == "SIZE" ? sizes : counts;
      for (std::string word; words >> word;) {
        const std::uint64_t v = WholeNumber(word, source, key);
        if (key == "SIZE" && v != 1 && v != 2 && v != 4 && v != 8)
          throw InputError(source, key, "sizes must be 1, 2, 4 or 8");
        if (key == "COUNT" && (v < 1 || v > 4096))
          throw InputError(source, key, "counts must be 1 to 4096");
        out.push_back(static_cast<int>(v));
      }
    } else if (key == "TYPE") {
      for (std::string t; words >> t;) {
        if (t != "F" && t != "U" && t != "I")
          throw InputError(source, key, "types must be F, U or I");
        types.push_back(t[0]);
      }
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      const std::uint64_t v = WholeNumber(words, source, key);
      if (key == "WIDTH") h.width = v, have_width = true;
      if (key == "HEIGHT") h.height = v, have_height = true;
      if (key == "POINTS") h.points = v, have_points = true;
    } else if (key == "DATA") {
      words >> h.data;
      if (h.data != "ascii" && h.data != "binary" && h.data != "binary_compressed")
        throw InputError(source, key, "must be ascii, binary or binary_compressed");
      if (!have_width || !have_height)
        throw InputError(source, "header", "WIDTH or HEIGHT missing before DATA");
      const std::size_t nf = h.fields.size();
      if (nf == 0) throw InputError(source, "FIELDS", "missing");
      if (sizes.size() != nf) throw InputError(source, "SIZE", "must give one size per field");
      if (types.size() != nf) throw InputError(source, "TYPE", "must give one type per field");
      if (counts.empty()) counts.assign(nf, 1);
      if (counts.size() != nf) throw InputError(source, "COUNT", "must give one count per field");
      for (std::size_t f = 0; f < nf; ++f) {
        h.fields[f].size = sizes[f];
        h.fields[f].type = types[f];
        h.fields[f].count = counts[f];
      }
      if (h.width > kMaxPoints || h.height > kMaxPoints || h.width * h.height > kMaxPoints)
        throw InputError(source, "WIDTH/HEIGHT", "more than 2^31 points");
      if (!have_points) h.points = h.width * h.height;
      if (h.points != h.width * h.height)
        throw InputError(source, "POINTS", "must be WIDTH x HEIGHT");
      const std::streamoff at = file.tellg();
      if (at < 0) throw InputError(source, "DATA", "no data after the header");
      h.data_offset = static_cast<std::uint64_t>(at);
      MakeLayout(h, source);  // checks x, y, z
      return h;
    } else {
      throw InputError(source, "header", "unknown line '" + line.substr(0, 40) + "'");
    }
  }
  throw InputError(source, "header", "not a PCD header (no DATA line)");
}

void ReadPcdPoints(const fs::path& path, const PcdHeader& h, CloudXYZRGB* cloud,
                   PcdBuffers* buffers) {
  const std::string source = path.string();
  const Layout l = MakeLayout(h, source);
  std::ifstream file(path, std::ios::binary);
  if (!file) throw InputError(source, "", "cannot open");
  std::error_code error;
  const std::uint64_t file_size = fs::file_size(path, error);
  if (error || file_size < h.data_offset) throw InputError(source, "DATA", "cannot size the file");
  const std::uint64_t available = file_size - h.data_offset;
  file.seekg(static_cast<std::streamoff>(h.data_offset));
  const float nan = std::numeric_limits<float>::quiet_NaN();
  if (h.data == "ascii") cloud->clear();  // it sets only the fields it has
  cloud->resize(h.points);                // a cloud of this size keeps its points' memory
  cloud->width = static_cast<std::uint32_t>(h.width);
  cloud->height = static_cast<std::uint32_t>(h.height);
  cloud->is_dense = false;

  if (h.data == "ascii") {
    std::string line;
    for (std::uint64_t i = 0; i < h.points; ++i) {
      if (!std::getline(file, line)) {
        throw InputError(
            source, "DATA",
            "ends after " + std::to_string(i) + " of " + std::to_string(h.points) + " points");
      }
      std::istringstream words(line);
      pcl::PointXYZRGB& p = (*cloud)[i];
      p.x = p.y = p.z = nan;
      for (size_t f = 0; f < h.fields.size(); ++f) {
        for (int k = 0; k < h.fields[f].count; ++k) {
          std::string word;
          if (!(words >> word)) {
            throw InputError(source, "DATA", "point " + std::to_string(i) + " has too few values");
          }
          const bool is_xyz = static_cast<int>(f) == l.x || static_cast<int>(f) == l.y ||
                              static_cast<int>(f) == l.z;
          if (!is_xyz && static_cast<int>(f) != l.colour) continue;
          char* end = nullptr;
          if (is_xyz) {
            const float v = std::strtof(word.c_str(), &end);
            if (end == word.c_str() || *end != '\0') {
              throw InputError(
                  source, "DATA",
                  "point " + std::to_string(i) + ": '" + word.substr(0, 20) + "' is not a number");
            }
            (static_cast<int>(f) == l.x ? p.x : static_cast<int>(f) == l.y ? p.y : p.z) = v;
          } else {
            std::uint32_t bits = 0;
            if (h.fields[f].type == 'F') {
              const float v = std::strtof(word.c_str(), &end);
              std::memcpy(&bits, &v, 4);
            } else {
              bits = static_cast<std::uint32_t>(std::strtoull(word.c_str(), &end, 10));
            }
            if (end == word.c_str() || *end != '\0') {
              throw InputError(
                  source, "DATA",
                  "point " + std::to_string(i) + ": '" + word.substr(0, 20) + "' is not a colour");
            }
            SetColour(bits, &p);
          }
        }
      }
    }
    return;
  }

  const std::uint64_t bytes = h.points * l.point_step;
  PcdBuffers own;
  if (buffers == nullptr) buffers = &own;
  std::vector<char>& raw = buffers->raw;
  bool soa = false;  // binary_compressed stores each field's values together
  if (h.data == "binary") {
    if (available < bytes) {
      throw InputError(source, "DATA",
                       "holds " + std::to_string(available) + " bytes, the header needs " +
                           std::to_string(bytes));
    }
    raw.resize(bytes);
    file.read(raw.data(), static_cast<std::streamsize>(bytes));
  } else {
    std::uint32_t sizes[2] = {0, 0};  // compressed, uncompressed
    if (available < 8 || !file.read(reinterpret_cast<char*>(sizes), 8)) {
      throw InputError(source, "DATA", "binary_compressed without its sizes");
    }
    if (sizes[1] != bytes) {
      throw InputError(source, "DATA",
                       "uncompresses to " + std::to_string(sizes[1]) + " bytes, the header needs " +
                           std::to_string(bytes));
    }
    if (sizes[0] > available - 8) {
      throw InputError(source, "DATA", "compressed size beyond the end of the file");
    }
    std::vector<char>& packed = buffers->packed;
    packed.resize(sizes[0]);
    file.read(packed.data(), static_cast<std::streamsize>(packed.size()));
    raw.resize(bytes);
    if (bytes > 0 && cylpose::internal::LzfDecompress(packed.data(), sizes[0], raw.data(),
                                                      sizes[1]) != sizes[1]) {
      throw InputError(source, "DATA", "does not decompress");
    }
    soa = true;
  }
  if (!file) throw InputError(source, "DATA", "cannot read the points");
  // Where field f's value of point 0 is and how far apart the points' values are: within a
  // point (binary), or in the field's own plane (binary_compressed). x, y, z and the colour are
  // each one 4-byte value (MakeLayout).
  std::uint64_t plane = 0;
  std::vector<const char*> first(h.fields.size());
  std::vector<std::uint64_t> stride(h.fields.size());
  for (size_t f = 0; f < h.fields.size(); ++f) {
    const std::uint64_t value_bytes =
        static_cast<std::uint64_t>(h.fields[f].size) * h.fields[f].count;
    first[f] = raw.data() + (soa ? plane : l.offset[f]);
    stride[f] = soa ? value_bytes : l.point_step;
    plane += h.points * value_bytes;
  }
  const char *x = first[l.x], *y = first[l.y], *z = first[l.z];
  const std::uint64_t sx = stride[l.x], sy = stride[l.y], sz = stride[l.z];
  // Every field a fresh point has, written: a reused cloud's points keep nothing of before.
  pcl::PointXYZRGB* points = cloud->points.data();
  for (std::uint64_t i = 0; i < h.points; ++i) {
    std::memcpy(&points[i].x, x + i * sx, 4);
    std::memcpy(&points[i].y, y + i * sy, 4);
    std::memcpy(&points[i].z, z + i * sz, 4);
    points[i].data[3] = 1.0f;
  }
  const char* colour = l.colour >= 0 ? first[l.colour] : nullptr;
  const std::uint64_t sc = l.colour >= 0 ? stride[l.colour] : 0;
  for (std::uint64_t i = 0; i < h.points; ++i) {
    std::uint32_t bits = 0;  // black without a colour field
    if (colour != nullptr) std::memcpy(&bits, colour + i * sc, 4);
    points[i].rgba = 0xff000000u | (bits & 0xffffffu);
  }
}

}  // namespace cylpose::estimator
