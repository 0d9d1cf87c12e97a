#pragma once
// The virtual right-image coordinate u_r = u - bf / depth of an RGB-D (or stereo) keypoint. It is
// negative for a close point near the left image border, so "no depth" is a sentinel of its own
// rather than "u_r < 0" (ORB-SLAM2's convention, which reads such points as monocular).

namespace interpslam {

constexpr float kNoRightCoordinate = -1e9f;
inline bool hasRightCoordinate(double ur) { return ur > -1e8; }

}  // namespace interpslam
