// What writing a dataset costs, file by file, on one rendered paper-rig view (camera 1): the
// cloud as PCL writes it and as simulator/internal/pcd_writer.h does (the same bytes), and each
// PNG under the zlib levels and strategies OpenCV 4.6 offers and by our encoder, in memory
// (bytes counter: the file's size). The dataset's PNG settings were chosen from this table. Beside
// it, the disk's own write bandwidth for one frame's files (BM_Disk/write).
//   build/cylpose_bench --benchmark_filter='BM_Write|BM_Disk'
#include <benchmark/benchmark.h>
#include <pcl/io/pcd_io.h>

#include <fcntl.h>
#include <unistd.h>

#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "core/files.h"
#include "core/internal/png.h"
#include "core/units.h"
#include "robots/urdf.h"
#include "simulator/internal/pcd_writer.h"
#include "simulator/simulator.h"

namespace cylpose::simulator {
namespace {

const RenderedFrame& PaperFrame() {
  static const robots::KinematicModel model(robots::ParseUrdfFile(robots::ShippedUrdfPath("ur5")));
  static const RenderedFrame frame = [] {
    Simulator sim(model, PaperRig(), SimulatorOptions{});
    Eigen::VectorXd q(6);
    q << DegToRad(-30), DegToRad(-90), 0, DegToRad(-90), 0, 0;
    return sim.Render(0, q);
  }();
  return frame;
}

std::filesystem::path Scratch(const std::string& name) {
  return std::filesystem::temp_directory_path() / ("cylpose_bench_" + name);
}

// arg binary 0: PCL's savePCDFileBinaryCompressed; 1: its savePCDFileBinary.
void BM_WritePcdPcl(benchmark::State& state) {
  const CloudXYZRGB& cloud = *PaperFrame().observation.views[0].cloud;
  const std::string path = Scratch("pcl.pcd").string();
  const bool binary = state.range(0) != 0;
  for (auto _ : state) {
    if (binary) {
      pcl::io::savePCDFileBinary(path, cloud);
    } else {
      pcl::io::savePCDFileBinaryCompressed(path, cloud);
    }
  }
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_WritePcdPcl)
    ->Name("BM_Write/pcd/pcl")
    ->ArgName("binary")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);

// arg binary 0: DATA binary_compressed, as PCL's savePCDFileBinaryCompressed; 1: DATA binary.
void BM_WritePcdOurs(benchmark::State& state) {
  const CloudXYZRGB& cloud = *PaperFrame().observation.views[0].cloud;
  const std::filesystem::path path = Scratch("ours.pcd");
  const PcdEncoding encoding =
      state.range(0) != 0 ? PcdEncoding::kBinary : PcdEncoding::kBinaryCompressed;
  PcdScratch scratch;
  for (auto _ : state) WritePcd(path, cloud, encoding, &scratch);
  state.counters["bytes"] = static_cast<double>(std::filesystem::file_size(path));
  std::filesystem::remove(path);
}
BENCHMARK(BM_WritePcdOurs)
    ->Name("BM_Write/pcd/ours")
    ->ArgName("binary")
    ->Arg(0)
    ->Arg(1)
    ->Unit(benchmark::kMillisecond);

// args: image (0 depth, 1 rgb, 2 label), zlib level (-1: OpenCV's default, which is level 1,
// the SUB filter and the RLE strategy), strategy (IMWRITE_PNG_STRATEGY_*; with a level, OpenCV
// lets libpng choose the filters).
void BM_WritePng(benchmark::State& state) {
  const RenderedFrame& frame = PaperFrame();
  const View& view = frame.observation.views[0];
  const int W = view.intrinsics.width_px, H = view.intrinsics.height_px;
  cv::Mat image;
  switch (state.range(0)) {
    case 0:
      image = cv::Mat(H, W, CV_16UC1, const_cast<std::uint16_t*>(view.depth_mm.data()));
      break;
    case 1:
      image = cv::Mat(H, W, CV_8UC3, const_cast<std::uint8_t*>(view.rgb.data()));
      break;
    default:
      image = cv::Mat(H, W, CV_8UC1, const_cast<std::uint8_t*>(frame.labels[0].data()));
  }
  std::vector<int> params;
  if (state.range(1) >= 0) {
    params = {cv::IMWRITE_PNG_COMPRESSION, static_cast<int>(state.range(1)),
              cv::IMWRITE_PNG_STRATEGY, static_cast<int>(state.range(2))};
  }
  std::vector<uchar> png;
  for (auto _ : state) cv::imencode(".png", image, png, params);
  state.counters["bytes"] = static_cast<double>(png.size());
}
BENCHMARK(BM_WritePng)
    ->Name("BM_Write/png")
    ->ArgNames({"image", "level", "strategy"})
    ->Args({0, -1, 0})
    ->Args({1, -1, 0})
    ->Args({2, -1, 0})
    ->ArgsProduct({{0, 1, 2},
                   {0, 1, 3},
                   {cv::IMWRITE_PNG_STRATEGY_DEFAULT, cv::IMWRITE_PNG_STRATEGY_HUFFMAN_ONLY,
                    cv::IMWRITE_PNG_STRATEGY_RLE}})
    ->Unit(benchmark::kMillisecond);

// arg image (0 depth, 1 rgb, 2 label): core/internal/png.h, the dataset's encoder (bytes counter:
// the file's size), beside OpenCV's default above (level -1), whose parse it shares.
void BM_WritePngOurs(benchmark::State& state) {
  const RenderedFrame& frame = PaperFrame();
  const View& view = frame.observation.views[0];
  const int W = view.intrinsics.width_px, H = view.intrinsics.height_px;
  PngImage image{view.depth_mm.data(), W, H, 1, 16};
  if (state.range(0) == 1) image = {view.rgb.data(), W, H, 3, 8};
  if (state.range(0) == 2) image = {frame.labels[0].data(), W, H, 1, 8};
  PngScratch scratch;
  for (auto _ : state) EncodePng(image, &scratch);
  state.counters["bytes"] = static_cast<double>(scratch.file.size());
}
BENCHMARK(BM_WritePngOurs)
    ->Name("BM_Write/png/ours")
    ->ArgName("image")
    ->DenseRange(0, 2)
    ->Unit(benchmark::kMillisecond);

// One paper-rig frame's files as the dataset holds them (both views' PCD and three PNGs, the
// dataset's own encoders), written into a frame folder of their own each iteration (eight
// folders in turn, so a run of seconds holds about 19 MB). arg sync 0: the way `render` writes
// (WriteFileBytes, into the page cache); 1: each file on the device before the next
// (fdatasync), the disk's own bandwidth. arg binary: the clouds as DATA binary (1) or
// binary_compressed (0). Counters: bytes_per_second, frames_per_s.
void BM_DiskWrite(benchmark::State& state) {
  const RenderedFrame& frame = PaperFrame();
  std::vector<std::pair<std::string, std::vector<char>>> files;
  PcdScratch scratch;
  for (size_t v = 0; v < frame.observation.views.size(); ++v) {
    const View& view = frame.observation.views[v];
    const int W = view.intrinsics.width_px, H = view.intrinsics.height_px;
    const std::string camera = "camera" + std::to_string(v + 1);
    EncodePcd(*view.cloud,
              state.range(1) != 0 ? PcdEncoding::kBinary : PcdEncoding::kBinaryCompressed,
              &scratch);
    files.push_back({camera + ".pcd", std::vector<char>(scratch.file.begin(), scratch.file.end())});
    auto png = [&](const std::string& name, const void* pixels, int channels, int bit_depth) {
      const std::vector<std::uint8_t> bytes = EncodePng({pixels, W, H, channels, bit_depth});
      files.push_back({camera + name, std::vector<char>(bytes.begin(), bytes.end())});
    };
    png("_depth.png", view.depth_mm.data(), 1, 16);
    png("_rgb.png", view.rgb.data(), 3, 8);
    png("_label.png", frame.labels[v].data(), 1, 8);
  }
  size_t frame_bytes = 0;
  for (const auto& f : files) frame_bytes += f.second.size();
  const bool sync = state.range(0) != 0;
  const std::filesystem::path root = Scratch(sync ? "disk_sync" : "disk");
  for (int k = 0; k < 8; ++k) std::filesystem::create_directories(root / std::to_string(k));
  int folder = 0;
  for (auto _ : state) {
    const std::filesystem::path dir = root / std::to_string(folder);
    folder = (folder + 1) % 8;
    for (const auto& [name, bytes] : files) {
      const std::filesystem::path path = dir / name;
      if (!sync) {
        WriteFileBytes(path, bytes.data(), bytes.size());
        continue;
      }
      const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      bool ok =
          fd >= 0 && ::write(fd, bytes.data(), bytes.size()) == static_cast<ssize_t>(bytes.size());
      ok = fd >= 0 && ::fdatasync(fd) == 0 && ok;
      if (fd >= 0) ok = ::close(fd) == 0 && ok;
      if (!ok) throw std::runtime_error(path.string() + ": cannot write");
    }
  }
  state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations() * frame_bytes));
  state.counters["frame_bytes"] = static_cast<double>(frame_bytes);
  state.counters["frames_per_s"] =
      benchmark::Counter(1, benchmark::Counter::kIsIterationInvariantRate);
  std::filesystem::remove_all(root);
}
BENCHMARK(BM_DiskWrite)
    ->Name("BM_Disk/write")
    ->ArgNames({"sync", "binary"})
    ->ArgsProduct({{0, 1}, {0, 1}})
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace cylpose::simulator
