#pragma once
// An inverted-index database of bag-of-words vectors under generic ids (DBoW2's / ORB-SLAM2's
// KeyFrameDatabase without the keyframes): for each word, the ids whose vector contains it. A query
// only visits the entries that share a word with it. Independent of KeyFrame; the SLAM side wraps it.
#include <cstdint>
#include <unordered_map>
#include <utility>
#include <vector>

#include "vocabulary/vocabulary.hpp"

namespace interpslam {

class KeyframeDatabase {
 public:
  using Id = uint64_t;

  // Adds (or replaces) the vector of an id.
  void add(Id id, const BowVector& bow);
  // Removes an id; unknown ids are ignored.
  void erase(Id id);
  void clear();
  bool contains(Id id) const { return entries_.count(id) > 0; }
  std::size_t size() const { return entries_.size(); }

  // The entries sharing at least one word with bow and scoring >= minScore (Vocabulary::score), best
  // first, ties by ascending id; at most maxResults of them (0: all). Throws Error for maxResults < 0.
  std::vector<std::pair<Id, double>> query(const BowVector& bow, int maxResults, double minScore = 0.0) const;

  // For each entry sharing a word with bow, how many words it shares, sorted by id (ORB-SLAM2 keeps
  // candidates with at least 80% of the best count before scoring).
  std::vector<std::pair<Id, int>> sharedWords(const BowVector& bow) const;

 private:
  struct Posting {
    Id id;
    double weight;  // the entry's weight of the word, so a query scores without visiting the entries
  };
  // shared-word count and partial L1 score (DBoW2's sum over shared words of |a-b| - |a| - |b|) per id
  std::unordered_map<Id, std::pair<int, double>> accumulate(const BowVector& bow) const;

  std::unordered_map<Id, BowVector> entries_;
  std::unordered_map<WordId, std::vector<Posting>> inverted_;
};

}  // namespace interpslam
