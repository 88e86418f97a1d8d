#pragma once
// The shipped UR5 in the paper's two-camera rig, for the tests that render frames (they link the
// simulator; tests/support/ur5.h stays free of it).

#include <cstdint>

#include "simulator/simulator.h"
#include "tests/support/ur5.h"

namespace cylpose::testing {

// Kinect v2 with its full noise, or with every part of it off; two threads per frame.
inline simulator::Simulator PaperRigSimulator(bool noise, std::uint64_t seed) {
  simulator::SensorModel sensor = simulator::KinectV2Sensor();
  if (!noise) sensor.noise = simulator::NoiseOptions::None();
  simulator::SimulatorOptions options;
  options.seed = seed;
  options.threads = 2;
  return simulator::Simulator(Ur5(), simulator::PaperRig(sensor), options);
}

}  // namespace cylpose::testing
