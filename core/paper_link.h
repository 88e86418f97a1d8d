#pragma once
// The paper's link numbers (DESIGN.md section 2) as the one index of everything kept per link:
// the simulator's visibility truth, the estimator's clusters and fitted cylinders, the CSVs'
// columns. The paper's methods fit the painted links: 2 blue (shoulder-lift housing), 3 red
// (upper-arm tube), 5 green (forearm tube).

#include <array>

namespace cylpose {

enum class PaperLink : int {
  kBase = 1,      // grey: base and shoulder-pan housing, joint 1's axis
  kShoulder = 2,  // blue: shoulder-lift housing, joint 2's axis
  kUpperArm = 3,  // red: shoulder -> elbow
  kElbow = 4,     // grey: elbow housing, joint 3's axis
  kForearm = 5,   // green: elbow -> wrist 1
  kWrist1 = 6,    // black: wrist housings, joints 4-6
  kWrist2 = 7,
  kWrist3 = 8,
};
constexpr int kNumPaperLinks = 8;

// Its number, 1-8 (the simulator's pixel labels and the CSV columns use it).
constexpr int Number(PaperLink link) { return static_cast<int>(link); }

// The painted links in the order of their paints: blue, red, green.
constexpr std::array<PaperLink, 3> kPaintedLinks{PaperLink::kShoulder, PaperLink::kUpperArm,
                                                 PaperLink::kForearm};
// The index in kPaintedLinks (0 blue, 1 red, 2 green) of paper link `number`; -1 for a link
// that carries no paint.
constexpr int PaintIndex(int number) {
  for (int c = 0; c < 3; ++c) {
    if (Number(kPaintedLinks[c]) == number) return c;
  }
  return -1;
}

constexpr std::array<PaperLink, kNumPaperLinks> kAllPaperLinks{
    PaperLink::kBase,    PaperLink::kShoulder, PaperLink::kUpperArm, PaperLink::kElbow,
    PaperLink::kForearm, PaperLink::kWrist1,   PaperLink::kWrist2,   PaperLink::kWrist3};

// A value per paper link, indexed by the link itself.
template <typename T>
struct PerPaperLink {
  T& operator[](PaperLink link) { return by_number[Number(link)]; }
  const T& operator[](PaperLink link) const { return by_number[Number(link)]; }

  std::array<T, kNumPaperLinks + 1> by_number{};  // [0]: no link
};

}  // namespace cylpose
