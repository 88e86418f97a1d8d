#pragma once
// What an evaluation run evaluates, as one JSON object: everything that can change an
// errors.csv row. The journal (harness/journal.h) refuses to resume a run of another
// description, `merge` refuses shards of different ones, and summary.json keeps it under "run".

#include <filesystem>
#include <string>
#include <vector>

#include "reports/shard.h"
#include "robots/robot_description.h"
#include "scenarios/scenario.h"

namespace cylpose::harness {

// The resolved scenario (after includes and defaults): name, seed, the first `num_frames`
// postures and their swept joints, every camera's pose, intrinsics, range, quantisation, noise
// and lighting, the scene, the operator's path, the calibration error; the robot's file and
// every mesh it loads, by content (FNV-1a; not by path); the methods; the estimator
// implementation; and the build (BuildId(): shards and resumes must come from one build). Keys
// sorted. The shard is not part of it (shards of one run share it).
std::string RunDescription(const scenarios::Scenario& scenario,
                           const robots::RobotDescription& robot, int num_frames,
                           const std::vector<std::string>& methods, const std::string& impl);

// The journal's fingerprint: the description and the shard.
std::string RunFingerprint(const std::string& description, const reports::Shard& shard);

// A resume's check: when run_json (an unfinished run's .resume/run.json) exists and holds
// another fingerprint, InputError naming it and the first differing key: "an unfinished <what>
// of another run (its K is A, this run's B); <remedy>".
void RefuseAnotherRun(const std::filesystem::path& run_json, const std::string& fingerprint,
                      const std::string& what, const std::string& remedy);

// The code that runs: FNV-1a over the GNU build ids of the executable and of every loaded
// libcylpose library, as 16 hex digits. Any rebuild that changes the code changes it.
std::string BuildId();

}  // namespace cylpose::harness
