#include "slam/tracking/frame_result.hpp"

namespace interpslam {

const char* toString(TrackingState s) {
  switch (s) {
    case TrackingState::NotInitialized: return "not-initialized";
    case TrackingState::Ok: return "ok";
    case TrackingState::Lost: return "lost";
  }
  return "?";
}

}  // namespace interpslam
