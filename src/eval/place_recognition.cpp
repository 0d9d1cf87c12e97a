#include "eval/place_recognition.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "util/error.hpp"
#include "vocabulary/keyframe_database.hpp"

namespace interpslam {

void PlaceRecognitionOptions::validate() const {
  auto positive = [](double v, const char* name) {
    if (!(std::isfinite(v) && v > 0)) throw Error(std::string("place recognition: ") + name + " must be positive");
  };
  if (!(std::isfinite(excludeSeconds) && excludeSeconds >= 0))
    throw Error("place recognition: excludeSeconds must be 0 or more");
  positive(maxDistance, "maxDistance");
  positive(maxAngleDeg, "maxAngleDeg");
}

namespace {

bool samePlace(const SE3& a, const SE3& b, double maxDistance, double cosMaxAngle) {
  if ((a.t - b.t).norm() > maxDistance) return false;
  return a.R.col(2).dot(b.R.col(2)) >= cosMaxAngle;  // the optical axes (camera z) in the world
}

}  // namespace

PlaceRecognitionResult evaluatePlaceRecognition(const std::vector<PlaceSample>& samples,
                                                const PlaceRecognitionOptions& options) {
  options.validate();
  for (std::size_t i = 1; i < samples.size(); ++i)
    if (!(samples[i].timestamp > samples[i - 1].timestamp))
      throw Error("place recognition: sample timestamps must increase (sample " + std::to_string(i) + ")");
  const double cosMax = std::cos(options.maxAngleDeg * std::numbers::pi / 180.0);
  PlaceRecognitionResult r;
  KeyframeDatabase db;
  std::size_t added = 0;  // samples [0, added) are in the database
  for (std::size_t q = 0; q < samples.size(); ++q) {
    while (added < q && samples[added].timestamp < samples[q].timestamp - options.excludeSeconds)
      db.add(static_cast<KeyframeDatabase::Id>(added), samples[added].bow), ++added;
    if (added == 0) continue;
    PlaceQuery pq;
    pq.query = q;
    for (std::size_t j = 0; j < added && !pq.revisit; ++j)
      pq.revisit = samePlace(samples[j].T_wc, samples[q].T_wc, options.maxDistance, cosMax);
    const auto best = db.query(samples[q].bow, 1);
    if (!best.empty()) {
      pq.hasResult = true;
      pq.best = static_cast<std::size_t>(best.front().first);
      pq.score = best.front().second;
      pq.correct = samePlace(samples[pq.best].T_wc, samples[q].T_wc, options.maxDistance, cosMax);
    }
    r.revisits += pq.revisit;
    r.correct += pq.correct;
    r.queries.push_back(pq);
  }
  const auto withResult = static_cast<std::size_t>(
      std::count_if(r.queries.begin(), r.queries.end(), [](const PlaceQuery& p) { return p.hasResult; }));
  r.precisionAtOne = withResult ? static_cast<double>(r.correct) / withResult : 0.0;
  r.recallAtOne = r.revisits ? static_cast<double>(r.correct) / r.revisits : 0.0;
  // accept the queries best score first; stop before the first wrong place
  std::vector<const PlaceQuery*> byScore;
  for (const PlaceQuery& p : r.queries)
    if (p.hasResult) byScore.push_back(&p);
  std::stable_sort(byScore.begin(), byScore.end(), [](const PlaceQuery* a, const PlaceQuery* b) { return a->score > b->score; });
  std::size_t accepted = 0;
  for (std::size_t i = 0; i < byScore.size(); ++i) {
    if (!byScore[i]->correct) break;
    ++accepted;
    r.fullPrecisionThreshold = byScore[i]->score;
  }
  r.recallAtFullPrecision = r.revisits ? static_cast<double>(accepted) / r.revisits : 0.0;
  return r;
}

}  // namespace interpslam
