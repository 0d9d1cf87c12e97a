#pragma once
// Similarity optimizations of loop closing with Ceres (no Ceres types in this header):
//  - optimizeSim3: the similarity between two keyframes from their matched points (ORB-SLAM2's
//    Optimizer::OptimizeSim3): each match gives two reprojection errors, the point of keyframe 2
//    through S12 into image 1 and the point of keyframe 1 through S12^-1 into image 2; Huber
//    kernels; a first pass, then the outliers by chi-square are dropped and a second pass runs.
//  - optimizePoseGraph: the essential graph (ORB-SLAM2's OptimizeEssentialGraph): one Sim3 vertex
//    S_iw per keyframe, edges measuring S_ji = S_jw S_iw^-1 (spanning tree, loop and strong
//    covisibility edges); the residual of an edge is the rotation vector, translation and log scale
//    of S_ji_measured S_iw S_jw^-1, identity information as ORB-SLAM2.
#include <vector>

#include "geometry/pinhole_camera.hpp"
#include "geometry/sim3_ransac.hpp"
#include "geometry/umeyama.hpp"

namespace interpslam {

struct Sim3OptimizeOptions {
  double chi2 = 10.0;  // ORB-SLAM2: th2 = 10 for the outlier test and sqrt(th2) for the kernel
  int firstIterations = 5;
  int secondIterations = 10;
  bool fixScale = false;  // RGB-D: a rigid transform
};

// Refines S12 (p1 ~ S12 * p2) over the matches flagged in `inlier` (same length as matches; all
// used when empty) and sets `inlier` to those whose two errors are within chi2 x sigma^2 after it.
// Returns their number (S12 is left as given with fewer than 3 matches).
int optimizeSim3(Similarity& S12, const std::vector<Sim3Correspondence>& matches, std::vector<char>& inlier,
                 const PinholeCamera& camera, const Sim3OptimizeOptions& options = {});

struct PoseGraphEdge {
  int i = 0, j = 0;  // vertices
  Similarity S_ji;   // measured S_jw * S_iw^-1
};

struct PoseGraph {
  std::vector<Similarity> S_iw;  // per vertex, optimized in place
  std::vector<char> fixed;       // per vertex
  std::vector<PoseGraphEdge> edges;
};

struct PoseGraphOptions {
  int iterations = 20;    // ORB-SLAM2: 20 Levenberg-Marquardt iterations
  bool fixScale = false;  // RGB-D: the scales stay as given (1)
};

struct PoseGraphResult {
  double initialCost = 0, finalCost = 0;
  int iterations = 0;
};

PoseGraphResult optimizePoseGraph(PoseGraph& graph, const PoseGraphOptions& options = {});

}  // namespace interpslam
