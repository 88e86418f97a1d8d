#include "scenarios/scenario.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <set>

#include <yaml-cpp/yaml.h>

#include "core/error.h"
#include "core/units.h"
#include "estimator/estimator.h"
#include "robots/urdf.h"

namespace cylpose::scenarios {
namespace fs = std::filesystem;
namespace {

constexpr int kMaxIncludeDepth = 8;
constexpr int kMaxFrames = 10'000'000;

// Reads one file's nodes; every error names the file and the node's line.
class Reader {
 public:
  explicit Reader(fs::path file) : file_(std::move(file)) {}

  // "file:line" of a node, the file alone for a node that is not there: the source of an
  // InputError, for the checks of other folders (sensor names, rigid transforms, methods).
  std::string Where(const YAML::Node& node) const {
    const int line = node.IsDefined() ? node.Mark().line + 1 : 0;
    return file_.string() + (line > 0 ? ":" + std::to_string(line) : "");
  }

  [[noreturn]] void Fail(const YAML::Node& node, const std::string& field,
                         const std::string& what) const {
    throw InputError(Where(node), field, what);
  }

  void RequireMap(const YAML::Node& node, const std::string& field,
                  const std::set<std::string>& allowed) const {
    if (!node.IsMap()) Fail(node, field, "must be a map");
    for (const auto& kv : node) {
      if (!kv.first.IsScalar()) Fail(kv.first, field, "keys must be plain names");
      const std::string key = kv.first.as<std::string>();
      if (!allowed.count(key)) {
        std::string list;
        for (const std::string& a : allowed) list += (list.empty() ? "" : ", ") + a;
        Fail(kv.first, Join(field, key), "unknown key (expected one of: " + list + ")");
      }
    }
  }

  static std::string Join(const std::string& field, const std::string& key) {
    return field.empty() ? key : field + "." + key;
  }

  double Number(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar()) Fail(node, field, "must be a number");
    double value;
    try {
      value = node.as<double>();
    } catch (const YAML::Exception&) {
      Fail(node, field, "must be a number, got '" + node.Scalar() + "'");
    }
    if (!std::isfinite(value)) Fail(node, field, "must be finite");
    return value;
  }

  double Positive(const YAML::Node& node, const std::string& field) const {
    const double v = Number(node, field);
    if (!(v > 0)) Fail(node, field, "must be > 0");
    return v;
  }

  long long Integer(const YAML::Node& node, const std::string& field, long long lo,
                    long long hi) const {
    if (!node.IsScalar()) Fail(node, field, "must be a whole number");
    long long value;
    try {
      value = node.as<long long>();
    } catch (const YAML::Exception&) {
      Fail(node, field, "must be a whole number, got '" + node.Scalar() + "'");
    }
    if (value < lo || value > hi) {
      Fail(node, field, "must be " + std::to_string(lo) + " to " + std::to_string(hi));
    }
    return value;
  }

  bool Bool(const YAML::Node& node, const std::string& field) const {
    try {
      if (node.IsScalar()) return node.as<bool>();
    } catch (const YAML::Exception&) {
    }
    Fail(node, field, "must be true or false");
  }

  std::string String(const YAML::Node& node, const std::string& field) const {
    if (!node.IsScalar() || node.Scalar().empty()) Fail(node, field, "must be a non-empty string");
    return node.Scalar();
  }

  std::vector<double> Numbers(const YAML::Node& node, const std::string& field, size_t n) const {
    if (!node.IsSequence() || node.size() != n) {
      Fail(node, field, "must be a list of " + std::to_string(n) + " numbers");
    }
    std::vector<double> out;
    for (size_t i = 0; i < n; ++i)
      out.push_back(Number(node[i], field + "[" + std::to_string(i) + "]"));
    return out;
  }

  Eigen::Vector3d Vec3(const YAML::Node& node, const std::string& field) const {
    const std::vector<double> v = Numbers(node, field, 3);
    return {v[0], v[1], v[2]};
  }

 private:
  fs::path file_;
};

void ApplyNoise(const Reader& r, const YAML::Node& node, simulator::NoiseOptions* n) {
  r.RequireMap(node, "rig.noise",
               {"axial", "axial_scale", "lateral", "flying_pixels", "flying_edge_m",
                "flying_probability", "dropouts", "amplitude_threshold", "amplitude_noise",
                "colour_sigma", "quantise", "multipath", "multipath_scale"});
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>(), field = "rig.noise." + key;
    const YAML::Node& v = kv.second;
    if (key == "axial")
      n->axial = simulator::ParseAxialNoise(r.String(v, field), r.Where(v), field);
    if (key == "axial_scale") n->axial_scale = r.Number(v, field);
    if (key == "lateral") n->lateral = r.Bool(v, field);
    if (key == "flying_pixels") n->flying_pixels = r.Bool(v, field);
    if (key == "flying_edge_m") n->flying_edge_m = r.Number(v, field);
    if (key == "flying_probability") n->flying_probability = r.Number(v, field);
    if (key == "dropouts") n->dropouts = r.Bool(v, field);
    if (key == "amplitude_threshold") n->amplitude_threshold = r.Number(v, field);
    if (key == "amplitude_noise") n->amplitude_noise = r.Number(v, field);
    if (key == "colour_sigma") n->colour_sigma = r.Number(v, field);
    if (key == "quantise") n->quantise = r.Bool(v, field);
    if (key == "multipath") n->multipath = r.Bool(v, field);
    if (key == "multipath_scale") n->multipath_scale = r.Number(v, field);
  }
  try {
    n->Validate("rig.noise");
  } catch (const InputError& e) {
    r.Fail(node, "rig.noise." + e.field(), e.problem());
  }
}

void ApplyColour(const Reader& r, const YAML::Node& node, simulator::ColourOptions* c) {
  r.RequireMap(node, "rig.colour",
               {"registration", "baseline_m", "registration_error_px", "specular",
                "specular_reflectance", "shininess", "shadows", "exposure", "exposure_sigma",
                "white_balance_sigma", "paint_variation", "paint_sigma", "paint_scale_m"});
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>(), field = "rig.colour." + key;
    const YAML::Node& v = kv.second;
    if (key == "registration") c->registration = r.Bool(v, field);
    if (key == "baseline_m") c->baseline_m = r.Number(v, field);
    if (key == "registration_error_px") c->registration_error_px = r.Number(v, field);
    if (key == "specular") c->specular = r.Bool(v, field);
    if (key == "specular_reflectance") c->specular_reflectance = r.Number(v, field);
    if (key == "shininess") c->shininess = r.Number(v, field);
    if (key == "shadows") c->shadows = r.Bool(v, field);
    if (key == "exposure") c->exposure = r.Bool(v, field);
    if (key == "exposure_sigma") c->exposure_sigma = r.Number(v, field);
    if (key == "white_balance_sigma") c->white_balance_sigma = r.Number(v, field);
    if (key == "paint_variation") c->paint_variation = r.Bool(v, field);
    if (key == "paint_sigma") c->paint_sigma = r.Number(v, field);
    if (key == "paint_scale_m") c->paint_scale_m = r.Number(v, field);
  }
  try {
    c->Validate("rig.colour");
  } catch (const InputError& e) {
    r.Fail(node, "rig.colour." + e.field(), e.problem());
  }
}

void ApplyRig(const Reader& r, const YAML::Node& node, Scenario* s) {
  r.RequireMap(node, "rig", {"sensor", "preset", "cameras", "noise", "colour"});
  simulator::SensorModel sensor =
      s->rig.cameras.empty() ? simulator::KinectV2Sensor() : s->rig.cameras.front().sensor;
  if (node["sensor"]) {
    const YAML::Node& v = node["sensor"];
    sensor = simulator::SensorByName(r.String(v, "rig.sensor"), r.Where(v), "rig.sensor");
    for (auto& c : s->rig.cameras) c.sensor = sensor;
  }
  if (node["preset"] && node["cameras"]) r.Fail(node, "rig", "give preset or cameras, not both");
  if (node["preset"]) {
    const YAML::Node& v = node["preset"];
    if (r.String(v, "rig.preset") != "paper") r.Fail(v, "rig.preset", "unknown preset (paper)");
    s->rig = simulator::PaperRig(sensor);
  }
  if (node["cameras"]) {
    const YAML::Node& list = node["cameras"];
    if (!list.IsSequence() || list.size() == 0)
      r.Fail(list, "rig.cameras", "must be a non-empty list");
    s->rig.cameras.clear();
    for (size_t i = 0; i < list.size(); ++i) {
      const std::string field = "rig.cameras[" + std::to_string(i) + "]";
      const YAML::Node& c = list[i];
      r.RequireMap(c, field,
                   {"name", "position_m", "look_at_m", "X_BC", "fx_px", "fy_px", "cx_px", "cy_px",
                    "width_px", "height_px"});
      simulator::RigCamera camera;
      camera.sensor = sensor;
      camera.name = r.String(c["name"], field + ".name");
      if (c["X_BC"] && (c["position_m"] || c["look_at_m"])) {
        r.Fail(c, field, "give X_BC or position_m and look_at_m, not both");
      }
      if (c["X_BC"]) {
        const std::vector<double> v = r.Numbers(c["X_BC"], field + ".X_BC", 16);
        Eigen::Matrix4d M;
        for (int j = 0; j < 16; ++j) M(j / 4, j % 4) = v[j];
        CheckRigidTransform(M, r.Where(c["X_BC"]), field + ".X_BC");
        camera.X_BC.matrix() = M;
      } else {
        if (!c["position_m"] || !c["look_at_m"])
          r.Fail(c, field, "needs X_BC, or position_m and look_at_m");
        const Eigen::Vector3d p = r.Vec3(c["position_m"], field + ".position_m");
        const Eigen::Vector3d t = r.Vec3(c["look_at_m"], field + ".look_at_m");
        if ((t - p).norm() < 1e-6)
          r.Fail(c["look_at_m"], field + ".look_at_m", "must differ from position_m");
        camera.X_BC = simulator::LookAt(p, t);
      }
      CameraIntrinsics& k = camera.sensor.intrinsics;
      if (c["width_px"])
        k.width_px = static_cast<int>(r.Integer(c["width_px"], field + ".width_px", 1, 16384));
      if (c["height_px"])
        k.height_px = static_cast<int>(r.Integer(c["height_px"], field + ".height_px", 1, 16384));
      if (c["fx_px"]) k.fx_px = r.Positive(c["fx_px"], field + ".fx_px");
      if (c["fy_px"]) k.fy_px = r.Positive(c["fy_px"], field + ".fy_px");
      if (c["cx_px"]) k.cx_px = r.Number(c["cx_px"], field + ".cx_px");
      if (c["cy_px"]) k.cy_px = r.Number(c["cy_px"], field + ".cy_px");
      s->rig.cameras.push_back(camera);
    }
  }
  if (node["noise"]) {
    for (auto& c : s->rig.cameras) ApplyNoise(r, node["noise"], &c.sensor.noise);
  }
  if (node["colour"]) {
    for (auto& c : s->rig.cameras) ApplyColour(r, node["colour"], &c.sensor.colour);
  }
}

Eigen::Vector3d Rgb(const Reader& r, const YAML::Node& node, const std::string& field) {
  const Eigen::Vector3d rgb = r.Vec3(node, field);
  if ((rgb.array() < 0).any() || (rgb.array() > 1).any()) r.Fail(node, field, "must be in [0, 1]");
  return rgb;
}

// One of scene.occluders.
std::vector<simulator::Occluder> ReadOccluder(const Reader& r, const YAML::Node& node,
                                              const std::string& field) {
  if (!node.IsMap() || !node["kind"]) r.Fail(node, field, "needs a kind");
  const std::string kind = r.String(node["kind"], field + ".kind");
  std::set<std::string> keys = {"kind", "position_m", "yaw_deg", "rgb"};
  if (kind == "box") keys.insert("size_m");
  if (kind == "cylinder") keys.insert({"radius_m", "height_m"});
  if (kind == "person") keys.insert("height_m");
  if (kind == "table") keys.insert({"size_m", "height_m"});
  if (keys.size() == 4)
    r.Fail(node["kind"], field + ".kind", "must be box, cylinder, person or table");
  r.RequireMap(node, field, keys);
  auto need = [&](const char* key) -> const YAML::Node {
    if (!node[key]) r.Fail(node, field + "." + key, "is missing");
    return node[key];
  };
  const Eigen::Vector3d at = r.Vec3(need("position_m"), field + ".position_m");
  const double yaw = node["yaw_deg"] ? DegToRad(r.Number(node["yaw_deg"], field + ".yaw_deg")) : 0;
  const Eigen::Isometry3d X_BF = simulator::FeetFrame(at.x(), at.y(), at.z(), yaw);
  const Eigen::Vector3d rgb =
      node["rgb"] ? Rgb(r, node["rgb"], field + ".rgb") : Eigen::Vector3d(0.45, 0.42, 0.38);
  std::vector<simulator::Occluder> out;
  if (kind == "box") {
    out.push_back(simulator::Upright(simulator::OccluderShape::kBox, at, yaw,
                                     r.Vec3(need("size_m"), field + ".size_m"), rgb));
  } else if (kind == "cylinder") {
    const double radius = r.Positive(need("radius_m"), field + ".radius_m");
    const double height = r.Positive(need("height_m"), field + ".height_m");
    out.push_back(simulator::Upright(simulator::OccluderShape::kCylinder, at, yaw,
                                     Eigen::Vector3d(2 * radius, 2 * radius, height), rgb));
  } else if (kind == "person") {
    const double h = node["height_m"] ? r.Positive(node["height_m"], field + ".height_m") : 1.75;
    if (h > 3) r.Fail(node["height_m"], field + ".height_m", "must be <= 3");
    out = simulator::HumanOperator(X_BF, h, rgb);
  } else {
    const std::vector<double> size = r.Numbers(need("size_m"), field + ".size_m", 2);
    const double h = r.Positive(need("height_m"), field + ".height_m");
    if (!(size[0] > 0.1 && size[1] > 0.1))
      r.Fail(node["size_m"], field + ".size_m", "must be > 0.1");
    out = simulator::Table(X_BF, Eigen::Vector2d(size[0], size[1]), h, rgb);
  }
  for (const simulator::Occluder& o : out) {
    try {
      o.Validate(r.Where(node));
    } catch (const InputError& e) {
      r.Fail(node, field + "." + e.field(), e.problem());
    }
  }
  return out;
}

void ApplyScene(const Reader& r, const YAML::Node& node, Scenario* s) {
  r.RequireMap(node, "scene", {"floor", "floor_z_m", "operator", "occluders"});
  if (node["occluders"]) {
    const YAML::Node& list = node["occluders"];
    if (!list.IsSequence()) r.Fail(list, "scene.occluders", "must be a list");
    s->fixed_occluders.clear();
    for (size_t i = 0; i < list.size(); ++i) {
      const auto parts = ReadOccluder(r, list[i], "scene.occluders[" + std::to_string(i) + "]");
      s->fixed_occluders.insert(s->fixed_occluders.end(), parts.begin(), parts.end());
    }
  }
  if (node["floor"]) s->scene.floor = r.Bool(node["floor"], "scene.floor");
  if (node["floor_z_m"]) s->scene.floor_z_m = r.Number(node["floor_z_m"], "scene.floor_z_m");
  if (node["operator"]) {
    const YAML::Node& o = node["operator"];
    r.RequireMap(o, "scene.operator", {"height_m", "path"});
    s->operator_spec.enabled = true;
    if (o["height_m"]) {
      s->operator_spec.height_m = r.Positive(o["height_m"], "scene.operator.height_m");
      if (s->operator_spec.height_m > 3)
        r.Fail(o["height_m"], "scene.operator.height_m", "must be <= 3");
    }
    const YAML::Node& path = o["path"];
    if (!path || !path.IsSequence() || path.size() == 0) {
      r.Fail(path ? path : o, "scene.operator.path",
             "needs a list of [x_m, y_m, yaw_deg] waypoints");
    }
    s->operator_spec.path.clear();
    for (size_t i = 0; i < path.size(); ++i) {
      const Eigen::Vector3d xy_yaw =
          r.Vec3(path[i], "scene.operator.path[" + std::to_string(i) + "]");
      s->operator_spec.path.push_back(
          simulator::FeetFrame(xy_yaw.x(), xy_yaw.y(), s->scene.floor_z_m, DegToRad(xy_yaw.z())));
    }
  }
}

// occlusion: one target or a list of them.
void ReadOcclusion(const Reader& r, const YAML::Node& node, Scenario* s) {
  s->occlusion.clear();
  const bool list = node.IsSequence();
  if (list && node.size() == 0) r.Fail(node, "occlusion", "must be a target or a non-empty list");
  for (size_t i = 0; i < (list ? node.size() : 1); ++i) {
    const YAML::Node& n = list ? node[i] : node;
    const std::string field = list ? "occlusion[" + std::to_string(i) + "]" : "occlusion";
    r.RequireMap(n, field,
                 {"link", "visible_fraction", "occluded_fraction", "occluders", "confusers", "seed",
                  "max_tries", "unreachable"});
    Scenario::Occlusion o;
    o.where = r.Where(n);
    o.field = field;
    simulator::OcclusionTarget& t = o.target;
    if (!n["link"]) r.Fail(n, field + ".link", "is missing");
    t.link = static_cast<PaperLink>(r.Integer(n["link"], field + ".link", 1, kNumPaperLinks));
    if (static_cast<bool>(n["visible_fraction"]) == static_cast<bool>(n["occluded_fraction"])) {
      r.Fail(n, field, "needs exactly one of visible_fraction, occluded_fraction");
    }
    const bool visible = static_cast<bool>(n["visible_fraction"]);
    const std::string band_field = field + (visible ? ".visible_fraction" : ".occluded_fraction");
    const YAML::Node& band = n[visible ? "visible_fraction" : "occluded_fraction"];
    const std::vector<double> b = r.Numbers(band, band_field, 2);
    if (!(b[0] >= 0 && b[0] <= b[1] && b[1] <= 1)) {
      r.Fail(band, band_field, "must be [lo, hi] with 0 <= lo <= hi <= 1");
    }
    t.measure = visible ? simulator::OcclusionTarget::Measure::kVisibleFraction
                        : simulator::OcclusionTarget::Measure::kOccludedFraction;
    t.lo = b[0];
    t.hi = b[1];
    if (n["occluders"]) {
      const YAML::Node& kinds = n["occluders"];
      if (!kinds.IsSequence() || kinds.size() == 0) {
        r.Fail(kinds, field + ".occluders", "must be a non-empty list");
      }
      t.kinds.clear();
      for (size_t k = 0; k < kinds.size(); ++k) {
        const std::string kf = field + ".occluders[" + std::to_string(k) + "]";
        simulator::OccluderKind kind;
        if (!simulator::ParseOccluderKind(r.String(kinds[k], kf), &kind)) {
          r.Fail(kinds[k], kf, "must be box, cylinder, person, table or arm");
        }
        t.kinds.push_back(kind);
      }
    }
    if (n["confusers"]) {
      t.confusers = r.Number(n["confusers"], field + ".confusers");
      if (!(t.confusers >= 0 && t.confusers <= 1))
        r.Fail(n["confusers"], field + ".confusers", "must be a chance in [0, 1]");
    }
    t.seed = n["seed"]
                 ? static_cast<std::uint64_t>(r.Integer(n["seed"], field + ".seed", 0, 1LL << 62))
                 : s->seed + 7919 * (i + 1);
    if (n["max_tries"])
      t.max_tries = static_cast<int>(r.Integer(n["max_tries"], field + ".max_tries", 1, 1000000));
    if (n["unreachable"]) {
      const std::string u = r.String(n["unreachable"], field + ".unreachable");
      if (u != "error" && u != "next")
        r.Fail(n["unreachable"], field + ".unreachable", "must be error or next");
      t.next_when_unreachable = u == "next";
    }
    s->occlusion.push_back(o);
  }
}

// The postures in order, and for each the joint (1-6) its sweep moves, 0 outside sweeps.
void ReadPostures(const Reader& r, const YAML::Node& node, Scenario* s) {
  if (!node.IsSequence() || node.size() == 0) r.Fail(node, "postures", "must be a non-empty list");
  std::vector<Eigen::VectorXd>& out = s->postures_rad;
  std::vector<int>& swept = s->swept_joint;
  out.clear();
  swept.clear();
  auto six = [&](const YAML::Node& n, const std::string& field) {
    const std::vector<double> v = r.Numbers(n, field, 6);
    Eigen::VectorXd q(6);
    for (int j = 0; j < 6; ++j) q[j] = DegToRad(v[j]);
    return q;
  };
  for (size_t i = 0; i < node.size(); ++i) {
    const std::string field = "postures[" + std::to_string(i) + "]";
    const YAML::Node& p = node[i];
    r.RequireMap(p, field, {"sweep", "random", "list"});
    if (p.size() != 1) r.Fail(p, field, "needs exactly one of sweep, random, list");
    if (p["sweep"]) {
      const YAML::Node& w = p["sweep"];
      const std::string f = field + ".sweep";
      r.RequireMap(w, f, {"joint", "from_deg", "to_deg", "step_deg", "rest_deg"});
      for (const char* key : {"joint", "from_deg", "to_deg", "step_deg"}) {
        if (!w[key]) r.Fail(w, f + "." + key, "missing");
      }
      const int joint = static_cast<int>(r.Integer(w["joint"], f + ".joint", 1, 6));
      const double from = r.Number(w["from_deg"], f + ".from_deg");
      const double to = r.Number(w["to_deg"], f + ".to_deg");
      const double step = r.Positive(w["step_deg"], f + ".step_deg");
      Eigen::VectorXd rest = Eigen::VectorXd::Zero(6);
      rest << 0, DegToRad(-90), 0, DegToRad(-90), 0, 0;
      if (w["rest_deg"]) rest = six(w["rest_deg"], f + ".rest_deg");
      const double count = std::floor(std::abs(to - from) / step + 1e-9) + 1;
      if (count > kMaxFrames) r.Fail(w, f, "more than 10,000,000 postures");
      const double sign = to >= from ? 1 : -1;
      for (int k = 0; k < static_cast<int>(count); ++k) {
        Eigen::VectorXd q = rest;
        q[joint - 1] = DegToRad(from + sign * k * step);
        out.push_back(q);
        swept.push_back(joint);
      }
    } else if (p["random"]) {
      const YAML::Node& w = p["random"];
      const std::string f = field + ".random";
      r.RequireMap(w, f, {"count", "seed", "min_deg", "max_deg"});
      if (!w["count"] || !w["min_deg"] || !w["max_deg"])
        r.Fail(w, f, "needs count, min_deg, max_deg");
      const long long count = r.Integer(w["count"], f + ".count", 1, kMaxFrames);
      const auto seed = static_cast<std::uint64_t>(
          w["seed"] ? r.Integer(w["seed"], f + ".seed", 0, 1LL << 62) : 0);
      const Eigen::VectorXd lo = six(w["min_deg"], f + ".min_deg"),
                            hi = six(w["max_deg"], f + ".max_deg");
      for (int j = 0; j < 6; ++j) {
        if (lo[j] > hi[j])
          r.Fail(w["max_deg"], f + ".max_deg", "must be >= min_deg on every joint");
      }
      std::mt19937_64 rng(seed);
      for (long long k = 0; k < count; ++k) {
        Eigen::VectorXd q(6);
        for (int j = 0; j < 6; ++j)
          q[j] = std::uniform_real_distribution<double>(lo[j], hi[j])(rng);
        out.push_back(q);
      }
    } else {
      const YAML::Node& list = p["list"];
      if (!list.IsSequence() || list.size() == 0)
        r.Fail(list, field + ".list", "must be a non-empty list");
      for (size_t k = 0; k < list.size(); ++k) {
        out.push_back(six(list[k], field + ".list[" + std::to_string(k) + "]"));
      }
    }
    if (out.size() > static_cast<size_t>(kMaxFrames))
      r.Fail(p, field, "more than 10,000,000 postures");
    swept.resize(out.size(), 0);
  }
}

// Gates with, for each, where it was read ("file:line"), to name it once the methods are known.
struct ReadGate {
  reports::Gate gate;
  std::string where;
};

std::vector<ReadGate> ReadGates(const Reader& r, const YAML::Node& node) {
  if (!node.IsSequence()) r.Fail(node, "gates", "must be a list");
  std::vector<ReadGate> gates;
  for (size_t i = 0; i < node.size(); ++i) {
    const std::string field = "gates[" + std::to_string(i) + "]";
    const YAML::Node& g = node[i];
    r.RequireMap(g, field, {"name", "method", "metric", "op", "threshold", "speedup_vs"});
    for (const char* key : {"name", "method", "metric", "op", "threshold"}) {
      if (!g[key]) r.Fail(g, field + "." + key, "missing");
    }
    reports::Gate gate;
    gate.name = r.String(g["name"], field + ".name");
    gate.method = r.String(g["method"], field + ".method");
    const estimator::Method method =
        estimator::ParseMethodSpec(gate.method, r.Where(g["method"]), field + ".method").method;
    gate.metric = r.String(g["metric"], field + ".metric");
    if (!reports::IsMetric(gate.metric, estimator::NumJoints(method))) {
      r.Fail(g["metric"], field + ".metric",
             "unknown metric '" + gate.metric + "' for " + gate.method + " (" +
                 reports::MetricsHelp() + ")");
    }
    if (g["speedup_vs"]) {
      gate.speedup_vs = r.String(g["speedup_vs"], field + ".speedup_vs");
      estimator::ParseMethodSpec(gate.speedup_vs, r.Where(g["speedup_vs"]), field + ".speedup_vs");
    }
    if (const std::string problem = reports::SpeedupProblem(gate); !problem.empty()) {
      r.Fail(g, field + ".speedup_vs", problem);
    }
    gate.op = r.String(g["op"], field + ".op");
    if (!reports::IsGateOp(gate.op)) {
      r.Fail(g["op"], field + ".op", "must be <=, <, >= or >");
    }
    gate.threshold = r.Number(g["threshold"], field + ".threshold");
    gates.push_back({gate, r.Where(g)});
  }
  return gates;
}

void ApplyFile(const fs::path& path, int depth, Scenario* s, std::vector<ReadGate>* gates) {
  if (depth > kMaxIncludeDepth)
    throw InputError(path.string(), "include", "nested too deeply (a cycle?)");
  std::error_code error;
  if (!fs::is_regular_file(path, error)) throw InputError(path.string(), "", "file not found");
  YAML::Node root;
  try {
    root = YAML::LoadFile(path.string());
  } catch (const YAML::Exception& e) {
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1), "",
                     "not valid YAML: " + e.msg);
  }
  const Reader r(path);
  r.RequireMap(root, "",
               {"name", "include", "robot", "seed", "rig", "scene", "calibration_error",
                "calibration_uncertainty", "postures", "occlusion", "methods", "gates"});
  if (root["include"]) {
    ApplyFile(path.parent_path() / r.String(root["include"], "include"), depth + 1, s, gates);
  }
  if (root["name"]) s->name = r.String(root["name"], "name");
  if (root["robot"]) {
    const fs::path urdf = path.parent_path() / r.String(root["robot"], "robot");
    if (!fs::is_regular_file(urdf, error))
      r.Fail(root["robot"], "robot", "file not found: " + urdf.string());
    s->robot_urdf = urdf;
  }
  if (root["seed"])
    s->seed = static_cast<std::uint64_t>(r.Integer(root["seed"], "seed", 0, 1LL << 62));
  if (root["scene"]) ApplyScene(r, root["scene"], s);
  if (root["rig"]) ApplyRig(r, root["rig"], s);
  if (root["calibration_error"]) {
    const YAML::Node& c = root["calibration_error"];
    r.RequireMap(c, "calibration_error", {"rotation_deg", "translation_m"});
    if (c["rotation_deg"])
      s->calibration_error.rotation_deg =
          r.Number(c["rotation_deg"], "calibration_error.rotation_deg");
    if (c["translation_m"])
      s->calibration_error.translation_m =
          r.Number(c["translation_m"], "calibration_error.translation_m");
    try {
      s->calibration_error.Validate("calibration_error");
    } catch (const InputError& e) {
      r.Fail(c, "calibration_error." + e.field(), e.problem());
    }
  }
  if (root["calibration_uncertainty"]) {
    const YAML::Node& c = root["calibration_uncertainty"];
    r.RequireMap(c, "calibration_uncertainty", {"rotation_deg", "translation_m", "refine"});
    auto& u = s->calibration_uncertainty;
    if (c["rotation_deg"])
      u.rotation_deg = r.Number(c["rotation_deg"], "calibration_uncertainty.rotation_deg");
    if (c["translation_m"])
      u.translation_m = r.Number(c["translation_m"], "calibration_uncertainty.translation_m");
    if (c["refine"]) u.refine = r.Bool(c["refine"], "calibration_uncertainty.refine");
    if (!(u.rotation_deg > 0 && u.rotation_deg <= 90)) {
      r.Fail(c["rotation_deg"] ? c["rotation_deg"] : c, "calibration_uncertainty.rotation_deg",
             "must be in (0, 90]");
    }
    if (!(u.translation_m > 0 && u.translation_m <= 10)) {
      r.Fail(c["translation_m"] ? c["translation_m"] : c, "calibration_uncertainty.translation_m",
             "must be in (0, 10]");
    }
  }
  if (root["postures"]) ReadPostures(r, root["postures"], s);
  if (root["occlusion"]) ReadOcclusion(r, root["occlusion"], s);
  if (root["methods"]) {
    const YAML::Node& m = root["methods"];
    if (!m.IsSequence() || m.size() == 0) r.Fail(m, "methods", "must be a non-empty list");
    s->methods.clear();
    for (size_t i = 0; i < m.size(); ++i) {
      const std::string field = "methods[" + std::to_string(i) + "]";
      const std::string name = r.String(m[i], field);
      estimator::ParseMethodSpec(name, r.Where(m[i]), field);
      s->methods.push_back(name);
    }
  }
  if (root["gates"]) *gates = ReadGates(r, root["gates"]);
}

}  // namespace

Scenario LoadScenario(const fs::path& path) {
  Scenario s;
  s.source = path;
  s.robot_urdf = robots::ShippedUrdfPath("ur5");
  s.rig = simulator::PaperRig();
  std::vector<ReadGate> gates;
  try {
    ApplyFile(path, 0, &s, &gates);
  } catch (const YAML::Exception& e) {
    // A conversion the checks above did not foresee (found by fuzz/fuzz_scenario): still bad
    // input, with yaml-cpp's line.
    throw InputError(path.string() + ":" + std::to_string(e.mark.line + 1), "", e.msg);
  }
  if (s.name.empty()) s.name = path.stem().string();
  if (s.postures_rad.empty()) throw InputError(path.string(), "postures", "no postures given");
  s.rig.Validate(path.string());
  const auto runs = [&](const std::string& m) {
    return std::find(s.methods.begin(), s.methods.end(), m) != s.methods.end();
  };
  for (const ReadGate& g : gates) {
    if (!runs(g.gate.method)) {
      throw InputError(g.where, "gates",
                       "gate '" + g.gate.name + "' names method '" + g.gate.method +
                           "', which the scenario does not run (methods)");
    }
    if (!g.gate.speedup_vs.empty() && !runs(g.gate.speedup_vs)) {
      throw InputError(g.where, "gates",
                       "gate '" + g.gate.name + "' is timed against '" + g.gate.speedup_vs +
                           "', which the scenario does not run (methods)");
    }
    s.gates.push_back(g.gate);
  }
  return s;
}

std::vector<simulator::Occluder> Scenario::OccludersAt(int frame) const {
  std::vector<simulator::Occluder> out;
  if (operator_spec.enabled && !operator_spec.path.empty()) {
    const double s = num_frames() > 1 ? static_cast<double>(frame) / (num_frames() - 1) : 0.0;
    out = simulator::HumanOperator(simulator::InterpolatePath(operator_spec.path, s),
                                   operator_spec.height_m);
  }
  out.insert(out.end(), fixed_occluders.begin(), fixed_occluders.end());
  return out;
}

}  // namespace cylpose::scenarios
