#pragma once
// Angles are radians inside cylpose and degrees at its interfaces (files, command line, reports).

namespace cylpose {

inline constexpr double kPi = 3.14159265358979323846;

constexpr double DegToRad(double deg) { return deg * (kPi / 180.0); }
constexpr double RadToDeg(double rad) { return rad * (180.0 / kPi); }

}  // namespace cylpose
