// Reader benchmark: the time to read a grasp file and an observation file of demo size, where a
// checked HDF5 read first runs in a forked child process (core/hdf5_utils.h, ReadH5FileChecked)
// and then again in the caller. Forking costs more the more memory the caller holds (its page
// tables are copied), so `--resident_mb` makes this process hold and touch that much first, as
// gf-train does with its loaded data.
//
//   build/bin/gf-bench-read [--grasps 2550] [--clouds 8] [--points 1024] [--repeats 50]
//                           [--resident_mb 0]
#include "core/cli.h"
#include "core/file_utils.h"
#include "core/grasp_file.h"
#include "core/observation_file.h"
#include "core/options.h"
#include "core/rng.h"

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <functional>
#include <vector>

namespace gf {
namespace {

struct BenchOptions {
  int grasps = 2550;  // make demo's candidates per object (2000 antipodal, 500 random, 50 far)
  int clouds = 8;
  int points = 1024;
  int repeats = 50;
  int resident_mb = 0;
  void Register(OptionRegistry* r) {
    r->Add("grasps", &grasps, "grasps in the grasp file");
    r->Add("clouds", &clouds, "clouds in the observation file");
    r->Add("points", &points, "points per cloud");
    r->Add("repeats", &repeats, "reads of each file");
    r->Add("resident_mb", &resident_mb, "memory this process holds (touched) while reading, MiB");
  }
};

GraspSet MakeGrasps(int n) {
  GraspSet set;
  set.gripper_configuration = {0.08};
  Rng rng(1, 0, 0);
  for (int i = 0; i < n; ++i) {
    Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
    T.topRightCorner<3, 1>() = Eigen::Vector3d(rng.Uniform(), rng.Uniform(), rng.Uniform());
    set.T_obj_grasp.push_back(T);
    set.object_in_gripper.push_back(i % 2);
  }
  return set;
}

ObservationSet MakeObservations(int clouds, int points) {
  ObservationSet set;
  set.object_id = "bench";
  Rng rng(2, 0, 0);
  for (int c = 0; c < clouds; ++c) {
    ObservedCloud cloud;
    for (int k = 0; k < points; ++k) {
      cloud.points_obj.emplace_back(rng.Uniform(), rng.Uniform(), rng.Uniform());
      cloud.part_labels.push_back(-1);
    }
    cloud.T_obj_camera.assign(4, Eigen::Matrix4d::Identity());
    set.clouds.push_back(cloud);
  }
  return set;
}

double MillisecondsPerCall(int repeats, const std::function<void()>& call) {
  const auto start = std::chrono::steady_clock::now();
  for (int i = 0; i < repeats; ++i) call();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start)
             .count() /
         repeats;
}

int Run(const BenchOptions& options) {
  std::vector<char> resident(static_cast<size_t>(options.resident_mb) << 20);
  for (size_t i = 0; i < resident.size(); i += 4096) resident[i] = 1;
  const std::string dir = "/tmp/gf_bench_read_" + std::to_string(getpid());
  CreateDirectories(dir);
  WriteGraspFile(dir + "/grasps.h5", MakeGrasps(options.grasps));
  WriteObservationFile(dir + "/observations.h5", MakeObservations(options.clouds, options.points));
  const double grasp_ms =
      MillisecondsPerCall(options.repeats, [&] { ReadGraspFile(dir + "/grasps.h5"); });
  const double observation_ms =
      MillisecondsPerCall(options.repeats, [&] { ReadObservationFile(dir + "/observations.h5"); });
  std::printf("resident memory: %d MiB\n", options.resident_mb);
  std::printf("ReadGraspFile, %d grasps: %.2f ms per file\n", options.grasps, grasp_ms);
  std::printf("ReadObservationFile, %d clouds x %d points: %.2f ms per file\n",
              options.clouds,
              options.points,
              observation_ms);
  std::remove((dir + "/grasps.h5").c_str());
  std::remove((dir + "/observations.h5").c_str());
  std::remove(dir.c_str());
  return 0;
}

}  // namespace
}  // namespace gf

int main(int argc, char** argv) {
  gf::BenchOptions options;
  return gf::RunCommandLine(
      "gf-bench-read",
      "Times the checked reads of a grasp file and an observation file (each read in a child "
      "process first, then in the caller).",
      argc,
      argv,
      1,
      [&](gf::OptionRegistry* r) { options.Register(r); },
      [&] { return gf::Run(options); });
}
