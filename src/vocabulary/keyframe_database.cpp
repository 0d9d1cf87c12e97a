#include "vocabulary/keyframe_database.hpp"

#include <algorithm>
#include <cmath>
#include <string>

#include "util/error.hpp"

namespace interpslam {

void KeyframeDatabase::add(Id id, const BowVector& bow) {
  erase(id);
  auto& stored = entries_[id];
  stored = bow;
  for (const auto& [word, weight] : stored) inverted_[word].push_back({id, weight});
}

void KeyframeDatabase::erase(Id id) {
  auto it = entries_.find(id);
  if (it == entries_.end()) return;
  for (const auto& [word, weight] : it->second) {
    auto list = inverted_.find(word);
    if (list == inverted_.end()) continue;
    auto& ids = list->second;
    ids.erase(std::remove_if(ids.begin(), ids.end(), [id](const Posting& p) { return p.id == id; }),
              ids.end());
    if (ids.empty()) inverted_.erase(list);
  }
  entries_.erase(it);
}

void KeyframeDatabase::clear() {
  entries_.clear();
  inverted_.clear();
}

std::unordered_map<KeyframeDatabase::Id, std::pair<int, double>> KeyframeDatabase::accumulate(
    const BowVector& bow) const {
  std::unordered_map<Id, std::pair<int, double>> acc;
  for (const auto& [word, q] : bow) {
    auto list = inverted_.find(word);
    if (list == inverted_.end()) continue;
    for (const Posting& p : list->second) {
      auto& a = acc[p.id];
      ++a.first;
      a.second += std::abs(q - p.weight) - std::abs(q) - std::abs(p.weight);
    }
  }
  return acc;
}

std::vector<std::pair<KeyframeDatabase::Id, int>> KeyframeDatabase::sharedWords(const BowVector& bow) const {
  std::vector<std::pair<Id, int>> out;
  for (const auto& [id, a] : accumulate(bow)) out.emplace_back(id, a.first);
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<std::pair<KeyframeDatabase::Id, double>> KeyframeDatabase::query(const BowVector& bow,
                                                                             int maxResults,
                                                                             double minScore) const {
  if (maxResults < 0)
    throw Error("keyframe database: maxResults must be >= 0 (got " + std::to_string(maxResults) + ")");
  std::vector<std::pair<Id, double>> out;
  // the inverted file visits the shared words in ascending word order, as Vocabulary::score does, so
  // the scores are the same to the last bit
  for (const auto& [id, a] : accumulate(bow)) {
    double s = -a.second / 2.0;
    if (s >= minScore) out.emplace_back(id, s);
  }
  std::sort(out.begin(), out.end(), [](const auto& x, const auto& y) {
    return x.second != y.second ? x.second > y.second : x.first < y.first;
  });
  if (maxResults > 0 && out.size() > static_cast<std::size_t>(maxResults))
    out.resize(static_cast<std::size_t>(maxResults));
  return out;
}

}  // namespace interpslam
