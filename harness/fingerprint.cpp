#include "harness/fingerprint.h"

#include <elf.h>
#include <link.h>

#include <cstdint>
#include <cstdio>
#include <cstring>

#include <nlohmann/json.hpp>

#include "core/error.h"
#include "core/files.h"
#include "reports/run_identity.h"

namespace cylpose::harness {
namespace {
using nlohmann::json;

struct Fnv1a {
  std::uint64_t hash{1469598103934665603ULL};
  void Add(const void* data, size_t size) {
    const auto* bytes = static_cast<const unsigned char*>(data);
    for (size_t i = 0; i < size; ++i) hash = (hash ^ bytes[i]) * 1099511628211ULL;
  }
  std::string Hex() const {
    char text[17];
    std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(hash));
    return text;
  }
};

json Matrix(const Eigen::Isometry3d& X) {
  json out = json::array();
  for (int i = 0; i < 16; ++i) out.push_back(X.matrix()(i / 4, i % 4));
  return out;
}

json Vector(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

json Noise(const simulator::NoiseOptions& n) {
  json out = {{"axial", simulator::ToString(n.axial)},
              {"axial_scale", n.axial_scale},
              {"lateral", n.lateral},
              {"flying_pixels", n.flying_pixels},
              {"flying_edge_m", n.flying_edge_m},
              {"flying_probability", n.flying_probability},
              {"dropouts", n.dropouts},
              {"amplitude_threshold", n.amplitude_threshold},
              {"amplitude_noise", n.amplitude_noise},
              {"colour_sigma", n.colour_sigma},
              {"quantise", n.quantise}};
  // Only when on: the runs of every scenario without it keep their fingerprints.
  if (n.multipath) {
    out["multipath"] = true;
    out["multipath_scale"] = n.multipath_scale;
  }
  return out;
}

json Colour(const simulator::ColourOptions& c) {
  return {{"registration", c.registration},
          {"baseline_m", c.baseline_m},
          {"registration_error_px", c.registration_error_px},
          {"specular", c.specular},
          {"specular_reflectance", c.specular_reflectance},
          {"shininess", c.shininess},
          {"shadows", c.shadows},
          {"exposure", c.exposure},
          {"exposure_sigma", c.exposure_sigma},
          {"white_balance_sigma", c.white_balance_sigma},
          {"paint_variation", c.paint_variation},
          {"paint_sigma", c.paint_sigma},
          {"paint_scale_m", c.paint_scale_m}};
}

json Sensor(const simulator::SensorModel& s) {
  const CameraIntrinsics& k = s.intrinsics;
  json out = {{"name", s.name},
              {"intrinsics",
               {{"width_px", k.width_px},
                {"height_px", k.height_px},
                {"fx_px", k.fx_px},
                {"fy_px", k.fy_px},
                {"cx_px", k.cx_px},
                {"cy_px", k.cy_px},
                {"distortion", k.distortion}}},
              {"min_range_m", s.min_range_m},
              {"max_range_m", s.max_range_m},
              {"quantisation", static_cast<int>(s.quantisation)},
              {"disparity_baseline_m", s.disparity_baseline_m},
              {"disparity_step_px", s.disparity_step_px},
              {"noise", Noise(s.noise)},
              {"light_direction_B", Vector(s.light_direction_B)},
              {"ambient", s.ambient},
              {"diffuse", s.diffuse}};
  // Only with an artefact on: the runs of every scenario without one keep their fingerprints.
  if (s.colour.Any()) out["colour"] = Colour(s.colour);
  return out;
}

// The robot's URDF and the meshes it loads, by content only: the same files in another folder
// (another checkout, another machine of a sharded run) are the same robot.
json Robot(const scenarios::Scenario& scenario, const robots::RobotDescription& robot) {
  Fnv1a hash;
  const std::string urdf = ReadFileBytes(scenario.robot_urdf);
  hash.Add(urdf.data(), urdf.size());
  int meshes = 0;
  for (const robots::Link& link : robot.links) {
    for (const robots::Visual& v : link.visuals) {
      if (v.type != robots::ShapeType::kMesh) continue;
      const std::string bytes = ReadFileBytes(v.mesh_path);
      const std::uint64_t size = bytes.size();
      hash.Add(&size, sizeof size);
      hash.Add(bytes.data(), bytes.size());
      ++meshes;
    }
  }
  return {{"meshes", meshes}, {"fnv1a", hash.Hex()}};
}

int BuildIdNote(dl_phdr_info* info, size_t, void* data) {
  auto* state = static_cast<std::pair<Fnv1a, bool>*>(data);
  const bool main_program = !state->second;
  state->second = true;
  const char* name = info->dlpi_name ? info->dlpi_name : "";
  if (!main_program && std::strstr(name, "libcylpose") == nullptr) return 0;
  // Not pcl_reference's module of PCL's stages (estimator/internal/pcl_module.h): it is open
  // only once a process has run that implementation, which the run's description names anyway,
  // and a process that has opened it may go on to a fast run.
  if (std::strstr(name, "libcylpose_pcl_stages") != nullptr) return 0;
  for (int i = 0; i < info->dlpi_phnum; ++i) {
    const ElfW(Phdr)& ph = info->dlpi_phdr[i];
    if (ph.p_type != PT_NOTE) continue;
    const char* p = reinterpret_cast<const char*>(info->dlpi_addr + ph.p_vaddr);
    const char* end = p + ph.p_memsz;
    while (p + sizeof(ElfW(Nhdr)) <= end) {
      const auto* note = reinterpret_cast<const ElfW(Nhdr)*>(p);
      const char* note_name = p + sizeof(ElfW(Nhdr));
      const char* desc = note_name + ((note->n_namesz + 3) & ~3u);
      if (note->n_type == NT_GNU_BUILD_ID && note->n_namesz == 4 &&
          std::memcmp(note_name, "GNU", 4) == 0) {
        state->first.Add(desc, note->n_descsz);
      }
      p = desc + ((note->n_descsz + 3) & ~3u);
    }
  }
  return 0;
}

}  // namespace

std::string BuildId() {
  std::pair<Fnv1a, bool> state;
  dl_iterate_phdr(BuildIdNote, &state);
  return state.first.Hex();
}

std::string RunDescription(const scenarios::Scenario& scenario,
                           const robots::RobotDescription& robot, int num_frames,
                           const std::vector<std::string>& methods, const std::string& impl) {
  Fnv1a postures;
  for (int f = 0; f < num_frames; ++f) {
    const Eigen::VectorXd& q = scenario.postures_rad[f];
    postures.Add(q.data(), q.size() * sizeof(double));
    postures.Add(&scenario.swept_joint[f], sizeof(int));
  }
  json cameras = json::array();
  for (const simulator::RigCamera& c : scenario.rig.cameras) {
    cameras.push_back({{"name", c.name}, {"X_BC", Matrix(c.X_BC)}, {"sensor", Sensor(c.sensor)}});
  }
  json path = json::array();
  for (const Eigen::Isometry3d& X : scenario.operator_spec.path) path.push_back(Matrix(X));
  const simulator::SceneOptions& scene = scenario.scene;
  json j;
  j["scenario"] = scenario.name;
  j["seed"] = scenario.seed;
  j["frames"] = num_frames;
  j["postures_fnv1a"] = postures.Hex();
  j["robot"] = Robot(scenario, robot);
  j["rig"] = {{"cameras", cameras}};
  j["scene"] = {{"floor", scene.floor},
                {"floor_z_m", scene.floor_z_m},
                {"floor_rgb", Vector(scene.floor_rgb)},
                {"cylinder_segments", scene.cylinder_segments},
                {"occluder_geometry", "exact"},
                {"robot_primitives", scene.exact_primitives ? "exact" : "tessellated"},
                {"operator",
                 {{"enabled", scenario.operator_spec.enabled},
                  {"height_m", scenario.operator_spec.height_m},
                  {"path", path}}}};
  json occluders = json::array();
  for (const simulator::Occluder& o : scenario.fixed_occluders) {
    occluders.push_back({{"shape", static_cast<int>(o.shape)},
                         {"box_size_m", Vector(o.box_size_m)},
                         {"radius_m", o.radius_m},
                         {"length_m", o.length_m},
                         {"X_BO", Matrix(o.X_BO)},
                         {"rgb", Vector(o.rgb)}});
  }
  j["scene"]["occluders"] = occluders;
  json targets = json::array();
  for (const scenarios::Scenario::Occlusion& o : scenario.occlusion) {
    const simulator::OcclusionTarget& t = o.target;
    json kinds = json::array();
    for (simulator::OccluderKind k : t.kinds) kinds.push_back(simulator::OccluderKindName(k));
    targets.push_back({{"link", Number(t.link)},
                       {simulator::MeasureName(t.measure), {t.lo, t.hi}},
                       {"occluders", kinds},
                       {"confusers", t.confusers},
                       {"seed", t.seed},
                       {"max_tries", t.max_tries},
                       {"unreachable", t.next_when_unreachable ? "next" : "error"}});
  }
  j["occlusion"] = targets;
  j["calibration_error"] = {{"rotation_deg", scenario.calibration_error.rotation_deg},
                            {"translation_m", scenario.calibration_error.translation_m}};
  j["calibration_uncertainty"] = {{"rotation_deg", scenario.calibration_uncertainty.rotation_deg},
                                  {"translation_m", scenario.calibration_uncertainty.translation_m},
                                  {"refine", scenario.calibration_uncertainty.refine}};
  j["methods"] = methods;
  j["implementation"] = impl;
  j["build"] = BuildId();
  return j.dump();
}

std::string RunFingerprint(const std::string& description, const reports::Shard& shard) {
  json j = json::parse(description);
  j["shard"] = std::to_string(shard.index) + "/" + std::to_string(shard.count);
  return j.dump();
}

void RefuseAnotherRun(const std::filesystem::path& run_json, const std::string& fingerprint,
                      const std::string& what, const std::string& remedy) {
  std::error_code error;
  if (!std::filesystem::exists(run_json, error)) return;
  const std::string old = ReadFileBytes(run_json);
  const reports::JsonDifference d =
      reports::FirstJsonDifference(old.substr(0, old.find('\n')), fingerprint);
  if (!d.differs) return;
  throw InputError(run_json.string(), "",
                   "an unfinished " + what + " of another run (its " +
                       (d.path.empty() ? "run.json" : d.path) + " is " + d.here + ", this run's " +
                       d.there + "); " + remedy);
}

}  // namespace cylpose::harness
