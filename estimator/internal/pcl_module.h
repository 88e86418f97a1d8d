#pragma once
// The stages of pcl_stages.h that run PCL's compiled classes (StatisticalOutlierRemoval,
// NormalEstimation on a kd-tree, SACSegmentationFromNormals) live in a module of their own,
// libcylpose_pcl_stages.so, opened on their first call. Linked into every cylpose process,
// PCL's features, segmentation and filters libraries and theirs cost it about 60 ms of
// relocation before main, for an implementation (--impl pcl_reference) few runs use.
// Internal to estimator/.

#include <string>
#include <vector>

#include "estimator/internal/pcl_stages.h"

namespace cylpose::estimator::pcl_module {

// The module's functions, as pcl_stages.h declares them.
struct Stages {
  int abi;  // kAbi and sizeof(Stages) of the module's build: the table is the one expected
  int size;
  Cloud::Ptr (*remove_statistical_outliers)(const Cloud& cloud, int k, double alpha);
  Normals::Ptr (*estimate_normals)(const Cloud& cloud, int k);
  CylinderFit (*fit_cylinder)(const Cloud& cloud, const Normals& normals,
                              const EstimatorOptions& options);
};
inline constexpr int kAbi = 1;

// The module's one exported symbol.
inline constexpr const char* kEntryPoint = "cylpose_pcl_stages";
using EntryPoint = const Stages* (*)();

// Where the module is looked for, in order: `env` alone when set (CYLPOSE_PCL_MODULE, a path);
// else beside the installed layout of the binary `object` is in (bin/cylpose, the Python
// package's extension), then the install prefix and the build tree the code was configured with.
std::vector<std::string> Candidates(const char* env, const std::string& object);

// The module's table, opened on the first call. Throws std::runtime_error naming every path
// tried and why it failed.
const Stages& Loaded();

}  // namespace cylpose::estimator::pcl_module
