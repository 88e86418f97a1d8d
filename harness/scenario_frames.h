#pragma once
// What a scenario asks of the simulator, and what it renders: the simulator's options, the frames
// a --frames limit leaves, and a rendered frame's true angles as errors.csv and the overlay give
// them.

#include "core/joint_estimate.h"
#include "scenarios/scenario.h"
#include "simulator/simulator.h"

namespace cylpose::harness {

// The scenario's scene, calibration error and seed, on `threads` threads (InputError naming
// --threads below 1).
simulator::SimulatorOptions SimulatorOptionsFor(const scenarios::Scenario& scenario, int threads);

// The scenario's frame count, or its first `max_frames` when max_frames > 0.
int FramesToRun(const scenarios::Scenario& scenario, int max_frames);

// A rendered frame's true q1-q6 in degrees (NaN beyond the robot's joints).
JointDeg TruthDeg(const simulator::RenderedFrame& frame);

}  // namespace cylpose::harness
