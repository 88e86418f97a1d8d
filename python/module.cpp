// The Python module `cylpose` (python/cylpose/__init__.py re-exports it): scenarios rendered into
// numpy arrays, the built-in methods on arrays, scoring of arrays, and evaluate() with an
// estimator written in Python. Arrays of a rendered frame are views of its buffers (no copies;
// read-only); the GIL is released around the C++ work; bad input raises cylpose.InputError, a
// ValueError, with the command line's one-line message.

#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include <cmath>
#include <memory>
#include <mutex>
#include <optional>

#include "core/error.h"
#include "core/files.h"
#include "core/version.h"
#include "estimator/estimator.h"
#include "harness/evaluate.h"
#include "harness/occlusion_plan.h"
#include "harness/scenario_frames.h"
#include "reports/gates.h"
#include "reports/summary.h"
#include "reports/summary_json.h"
#include "robots/kinematic_model.h"
#include "robots/urdf.h"
#include "scenarios/scenario.h"
#include "simulator/simulator.h"

namespace py = pybind11;

namespace cylpose::python {
namespace {

// A read-only array over `data`, kept alive by `owner`.
template <typename T>
py::array View(std::shared_ptr<const void> owner, const T* data, std::vector<py::ssize_t> shape,
               std::vector<py::ssize_t> strides) {
  auto* held = new std::shared_ptr<const void>(std::move(owner));
  const py::capsule base(held,
                         [](void* p) { delete static_cast<std::shared_ptr<const void>*>(p); });
  py::array a(py::dtype::of<T>(), std::move(shape), std::move(strides), data, base);
  a.attr("setflags")(py::arg("write") = false);
  return a;
}

py::array Matrix4(const Eigen::Isometry3d& X) {
  py::array_t<double> a({4, 4});
  auto m = a.mutable_unchecked<2>();
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) m(r, c) = X.matrix()(r, c);
  }
  return a;
}

py::dict Intrinsics(const CameraIntrinsics& k) {
  py::dict d;
  d["width_px"] = k.width_px;
  d["height_px"] = k.height_px;
  d["fx_px"] = k.fx_px;
  d["fy_px"] = k.fy_px;
  d["cx_px"] = k.cx_px;
  d["cy_px"] = k.cy_px;
  d["distortion"] = py::cast(std::vector<double>(k.distortion.begin(), k.distortion.end()));
  return d;
}

// One view as arrays: points (H, W, 3) float32 in the camera frame (NaN where invalid) over the
// cloud itself; rgb (H, W, 3) uint8, depth_mm (H, W) uint16 and labels (H, W) uint8 over
// `owner`'s buffers (None where the view has none).
py::dict ViewDict(const std::shared_ptr<const void>& owner, const cylpose::View& v,
                  const std::vector<std::uint8_t>* labels) {
  const py::ssize_t h = v.cloud->height, w = v.cloud->width;
  constexpr py::ssize_t p = sizeof(pcl::PointXYZRGB);
  py::dict d;
  d["name"] = v.camera_name;
  d["points"] = View<float>(v.cloud, &v.cloud->points[0].x, {h, w, 3}, {w * p, p, sizeof(float)});
  d["rgb"] = v.rgb.empty() ? py::object(py::none())
                           : View<std::uint8_t>(owner, v.rgb.data(), {h, w, 3}, {w * 3, 3, 1});
  d["depth_mm"] = v.depth_mm.empty()
                      ? py::object(py::none())
                      : View<std::uint16_t>(owner, v.depth_mm.data(), {h, w}, {w * 2, 2});
  d["labels"] = labels == nullptr || labels->empty()
                    ? py::object(py::none())
                    : View<std::uint8_t>(owner, labels->data(), {h, w}, {w, 1});
  d["X_BC"] = Matrix4(v.X_BC);
  d["intrinsics"] = Intrinsics(v.intrinsics);
  return d;
}

py::dict LinkDict(const simulator::LinkTruth& t) {
  py::dict d;
  d["visible_points"] = t.visible_points;
  d["visible_pixels"] = t.visible_pixels;
  d["alone_pixels"] = t.alone_pixels;
  d["visible_fraction"] = t.visible_fraction;
  return d;
}

py::dict Links(const PerPaperLink<simulator::LinkTruth>& links) {
  py::dict d;
  for (PaperLink l : kAllPaperLinks) d[py::int_(Number(l))] = LinkDict(links[l]);
  return d;
}

py::array Degrees(const JointDeg& q, int n) {
  py::array_t<double> a(n);
  for (int j = 0; j < n; ++j) a.mutable_at(j) = q[j];
  return a;
}

// A scenario as the simulator renders it, frame by frame (one Simulator: render is serialised).
class Scenario {
 public:
  explicit Scenario(const std::string& path) : s_(scenarios::LoadScenario(path)) {}

  int num_frames() const { return s_.num_frames(); }
  const std::string& name() const { return s_.name; }
  std::vector<std::string> cameras() const {
    std::vector<std::string> out;
    for (const auto& c : s_.rig.cameras) out.push_back(c.name);
    return out;
  }
  const std::vector<std::string>& methods() const { return s_.methods; }

  py::dict Render(int frame) {
    if (frame < 0 || frame >= s_.num_frames()) {
      throw InputError("render", "frame",
                       std::to_string(frame) + " is not a frame of " + s_.name + " (0 to " +
                           std::to_string(s_.num_frames() - 1) + ")");
    }
    std::shared_ptr<simulator::RenderedFrame> f;
    {
      const py::gil_scoped_release release;
      const std::lock_guard<std::mutex> lock(mutex_);
      if (!sim_) {
        model_ = std::make_unique<robots::KinematicModel>(robots::ParseUrdfFile(s_.robot_urdf));
        plan_ = std::make_unique<harness::OcclusionPlan>(s_, *model_, s_.num_frames(), 2);
        sim_ = std::make_unique<simulator::Simulator>(*model_, s_.rig,
                                                      harness::SimulatorOptionsFor(s_, 2));
      }
      f = std::make_shared<simulator::RenderedFrame>(
          sim_->Render(frame, s_.postures_rad[frame], plan_->OccludersAt(frame)));
    }
    py::list views;
    for (size_t v = 0; v < f->observation.views.size(); ++v) {
      views.append(ViewDict(f, f->observation.views[v], &f->labels[v]));
    }
    py::dict truth;
    truth["q_deg"] = Degrees(harness::TruthDeg(*f), static_cast<int>(f->truth.q_rad.size()));
    truth["links"] = Links(f->truth.links);
    py::list per_view;
    for (const auto& links : f->truth.views) per_view.append(Links(links));
    truth["views"] = per_view;
    py::dict out;
    out["frame"] = frame;
    out["views"] = views;
    out["truth"] = truth;
    return out;
  }

 private:
  scenarios::Scenario s_;
  std::mutex mutex_;
  std::unique_ptr<robots::KinematicModel> model_;
  std::unique_ptr<harness::OcclusionPlan> plan_;
  std::unique_ptr<simulator::Simulator> sim_;
};

// The type of a Python object, for messages.
std::string TypeName(const py::handle& o) { return py::str(py::type::of(o).attr("__name__")); }

std::string Shape(const py::array& a) {
  std::string s = "(";
  for (py::ssize_t i = 0; i < a.ndim(); ++i) s += (i ? ", " : "") + std::to_string(a.shape(i));
  return s + (a.ndim() == 1 ? ",)" : ")");
}

// `o` as an array of dtype T and `ndim` dimensions whose last is `last` (0: any); InputError
// naming `field` otherwise (no silent conversion of another dtype).
template <typename T>
py::array_t<T, py::array::c_style> Array(const py::handle& o, const std::string& field, int ndim,
                                         py::ssize_t last, const std::string& expected) {
  if (!py::isinstance<py::array>(o)) {
    throw InputError("observation", field,
                     "expected a numpy array " + expected + ", got " + TypeName(o));
  }
  const py::array a = py::reinterpret_borrow<py::array>(o);
  if (!a.dtype().is(py::dtype::of<T>()) || a.ndim() != ndim ||
      (last > 0 && a.shape(ndim - 1) != last)) {
    throw InputError(
        "observation", field,
        "expected " + expected + ", got " + std::string(py::str(a.dtype())) + " " + Shape(a));
  }
  // C-contiguous: a render()'s points are a strided view of the cloud, copied here.
  return py::array_t<T, py::array::c_style>::ensure(a);
}

double Number(const py::handle& o, const std::string& field) {
  if (!PyNumber_Check(o.ptr()) || py::isinstance<py::str>(o)) {
    throw InputError("observation", field, "expected a number, got " + TypeName(o));
  }
  return o.cast<double>();
}

py::handle Key(const py::dict& d, const char* key, const std::string& field) {
  if (!d.contains(key)) throw InputError("observation", field + "." + key, "missing");
  return d[key];
}

// An observation dict (render()'s, or one built from a recording) as the estimator's input.
Observation ToObservation(const py::handle& o) {
  if (!py::isinstance<py::dict>(o)) {
    throw InputError("observation", "", "expected a dict with 'views', got " + TypeName(o));
  }
  const py::dict d = py::reinterpret_borrow<py::dict>(o);
  const py::handle views = Key(d, "views", "observation");
  if (!py::isinstance<py::list>(views) && !py::isinstance<py::tuple>(views)) {
    throw InputError("observation", "views", "expected a list of view dicts");
  }
  Observation out;
  int index = 0;
  for (const py::handle& vh : views) {
    const std::string field = "views[" + std::to_string(index++) + "]";
    if (!py::isinstance<py::dict>(vh)) throw InputError("observation", field, "expected a dict");
    const py::dict v = py::reinterpret_borrow<py::dict>(vh);
    cylpose::View view;
    view.camera_name = v.contains("name") ? py::str(v["name"]).cast<std::string>() : field;
    const auto points = Array<float>(Key(v, "points", field), field + ".points", 3, 3,
                                     "float32 of shape (H, W, 3)");
    const py::ssize_t h = points.shape(0), w = points.shape(1);
    const py::dict k = py::reinterpret_borrow<py::dict>(Key(v, "intrinsics", field));
    const std::string kf = field + ".intrinsics";
    view.intrinsics.width_px = static_cast<int>(Number(Key(k, "width_px", kf), kf + ".width_px"));
    view.intrinsics.height_px =
        static_cast<int>(Number(Key(k, "height_px", kf), kf + ".height_px"));
    view.intrinsics.fx_px = Number(Key(k, "fx_px", kf), kf + ".fx_px");
    view.intrinsics.fy_px = Number(Key(k, "fy_px", kf), kf + ".fy_px");
    view.intrinsics.cx_px = Number(Key(k, "cx_px", kf), kf + ".cx_px");
    view.intrinsics.cy_px = Number(Key(k, "cy_px", kf), kf + ".cy_px");
    view.intrinsics.Validate("observation: " + kf);
    if (view.intrinsics.width_px != w || view.intrinsics.height_px != h) {
      throw InputError("observation", field + ".points",
                       "shape " + Shape(points) + " is not the intrinsics' height x width x 3");
    }
    const auto X =
        Array<double>(Key(v, "X_BC", field), field + ".X_BC", 2, 4, "float64 of shape (4, 4)");
    if (X.shape(0) != 4) {
      throw InputError("observation", field + ".X_BC", "expected float64 of shape (4, 4)");
    }
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m(r, c) = X.at(r, c);
    }
    const Eigen::Matrix3d R = m.topLeftCorner<3, 3>();
    if (!m.allFinite() || !(R.transpose() * R).isApprox(Eigen::Matrix3d::Identity(), 1e-6) ||
        R.determinant() < 0 || !m.row(3).isApprox(Eigen::RowVector4d(0, 0, 0, 1))) {
      throw InputError("observation", field + ".X_BC", "not a rigid transform");
    }
    view.X_BC.matrix() = m;
    std::optional<py::array_t<std::uint8_t>> rgb;
    if (v.contains("rgb") && !v["rgb"].is_none()) {
      rgb = Array<std::uint8_t>(v["rgb"], field + ".rgb", 3, 3, "uint8 of shape (H, W, 3)");
      if (rgb->shape(0) != h || rgb->shape(1) != w) {
        throw InputError("observation", field + ".rgb",
                         "shape " + Shape(*rgb) + " is not the points' (H, W, 3)");
      }
    }
    view.cloud = std::make_shared<CloudXYZRGB>(w, h);
    const float* p = points.data();
    const std::uint8_t* c = rgb ? rgb->data() : nullptr;
    for (py::ssize_t i = 0; i < h * w; ++i) {
      pcl::PointXYZRGB& q = view.cloud->points[i];
      q.x = p[3 * i];
      q.y = p[3 * i + 1];
      q.z = p[3 * i + 2];
      if (c != nullptr) {
        q.r = c[3 * i];
        q.g = c[3 * i + 1];
        q.b = c[3 * i + 2];
        view.rgb.insert(view.rgb.end(), c + 3 * i, c + 3 * i + 3);
      }
    }
    view.cloud->is_dense = false;
    out.views.push_back(std::move(view));
  }
  if (out.views.empty()) throw InputError("observation", "views", "no view given");
  return out;
}

py::dict EstimateDict(const JointEstimate& e) {
  py::dict d;
  d["num_joints"] = e.num_joints;
  d["q_deg"] = Degrees(e.q_deg, e.num_joints);
  d["sigma_deg"] = Degrees(e.sigma_deg, e.num_joints);
  py::list status;
  for (int j = 0; j < e.num_joints; ++j) status.append(ToString(e.status[j]));
  d["status"] = status;
  d["note"] = e.note;
  d["ms"] = e.times.total_ms;
  return d;
}

// The built-in method on an observation (render()'s dict or one of your own arrays).
py::dict Estimate(const py::object& observation, const std::string& method,
                  const std::string& robot, const std::string& impl) {
  const Observation o = ToObservation(observation);
  JointEstimate e;
  {
    const py::gil_scoped_release release;
    const robots::KinematicModel model(robots::ParseUrdfFile(
        robot.empty() ? robots::ShippedUrdfPath("ur5") : std::filesystem::path(robot)));
    const estimator::MethodEstimator m(estimator::ParseMethod(method, "method", ""),
                                       estimator::ParseImplementation(impl, "impl", ""), &model,
                                       "method");
    e = m.Estimate(o);
  }
  return EstimateDict(e);
}

py::object JsonLoads(const std::string& text) {
  return py::module_::import("json").attr("loads")(text);
}

// Statistics of estimates against the truth, (N,) or (N, k) arrays in degrees, k <= 6 joints;
// NaN estimates are unmeasurable. summary.json's entry of one method.
py::object Score(const py::object& truth_obj, const py::object& estimate_obj) {
  const auto as2d = [](const py::object& o, const char* name) {
    py::array a = py::array::ensure(o);
    if (!a || (a.ndim() != 1 && a.ndim() != 2) ||
        !(a.dtype().kind() == 'f' || a.dtype().kind() == 'i' || a.dtype().kind() == 'u')) {
      throw InputError("score", name, "expected a numeric array of shape (N,) or (N, joints)");
    }
    return py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(a);
  };
  const auto truth = as2d(truth_obj, "truth_deg"), est = as2d(estimate_obj, "estimate_deg");
  if (truth.ndim() != est.ndim() || truth.shape(0) != est.shape(0) ||
      (truth.ndim() == 2 && truth.shape(1) != est.shape(1))) {
    throw InputError("score", "estimate_deg",
                     "shape " + Shape(est) + " is not truth_deg's " + Shape(truth));
  }
  const int n = static_cast<int>(truth.shape(0));
  const int k = truth.ndim() == 1 ? 1 : static_cast<int>(truth.shape(1));
  if (k < 1 || k > kMaxJoints) throw InputError("score", "truth_deg", "1 to 6 joints");
  reports::MethodResults results;
  for (int i = 0; i < n; ++i) {
    JointDeg t = kNoJointDeg;
    JointEstimate e;
    e.num_joints = k <= kPaperJoints ? kPaperJoints : kMaxJoints;
    for (int j = 0; j < k; ++j) {
      t[j] = truth.data()[i * k + j];
      if (!std::isfinite(t[j])) {
        throw InputError("score", "truth_deg[" + std::to_string(i) + "]", "not a finite angle");
      }
      const double q = est.data()[i * k + j];
      if (std::isinf(q)) {
        throw InputError("score", "estimate_deg[" + std::to_string(i) + "]", "infinite");
      }
      if (!std::isnan(q)) {
        e.q_deg[j] = q;
        e.status[j] = JointStatus::kMeasured;
      }
    }
    results.Add(t, e);
  }
  const reports::MethodSummary s = reports::Summarize(results);
  const py::object j = JsonLoads(reports::SummaryJson("score", n, {{"score", s}}, {}));
  return j["methods"]["score"];
}

// The arrays of one frame for a Python estimator: the points over the frame's own cloud (the
// simulator makes a new one while it is held), rgb and depth copied (the simulator reuses them).
py::dict ObservationDict(const Observation& o, int frame) {
  auto copy = std::make_shared<Observation>(o);
  py::list views;
  for (const cylpose::View& v : copy->views) views.append(ViewDict(copy, v, nullptr));
  py::dict d;
  d["frame"] = frame;
  d["views"] = views;
  return d;
}

// What a Python estimator returned, as q1..q6 (NaN: unmeasurable); InputError naming the
// estimator and the frame otherwise.
JointDeg ToDegrees(const py::object& r, int num_joints, const std::string& source,
                   const std::string& field) {
  JointDeg q = kNoJointDeg;
  if (r.is_none()) return q;
  const std::string expected = "expected " + std::to_string(num_joints) +
                               " angles in degrees (None or NaN where unmeasurable) or None";
  if (py::isinstance<py::str>(r) || py::isinstance<py::bytes>(r) || !PySequence_Check(r.ptr())) {
    throw InputError(source, field, "returned a " + TypeName(r) + ": " + expected);
  }
  const py::sequence s = py::reinterpret_borrow<py::sequence>(r);
  if (static_cast<int>(s.size()) != num_joints) {
    throw InputError(source, field,
                     "returned " + std::to_string(s.size()) + " values: " + expected);
  }
  for (int j = 0; j < num_joints; ++j) {
    const py::object v = s[j];
    if (v.is_none()) continue;
    if (!PyNumber_Check(v.ptr()) || py::isinstance<py::str>(v) || py::isinstance<py::bool_>(v)) {
      throw InputError(source, field,
                       "q" + std::to_string(j + 1) + " is a " + TypeName(v) + ": " + expected);
    }
    q[j] = v.cast<double>();
  }
  return q;
}

// The first line of a Python exception ("ZeroDivisionError: division by zero").
std::string FirstLine(const std::string& text) { return text.substr(0, text.find('\n')); }

py::object Evaluate(const std::string& scenario_path, const std::string& out,
                    const py::object& estimator, int frames, const std::string& name,
                    const std::optional<std::vector<std::string>>& methods, int threads,
                    int num_joints, const std::string& identity, const py::object& gates,
                    const std::string& impl) {
  const scenarios::Scenario scenario = scenarios::LoadScenario(scenario_path);
  harness::EvaluateOptions o;
  o.out_dir = out;
  o.max_frames = frames;
  o.threads = threads;
  o.implementation = estimator::ParseImplementation(impl, "impl", "");
  if (methods) o.methods = *methods;
  if (!estimator.is_none()) {
    if (!PyCallable_Check(estimator.ptr())) {
      throw InputError("evaluate", "estimator", "expected a callable, got " + TypeName(estimator));
    }
    o.scenario_methods = methods.has_value();
    // Released under the GIL: the last copy may go on a worker thread.
    std::shared_ptr<py::object> fn(new py::object(estimator), [](py::object* p) {
      const py::gil_scoped_acquire gil;
      delete p;
    });
    harness::OwnEstimator own;
    own.name = name;
    own.num_joints = num_joints;
    own.identity = identity;
    own.estimate = [fn, name, num_joints](const Observation& obs, int frame) {
      const py::gil_scoped_acquire gil;
      const std::string source = "estimator '" + name + "'",
                        field = "frame " + std::to_string(frame);
      py::object r;
      try {
        r = (*fn)(ObservationDict(obs, frame));
      } catch (py::error_already_set& e) {
        throw InputError(source, field, "raised " + FirstLine(e.what()));
      }
      return ToDegrees(r, num_joints, source, field);
    };
    o.own.push_back(own);
  }
  if (!gates.is_none()) {
    // Checked here, before the first frame, as the scenario reader checks its own gates: a gate
    // that cannot be judged must not cost a run first.
    int i = 0;
    for (const py::handle& g : gates) {
      const std::string field = "gates[" + std::to_string(i++) + "]";
      if (!py::isinstance<py::dict>(g)) {
        throw InputError("evaluate", field, "expected a dict, got " + TypeName(g));
      }
      const py::dict d = py::reinterpret_borrow<py::dict>(g);
      const auto text = [&](const char* key, bool required) -> std::string {
        if (!d.contains(key)) {
          if (required) throw InputError("evaluate", field + "." + key, "missing");
          return "";
        }
        const py::object v = d[key];
        if (!py::isinstance<py::str>(v)) {
          throw InputError("evaluate", field + "." + key, "expected a str, got " + TypeName(v));
        }
        return v.cast<std::string>();
      };
      reports::Gate gate;
      gate.name = text("name", true);
      gate.method = d.contains("method") ? text("method", true) : name;
      gate.metric = text("metric", true);
      gate.op = text("op", true);
      gate.speedup_vs = text("speedup_vs", false);
      if (!d.contains("threshold")) throw InputError("evaluate", field + ".threshold", "missing");
      const py::object threshold = d["threshold"];
      if (!py::isinstance<py::float_>(threshold) && !py::isinstance<py::int_>(threshold)) {
        throw InputError("evaluate", field + ".threshold",
                         "expected a number, got " + TypeName(threshold));
      }
      gate.threshold = threshold.cast<double>();
      if (!reports::IsGateOp(gate.op)) {
        throw InputError("evaluate", field + ".op", "'" + gate.op + "' is not <=, <, >= or >");
      }
      // Six joints: the widest a method has; a wrist metric on a three-joint method is named
      // when the gate is judged.
      if (!reports::IsMetric(gate.metric, 6)) {
        throw InputError("evaluate", field + ".metric",
                         "'" + gate.metric + "' is not a metric: " + reports::MetricsHelp());
      }
      if (const std::string problem = reports::SpeedupProblem(gate); !problem.empty()) {
        throw InputError("evaluate", field + ".speedup_vs", problem);
      }
      o.gates.push_back(gate);
    }
  }
  {
    const py::gil_scoped_release release;
    const harness::EvaluateOutcome outcome = harness::Evaluate(scenario, o);
    if (outcome.status.interrupted_by != 0) {
      throw InputError("evaluate", "", "interrupted; evaluate again with resume=True");
    }
  }
  return JsonLoads(ReadFileBytes(std::filesystem::path(out) / "summary.json"));
}

}  // namespace
}  // namespace cylpose::python

PYBIND11_MODULE(_cylpose, m) {
  using namespace cylpose::python;
  m.doc() = "cylpose's C++ core (use the package: import cylpose)";
  m.attr("__version__") = cylpose::Version();
  m.attr("__commit__") = cylpose::GitCommit();
  py::register_exception<cylpose::InputError>(m, "InputError", PyExc_ValueError);

  py::class_<Scenario>(m, "Scenario", "A scenario YAML, rendered frame by frame")
      .def_property_readonly("name", &Scenario::name)
      .def_property_readonly("num_frames", &Scenario::num_frames)
      .def_property_readonly("cameras", &Scenario::cameras)
      .def_property_readonly("methods", &Scenario::methods)
      .def("__len__", &Scenario::num_frames)
      .def("render", &Scenario::Render, py::arg("frame"),
           "Frame i: {'frame', 'views': [{'name', 'points' (H, W, 3) float32 in the camera frame, "
           "NaN where invalid; 'rgb' (H, W, 3) uint8; 'depth_mm' (H, W) uint16; 'labels' (H, W) "
           "uint8, the paper's link numbers 1-8, 9 robot, 10 pedestal, 11 floor, 12 occluder; "
           "'X_BC' 4x4; 'intrinsics'}], 'truth': {'q_deg', 'links', 'views'}}. Read-only views "
           "of the frame's buffers.");
  m.def(
      "load_scenario", [](const std::string& path) { return std::make_unique<Scenario>(path); },
      py::arg("path"), "A scenario YAML (includes and defaults resolved, checked)");
  m.def("estimate", &Estimate, py::arg("observation"), py::arg("method") = "proposed",
        py::arg("robot") = "", py::arg("impl") = "fast",
        "A built-in method (original, proposed, model_fit) on an observation ({'views': [...]} "
        "as render() gives): {'q_deg', 'status', 'sigma_deg', 'note', 'ms'}");
  m.def("score", &Score, py::arg("truth_deg"), py::arg("estimate_deg"),
        "summary.json's statistics of estimates (NaN: unmeasurable) against the truth");
  m.def("evaluate", &Evaluate, py::arg("scenario_path"), py::kw_only(), py::arg("out"),
        py::arg("estimator") = py::none(), py::arg("frames") = 0, py::arg("name") = "python",
        py::arg("methods") = py::none(), py::arg("threads") = 1, py::arg("num_joints") = 3,
        py::arg("identity") = "", py::arg("gates") = py::none(), py::arg("impl") = "fast",
        "Render, estimate and score a scenario into `out` (summary.json, errors.csv, report.md, "
        "plots) as `cylpose evaluate` does; `estimator(observation) -> q1.. in degrees (None or "
        "NaN: unmeasurable)` is evaluated under `name`, beside `methods` (default: none with an "
        "estimator, the scenario's without). Returns summary.json as a dict.");
}
