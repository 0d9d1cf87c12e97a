#include "features/orb_matcher.hpp"

#include <algorithm>
#include <climits>
#include <cmath>

#include "features/descriptor_distance.hpp"
#include "util/error.hpp"

// The project builds for baseline x86-64, where __builtin_popcountll is a library call. The hot
// loops are compiled twice and picked at load time, so CPUs with POPCNT use the instruction.
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__) && !defined(__POPCNT__)
#define INTERPSLAM_POPCNT_CLONES __attribute__((target_clones("popcnt", "default")))
#else
#define INTERPSLAM_POPCNT_CLONES
#endif

namespace interpslam {

namespace {

void checkDescriptors(const cv::Mat& d, size_t n, const char* what) {
  if (d.rows == 0 && n == 0) return;
  if (d.type() != CV_8U || d.cols != kDescriptorBytes || static_cast<size_t>(d.rows) != n)
    throw Error(std::string("ORB matcher: ") + what + " must be " + std::to_string(n) + " x 32 CV_8U");
}

struct BestTwo {
  int best = INT_MAX, second = INT_MAX, bestIdx = -1, bestLevel = -1, secondLevel = -1;
};

// Best and second-best distance of descriptor d over the candidate rows.
INTERPSLAM_POPCNT_CLONES
BestTwo bestTwoOf(const uint8_t* d, const cv::Mat& descriptors, const int* cand, int n, const int* octaves,
                  const uint8_t* available) {
  BestTwo r;
  for (int k = 0; k < n; ++k) {
    const int i = cand[k];
    if (available && !available[i]) continue;
    const int dist = descriptorDistance(d, descriptors.ptr<uint8_t>(i));
    if (dist < r.best) {
      r.second = r.best;
      r.secondLevel = r.bestLevel;
      r.best = dist;
      r.bestIdx = i;
      r.bestLevel = octaves ? octaves[i] : 0;
    } else if (dist < r.second) {
      r.second = dist;
      r.secondLevel = octaves ? octaves[i] : 0;
    }
  }
  return r;
}

// Distances of descriptor d to the candidate rows.
INTERPSLAM_POPCNT_CLONES
void candidateDistances(const uint8_t* d, const cv::Mat& descriptors, const int* cand, int n, int* out) {
  for (int k = 0; k < n; ++k) out[k] = descriptorDistance(d, descriptors.ptr<uint8_t>(cand[k]));
}

// Brute force: best and second best of row i1 over all rows of B.
INTERPSLAM_POPCNT_CLONES
void bruteForceRows(const cv::Mat& A, const cv::Mat& B, int begin, int end, std::vector<BestTwo>& out) {
  const int nb = B.rows;
  const uint8_t* b0 = B.ptr<uint8_t>(0);
  const size_t step = B.step;
  for (int i = begin; i < end; ++i) {
    const uint8_t* a = A.ptr<uint8_t>(i);
    int best = INT_MAX, second = INT_MAX, bestIdx = -1;
    for (int j = 0; j < nb; ++j) {
      const int dist = descriptorDistance(a, b0 + j * step);
      if (dist < second) {
        if (dist < best) {
          second = best;
          best = dist;
          bestIdx = j;
        } else {
          second = dist;
        }
      }
    }
    out[i].best = best;
    out[i].second = second;
    out[i].bestIdx = bestIdx;
  }
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// FeatureGrid

FeatureGrid::FeatureGrid(const std::vector<cv::KeyPoint>& keypoints, const cv::Rect2f& bounds, int cols,
                         int rows) {
  build(keypoints, bounds, cols, rows);
}

void FeatureGrid::build(const std::vector<cv::KeyPoint>& keypoints, const cv::Rect2f& bounds, int cols,
                        int rows) {
  if (cols < 1 || rows < 1) throw Error("FeatureGrid: cols and rows must be >= 1");
  if (!(bounds.width > 0.f) || !(bounds.height > 0.f)) throw Error("FeatureGrid: empty image bounds");
  bounds_ = bounds;
  cols_ = cols;
  rows_ = rows;
  invCellW_ = cols / bounds.width;
  invCellH_ = rows / bounds.height;
  const int n = static_cast<int>(keypoints.size());
  pos_.resize(n);
  octave_.resize(n);
  angle_.resize(n);
  std::vector<int> cellOf(n);
  cellStart_.assign(static_cast<size_t>(cols_) * rows_ + 1, 0);
  for (int i = 0; i < n; ++i) {
    const auto& kp = keypoints[i];
    pos_[i] = kp.pt;
    octave_[i] = kp.octave;
    angle_[i] = kp.angle;
    const int cx = std::clamp(static_cast<int>(std::floor((kp.pt.x - bounds_.x) * invCellW_)), 0, cols_ - 1);
    const int cy = std::clamp(static_cast<int>(std::floor((kp.pt.y - bounds_.y) * invCellH_)), 0, rows_ - 1);
    cellOf[i] = cy * cols_ + cx;
    ++cellStart_[cellOf[i] + 1];
  }
  for (size_t c = 1; c < cellStart_.size(); ++c) cellStart_[c] += cellStart_[c - 1];
  cellItems_.resize(n);
  std::vector<int> fill(cellStart_.begin(), cellStart_.end() - 1);
  for (int i = 0; i < n; ++i) cellItems_[fill[cellOf[i]]++] = i;  // increasing index within a cell
}

std::vector<int> FeatureGrid::featuresInArea(float x, float y, float r, int minLevel, int maxLevel) const {
  std::vector<int> out;
  featuresInArea(x, y, r, minLevel, maxLevel, out);
  return out;
}

void FeatureGrid::featuresInArea(float x, float y, float r, int minLevel, int maxLevel,
                                 std::vector<int>& out) const {
  out.clear();
  if (pos_.empty() || !(r >= 0.f)) return;
  // Cells are clamped: border cells also hold keypoints outside the bounds.
  const int cx0 = std::clamp(static_cast<int>(std::floor((x - r - bounds_.x) * invCellW_)), 0, cols_ - 1);
  const int cx1 = std::clamp(static_cast<int>(std::floor((x + r - bounds_.x) * invCellW_)), 0, cols_ - 1);
  const int cy0 = std::clamp(static_cast<int>(std::floor((y - r - bounds_.y) * invCellH_)), 0, rows_ - 1);
  const int cy1 = std::clamp(static_cast<int>(std::floor((y + r - bounds_.y) * invCellH_)), 0, rows_ - 1);
  const bool checkMax = maxLevel >= 0;
  for (int cy = cy0; cy <= cy1; ++cy) {
    for (int cx = cx0; cx <= cx1; ++cx) {
      const int c = cy * cols_ + cx;
      for (int k = cellStart_[c]; k < cellStart_[c + 1]; ++k) {
        const int i = cellItems_[k];
        const int oct = octave_[i];
        if (oct < minLevel || (checkMax && oct > maxLevel)) continue;
        if (std::fabs(pos_[i].x - x) <= r && std::fabs(pos_[i].y - y) <= r) out.push_back(i);
      }
    }
  }
  std::sort(out.begin(), out.end());
}

// ---------------------------------------------------------------------------------------------
// RotationHistogram

int RotationHistogram::bin(float angleDiffDeg) {
  float a = std::fmod(angleDiffDeg, 360.f);
  if (a < 0.f) a += 360.f;
  int b = static_cast<int>(std::floor(a * (kBins / 360.f) + 0.5f));
  if (b >= kBins) b -= kBins;
  return b;
}

void RotationHistogram::clear() {
  for (auto& b : bins_) b.clear();
}

std::array<int, 3> RotationHistogram::topBins() const {
  std::array<int, 3> top{-1, -1, -1};
  std::array<size_t, 3> count{0, 0, 0};
  for (int b = 0; b < kBins; ++b) {
    const size_t n = bins_[b].size();
    if (n == 0) continue;
    if (n > count[0]) {
      top = {b, top[0], top[1]};
      count = {n, count[0], count[1]};
    } else if (n > count[1]) {
      top = {top[0], b, top[1]};
      count = {count[0], n, count[1]};
    } else if (n > count[2]) {
      top[2] = b;
      count[2] = n;
    }
  }
  // Bins far weaker than the first are noise.
  const double minCount = 0.1 * static_cast<double>(count[0]);
  if (static_cast<double>(count[1]) < minCount) {
    top[1] = top[2] = -1;
  } else if (static_cast<double>(count[2]) < minCount) {
    top[2] = -1;
  }
  return top;
}

std::vector<int> RotationHistogram::inconsistent() const {
  const auto top = topBins();
  std::vector<int> out;
  for (int b = 0; b < kBins; ++b) {
    if (b == top[0] || b == top[1] || b == top[2]) continue;
    out.insert(out.end(), bins_[b].begin(), bins_[b].end());
  }
  std::sort(out.begin(), out.end());
  return out;
}

// ---------------------------------------------------------------------------------------------
// OrbMatcher

int OrbMatcher::searchByProjection(const ProjectionQuery& query, const FeatureGrid& frameGrid,
                                   const cv::Mat& frameDescriptors, std::span<const float> scaleFactors,
                                   const ProjectionSearchOptions& options, std::vector<int>& matches,
                                   std::span<const uint8_t> available) {
  const size_t nq = query.positions.size();
  if (query.octaves.size() != nq) throw Error("ORB matcher: one octave per projected point expected");
  if (!query.radiusFactors.empty() && query.radiusFactors.size() != nq)
    throw Error("ORB matcher: one radius factor per projected point expected");
  if (options.checkOrientation && query.angles.size() != nq)
    throw Error("ORB matcher: the rotation check needs one angle per projected point");
  checkDescriptors(query.descriptors, nq, "point descriptors");
  checkDescriptors(frameDescriptors, static_cast<size_t>(frameGrid.size()), "frame descriptors");
  if (!available.empty() && available.size() != static_cast<size_t>(frameGrid.size()))
    throw Error("ORB matcher: one availability flag per frame keypoint expected");
  if (scaleFactors.empty()) throw Error("ORB matcher: no scale factors");

  matches.assign(nq, -1);
  const int nLevels = static_cast<int>(scaleFactors.size());
  std::vector<int> octaves(frameGrid.size());
  for (int i = 0; i < frameGrid.size(); ++i) octaves[i] = frameGrid.octave(i);
  std::vector<int> ownerDist(frameGrid.size(), INT_MAX), owner(frameGrid.size(), -1);
  std::vector<int> cand;
  const uint8_t* avail = available.empty() ? nullptr : available.data();

  for (size_t q = 0; q < nq; ++q) {
    const int level = std::clamp(query.octaves[q], 0, nLevels - 1);
    float r = options.radius * scaleFactors[level];
    if (!query.radiusFactors.empty()) r *= query.radiusFactors[q];
    const cv::Point2f& p = query.positions[q];
    frameGrid.featuresInArea(p.x, p.y, r, level - options.levelsBelow, level + options.levelsAbove, cand);
    if (cand.empty()) continue;
    const BestTwo b = bestTwoOf(query.descriptors.ptr<uint8_t>(static_cast<int>(q)), frameDescriptors,
                                cand.data(), static_cast<int>(cand.size()), octaves.data(), avail);
    if (b.bestIdx < 0 || b.best > options.maxDistance) continue;
    if (b.second != INT_MAX && b.bestLevel == b.secondLevel &&
        static_cast<float>(b.best) > options.nnRatio * static_cast<float>(b.second))
      continue;
    // One point per keypoint: the closest wins, ties go to the earlier point.
    if (b.best < ownerDist[b.bestIdx]) {
      if (owner[b.bestIdx] >= 0) matches[owner[b.bestIdx]] = -1;
      owner[b.bestIdx] = static_cast<int>(q);
      ownerDist[b.bestIdx] = b.best;
      matches[q] = b.bestIdx;
    }
  }

  if (options.checkOrientation) {
    RotationHistogram hist;
    for (size_t q = 0; q < nq; ++q)
      if (matches[q] >= 0) hist.add(query.angles[q], frameGrid.angle(matches[q]), static_cast<int>(q));
    for (int q : hist.inconsistent()) matches[q] = -1;
  }
  return static_cast<int>(std::count_if(matches.begin(), matches.end(), [](int m) { return m >= 0; }));
}

int OrbMatcher::searchForInitialization(const std::vector<cv::KeyPoint>& keypoints1, const cv::Mat& descriptors1,
                                        const FeatureGrid& grid2, const cv::Mat& descriptors2,
                                        std::vector<cv::Point2f>& prevMatched, std::vector<int>& matches12,
                                        float windowSize, float nnRatio, bool checkOrientation) {
  const size_t n1 = keypoints1.size();
  checkDescriptors(descriptors1, n1, "frame-1 descriptors");
  checkDescriptors(descriptors2, static_cast<size_t>(grid2.size()), "frame-2 descriptors");
  if (prevMatched.size() != n1) throw Error("ORB matcher: one previous position per frame-1 keypoint expected");

  matches12.assign(n1, -1);
  std::vector<int> matchedDist(grid2.size(), INT_MAX), matches21(grid2.size(), -1);
  std::vector<int> cand, dists;
  for (size_t i1 = 0; i1 < n1; ++i1) {
    const int level = keypoints1[i1].octave;
    if (level > 0) continue;
    grid2.featuresInArea(prevMatched[i1].x, prevMatched[i1].y, windowSize, level, level, cand);
    if (cand.empty()) continue;
    dists.resize(cand.size());
    candidateDistances(descriptors1.ptr<uint8_t>(static_cast<int>(i1)), descriptors2, cand.data(),
                       static_cast<int>(cand.size()), dists.data());
    int best = INT_MAX, second = INT_MAX, bestIdx = -1;
    for (size_t k = 0; k < cand.size(); ++k) {
      const int i2 = cand[k], dist = dists[k];
      if (matchedDist[i2] <= dist) continue;  // already taken by a closer one
      if (dist < best) {
        second = best;
        best = dist;
        bestIdx = i2;
      } else if (dist < second) {
        second = dist;
      }
    }
    if (bestIdx < 0 || best > TH_LOW) continue;
    if (second != INT_MAX && !(static_cast<float>(best) < nnRatio * static_cast<float>(second))) continue;
    if (matches21[bestIdx] >= 0) matches12[matches21[bestIdx]] = -1;
    matches12[i1] = bestIdx;
    matches21[bestIdx] = static_cast<int>(i1);
    matchedDist[bestIdx] = best;
  }

  if (checkOrientation) {
    RotationHistogram hist;
    for (size_t i1 = 0; i1 < n1; ++i1)
      if (matches12[i1] >= 0) hist.add(keypoints1[i1].angle, grid2.angle(matches12[i1]), static_cast<int>(i1));
    for (int i1 : hist.inconsistent()) matches12[i1] = -1;
  }
  int n = 0;
  for (size_t i1 = 0; i1 < n1; ++i1) {
    if (matches12[i1] < 0) continue;
    prevMatched[i1] = grid2.position(matches12[i1]);
    ++n;
  }
  return n;
}

std::vector<cv::DMatch> OrbMatcher::matchBruteForce(const std::vector<cv::KeyPoint>& keypoints1,
                                                    const cv::Mat& descriptors1,
                                                    const std::vector<cv::KeyPoint>& keypoints2,
                                                    const cv::Mat& descriptors2, const BruteForceOptions& options) {
  checkDescriptors(descriptors1, keypoints1.size(), "frame-1 descriptors");
  checkDescriptors(descriptors2, keypoints2.size(), "frame-2 descriptors");
  const int n1 = descriptors1.rows, n2 = descriptors2.rows;
  std::vector<cv::DMatch> out;
  if (n1 == 0 || n2 == 0) return out;

  std::vector<BestTwo> best(n1);
  bruteForceRows(descriptors1, descriptors2, 0, n1, best);

  std::vector<int> owner(n2, -1);
  for (int i = 0; i < n1; ++i) {
    const BestTwo& b = best[i];
    if (b.bestIdx < 0 || b.best > options.maxDistance) continue;
    if (b.second != INT_MAX && !(static_cast<float>(b.best) < options.nnRatio * static_cast<float>(b.second)))
      continue;
    int& o = owner[b.bestIdx];
    if (o < 0 || b.best < best[o].best) o = i;  // the closest frame-1 keypoint keeps it
  }
  std::vector<uint8_t> keep(n1, 0);
  for (int j = 0; j < n2; ++j)
    if (owner[j] >= 0) keep[owner[j]] = 1;

  if (options.checkOrientation) {
    RotationHistogram hist;
    for (int i = 0; i < n1; ++i)
      if (keep[i]) hist.add(keypoints1[i].angle, keypoints2[best[i].bestIdx].angle, i);
    for (int i : hist.inconsistent()) keep[i] = 0;
  }
  for (int i = 0; i < n1; ++i)
    if (keep[i]) out.emplace_back(i, best[i].bestIdx, static_cast<float>(best[i].best));
  return out;
}

}  // namespace interpslam
