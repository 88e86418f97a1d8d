// The dataset readers on arbitrary bytes. The first byte picks the file the rest becomes, in a
// dataset that is otherwise valid (one 4 x 3 camera, frame 0): 0 cameras.json (OpenDataset),
// 1 the camera's PCD (ReadFrame), 2 frames.csv (ReadTruth), 3 an estimates.csv (ReadEstimates).
// Each must accept the file or throw InputError. Seed corpus: fuzz/seeds/dataset/.
#include <cstdint>
#include <filesystem>
#include <fstream>

#include "core/error.h"
#include "estimator/dataset.h"
#include "fuzz/fuzz_support.h"
#include "reports/csv.h"

namespace {

namespace fs = std::filesystem;

const char* kCameras =
    R"({"cameras": [{"name": "c", "width_px": 4, "height_px": 3, "fx_px": 3, "fy_px": 3,
        "cx_px": 2, "cy_px": 1.5, "X_BC": [1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,0,1]}]})";
const char* kPcd =
    "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\n"
    "TYPE F F F U\nCOUNT 1 1 1 1\nWIDTH 4\nHEIGHT 3\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 12\n"
    "DATA ascii\n"
    "0 0 1 0\n0 0 1 0\n0 0 1 0\n0 0 1 0\n0 0 1 0\n0 0 1 0\n"
    "0 0 1 0\n0 0 1 0\n0 0 1 0\n0 0 1 0\n0 0 1 0\n0 0 1 0\n";

void Write(const fs::path& path, const char* data, size_t size) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(data, static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, size_t size) {
  if (size < 1) return 0;
  const fs::path dir = cylpose::fuzz::WorkDir() / "dataset";
  fs::create_directories(dir / "frames/000000");
  const auto* body = reinterpret_cast<const char*>(data + 1);
  const size_t n = size - 1;
  Write(dir / "cameras.json", kCameras, std::char_traits<char>::length(kCameras));
  Write(dir / "frames/000000/c.pcd", kPcd, std::char_traits<char>::length(kPcd));
  try {
    switch (data[0] % 4) {
      case 0:
        Write(dir / "cameras.json", body, n);
        (void)cylpose::estimator::OpenDataset(dir);
        break;
      case 1: {
        Write(dir / "frames/000000/c.pcd", body, n);
        const cylpose::estimator::Dataset d = cylpose::estimator::OpenDataset(dir);
        (void)cylpose::estimator::ReadFrame(d, 0);
        break;
      }
      case 2:
        Write(dir / "frames.csv", body, n);
        (void)cylpose::reports::ReadTruth(dir / "frames.csv");
        break;
      case 3:
        Write(dir / "estimates.csv", body, n);
        (void)cylpose::reports::ReadEstimates(dir / "estimates.csv");
        break;
    }
  } catch (const cylpose::InputError&) {
  }
  return 0;
}
