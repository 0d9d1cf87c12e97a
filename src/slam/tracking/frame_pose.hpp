#pragma once
// The pose of one frame from its map point associations, shared by the phases of tracking (frame
// tracker, relocalizer, local map tracker). Every function that reads map points takes the caller's
// MapReadLock: the caller holds Map::mutex() shared.
#include <cstdint>
#include <vector>

#include <opencv2/core.hpp>

#include "map/map.hpp"
#include "vocabulary/bow_matcher.hpp"

namespace interpslam {

// Pose-only optimization of frame.T_cw (set: the initial guess) from its associations (ORB-SLAM2's
// PoseOptimization); marks the outliers in frame.outlier. Returns the inliers (0 with fewer than 3
// associations, and then leaves the pose).
int optimizeFramePose(Frame& frame, const MapReadLock& lock);

// Map points projected with a pose, as the query of a projection search (OrbMatcher::searchByProjection).
struct ProjectedPoints {
  std::vector<MapPoint*> points;
  ProjectionQuery query;
};
// Adds mp, observed as keypoint `key` with descriptor row `descriptor`, when it projects in front of
// the camera T_cw and inside the rig's bounds (the octave and angle of `key` are its prediction).
// Reads the point's position: the caller holds Map::mutex() shared.
void addProjectedPoint(ProjectedPoints& c, MapPoint* mp, const SE3& T_cw, const CameraRig& rig,
                       const cv::KeyPoint& key, const cv::Mat& descriptor);

// Forgets the associations marked as outliers (no map access).
void dropOutliers(Frame& frame);

// Descriptor matches (ratio and orientation tests, ORB-SLAM2's TH_LOW) of a keyframe's map points
// against the frame's keypoints; points[m.queryIdx] is the map point of match m. Empty when the
// keyframe has fewer than minPoints good points.
std::vector<cv::DMatch> matchKeyFramePoints(const KeyFrame& kf, const Frame& frame, float nnRatio,
                                            int minPoints, std::vector<MapPoint*>& points,
                                            const MapReadLock& lock);

// The same through the vocabulary's direct index (ORB-SLAM2's SearchByBoW): only features under
// one node (kf.bowFeatures against frameFeatures, Vocabulary::transform with KeyFrame::kBowLevelsUp)
// are compared, with the ratio nnRatio, TH_LOW and the orientation check. Every good point of the
// keyframe may match (no minimum). frameAngles: keypointAngles(frame.keysUn) (vocabulary/bow_matcher.hpp), made once per frame.
std::vector<cv::DMatch> matchKeyFramePointsByWords(const KeyFrame& kf, const Frame& frame,
                                                   const FeatureVector& frameFeatures,
                                                   const std::vector<float>& frameAngles, float nnRatio,
                                                   std::vector<MapPoint*>& points, const MapReadLock& lock);

// PnP RANSAC on descriptor matches (keyframe point -> frame keypoint), then optimizeFramePose; the
// frame keeps the PnP inliers as its associations. Returns the inliers (0: no pose).
int poseFromMatches(Frame& frame, const std::vector<cv::DMatch>& matches,
                    const std::vector<MapPoint*>& points, std::uint64_t seed, const MapReadLock& lock);

// Follows the replacement of map points that local mapping fused (MapPoint::resolve) in the
// frame's associations. Reads map points: the caller holds Map::mutex() (shared at least).
void resolveReplacedPoints(Frame& frame);

}  // namespace interpslam
