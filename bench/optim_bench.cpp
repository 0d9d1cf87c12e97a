// Pose-only optimization (the per-frame cost of tracking) and a small local BA.
#include <benchmark/benchmark.h>

#include <random>

#include "optim/bundle_adjuster.hpp"
#include "optim/pose_optimizer.hpp"

using namespace interpslam;

static void BM_PoseOptimization(benchmark::State& state) {
  PinholeCamera cam;
  cam.fx = cam.fy = 525;
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> U(-1, 1);
  std::normal_distribution<double> N(0, 0.7);
  SE3 truth(expSO3({0.05, 0.1, 0}), {0.1, 0, 0.2});
  std::vector<PoseObservation> obs;
  bool stereo = state.range(1) != 0;
  while (static_cast<int>(obs.size()) < state.range(0)) {
    Eigen::Vector3d Xc(U(rng) * 2, U(rng) * 1.5, 3 + U(rng));
    Eigen::Vector2d uv = cam.project(Xc);
    if (!cam.inImage(uv)) continue;
    PoseObservation o{truth.inverse() * Xc, uv + Eigen::Vector2d(N(rng), N(rng)),
                      stereo ? uv.x() - 40 / Xc.z() : kNoRightCoordinate, 1.0};
    if (obs.size() % 10 == 0) o.uv.x() += 30;
    obs.push_back(o);
  }
  SE3 init = SE3(expSO3({0.01, -0.01, 0.01}), {0.02, 0.01, -0.02}) * truth;
  for (auto _ : state) benchmark::DoNotOptimize(optimizePose(init, obs, cam, 40));
}
BENCHMARK(BM_PoseOptimization)->Args({300, 1})->Args({1000, 1})->Args({1000, 0})->Unit(benchmark::kMillisecond);
