#pragma once
// Place recognition measured against ground truth, as in the place-recognition literature: each
// image of a sequence queries a bag-of-words database of the images taken before it (those of the
// last `excludeSeconds` left out, as loop closing leaves out the recent keyframes), and the best
// scoring one counts as correct when its camera is within `maxDistance` metres and `maxAngleDeg`
// degrees of viewing direction of the query's. From the queries' best scores: precision at every
// score threshold, the recall of the images that revisit a place, and the recall at 100 % precision
// (the most a loop detector could accept without one false place). bench/place_recognition.cpp
// runs it on renders the shipped vocabulary was not trained on (docs/measurements.md "Place
// recognition").
#include <cstddef>
#include <vector>

#include "geometry/se3.hpp"
#include "vocabulary/vocabulary.hpp"

namespace interpslam {

struct PlaceSample {
  double timestamp = 0.0;
  SE3 T_wc;
  BowVector bow;
};

struct PlaceRecognitionOptions {
  double excludeSeconds = 3.0;  // database images this recent are not candidates
  double maxDistance = 0.5;     // metres between the camera centres of the same place
  double maxAngleDeg = 30.0;    // degrees between their optical axes
  // Throws Error naming the field when excludeSeconds is negative or another value is not positive
  // (or a value is not finite).
  void validate() const;
};

struct PlaceQuery {
  std::size_t query = 0;     // index into the samples
  std::size_t best = 0;      // the best-scoring database image (valid when hasResult)
  double score = 0.0;        // its score (Vocabulary::score)
  bool hasResult = false;    // the database shared a word with the query
  bool correct = false;      // best is the same place
  bool revisit = false;      // some database image is the same place
};

struct PlaceRecognitionResult {
  std::vector<PlaceQuery> queries;  // one per sample that had a database (timestamp order)
  std::size_t revisits = 0;         // queries with a same-place image in their database
  std::size_t correct = 0;          // queries whose best image is the same place
  double precisionAtOne = 0.0;      // correct / queries with a result
  double recallAtOne = 0.0;         // correct / revisits
  // Recall of the revisits at the lowest score threshold that admits no wrong place (0 when the
  // best-scoring query is already wrong), and that threshold.
  double recallAtFullPrecision = 0.0;
  double fullPrecisionThreshold = 0.0;
};

// Samples must be in increasing timestamp order (throws Error otherwise).
PlaceRecognitionResult evaluatePlaceRecognition(const std::vector<PlaceSample>& samples,
                                                const PlaceRecognitionOptions& options = {});

}  // namespace interpslam
