#pragma once
// A bag-of-words vocabulary of ORB descriptors in the manner of DBoW2 (as ORB-SLAM2 uses it): a
// hierarchical k-means tree (branching factor k, depth L) whose leaves are the words, each with an
// IDF weight. transform() turns an image's descriptors into a TF-IDF BowVector (L1-normalised) and
// a FeatureVector (direct index: for each node levelsUp above the leaves, the features under it).
//
// Nodes are numbered 0 (the root, no descriptor) to nodeCount() - 1, parents before children and the
// children of a node in order; word ids number the leaves 0.. in node order. This is the numbering of
// DBoW2's text file (ORBvoc.txt), so a vocabulary read from it gives the same words as DBoW2.
//
// Files: the DBoW2 text layout (".txt") and our binary layout "ISVOC1" (anything else), described at
// saveText() / saveBinary(). load() tells them apart by content.
#include <cstdint>
#include <filesystem>
#include <functional>
#include <map>
#include <opencv2/core.hpp>
#include <string>
#include <vector>

namespace interpslam {

// The vocabulary shipped under models/ (scripts/train-vocabulary.sh; util/shipped_file.hpp finds it).
inline constexpr const char* kShippedVocabulary = "orb-vocabulary-k10l5.isvoc";

using WordId = uint32_t;
using NodeId = uint32_t;
// word -> TF-IDF weight, sorted by word id (DBoW2's BowVector)
using BowVector = std::map<WordId, double>;
// node (levelsUp above the leaves) -> indices of the features (descriptor rows) under it
using FeatureVector = std::map<NodeId, std::vector<unsigned>>;

// Called during training with (work done, total work); the units are descriptor-levels.
using VocabularyProgress = std::function<void(std::size_t done, std::size_t total)>;

enum class VocabularyFormat { Text, Binary };

class Vocabulary {
 public:
  static constexpr int kMinBranching = 2, kMaxBranching = 64;
  static constexpr int kMinDepth = 1, kMaxDepth = 8;
  // Lloyd iterations per node after k-means++ seeding (fewer when the assignment stops changing).
  static constexpr int kLloydIterations = 10;

  Vocabulary() = default;

  // Trains on the descriptors of a set of images (each an N x 32 CV_8U matrix; empty ones are
  // allowed). Deterministic for a seed. IDF = log(N_images / n_images_containing_word), counted by
  // transforming the training descriptors. Throws Error for k outside 2..64, L outside 1..8, a
  // matrix of another shape or type, or no descriptors at all.
  static Vocabulary train(const std::vector<cv::Mat>& descriptorsPerImage, int k, int L, uint64_t seed,
                          const VocabularyProgress& progress = {});
  // The same with one 1 x 32 CV_8U matrix per descriptor.
  static Vocabulary train(const std::vector<std::vector<cv::Mat>>& descriptorsPerImage, int k, int L,
                          uint64_t seed, const VocabularyProgress& progress = {});

  // Reads either format (binary when the file starts with the ISVOC1 magic, text otherwise).
  // Throws Error naming the file: missing, not a vocabulary, truncated, malformed node lines, a
  // parent that does not exist or is a leaf, values out of range.
  static Vocabulary load(const std::filesystem::path& path, VocabularyFormat* format = nullptr);
  static Vocabulary loadText(const std::filesystem::path& path);
  static Vocabulary loadBinary(const std::filesystem::path& path);

  // Writes by extension: ".txt" (any case) is text, anything else binary. Atomic (AtomicFile).
  void save(const std::filesystem::path& path) const;
  static VocabularyFormat formatForPath(const std::filesystem::path& path);
  // DBoW2 text: "k L scoring weighting" (scoring 0 = L1, weighting 0 = TF-IDF), then one line per node
  // after the root: "parent isLeaf d0 ... d31 weight" (bytes in decimal, weight the IDF of a leaf).
  void saveText(const std::filesystem::path& path) const;
  // Binary, little-endian: "ISVOC1\0\0", uint32 version (1), uint32 k, uint32 L, uint32 node count
  // (without the root), then per node 45 bytes: uint32 parent, uint8 isLeaf, 32 descriptor bytes,
  // float64 weight.
  void saveBinary(const std::filesystem::path& path) const;

  bool empty() const { return words_.empty(); }
  int branching() const { return k_; }
  int depth() const { return L_; }
  std::size_t nodeCount() const { return parent_.size(); }  // including the root
  std::size_t wordCount() const { return words_.size(); }

  NodeId parent(NodeId node) const { return parent_[node]; }
  bool isLeaf(NodeId node) const { return nodeWord_[node] >= 0; }
  const uint8_t* descriptor(NodeId node) const { return &desc_[std::size_t(node) * 32]; }
  double nodeWeight(NodeId node) const { return weight_[node]; }
  NodeId wordNode(WordId word) const { return words_[word]; }
  double wordWeight(WordId word) const { return weight_[words_[word]]; }
  // Children of a node, in order.
  std::pair<const NodeId*, const NodeId*> children(NodeId node) const {
    return {children_.data() + childBegin_[node], children_.data() + childBegin_[node + 1]};
  }

  // (The accessors and this transform() assume a non-empty vocabulary; the cv::Mat ones check.)
  // The word of one 32-byte descriptor: from the root, the nearest child (Hamming; the first on a
  // tie) until a leaf. With nodeAtLevel, also the node on that path at depth L - levelsUp (the root
  // when that is <= 0, the leaf when the path ends above it).
  WordId transform(const uint8_t* descriptor, NodeId* nodeAtLevel = nullptr, int levelsUp = 0) const;
  // TF-IDF BowVector, L1-normalised (empty when no descriptor lands on a word of weight > 0; words of
  // weight 0 are left out as DBoW2 does). descriptors: N x 32 CV_8U.
  BowVector transform(const cv::Mat& descriptors) const;
  // Both vectors at once; features on words of weight 0 are left out of the FeatureVector too.
  void transform(const cv::Mat& descriptors, BowVector& bow, FeatureVector& features, int levelsUp) const;

  // DBoW2's L1 score of two L1-normalised vectors: 1 - 0.5 * sum |a_i - b_i|, in [0, 1].
  static double score(const BowVector& a, const BowVector& b);

  // One line: "k=10 L=6 words=... nodes=...".
  std::string summary() const;

 private:
  // Builds children and words from parent_ and the leaf flags and checks the tree shape (throws
  // Error naming `source`).
  void finalize(const std::vector<uint8_t>& leaf, const std::string& source);
  static Vocabulary parseText(const std::string& text, const std::string& source);
  static Vocabulary parseBinary(const std::string& data, const std::string& source);

  int k_ = 0, L_ = 0;
  std::vector<NodeId> parent_;        // parent_[0] = 0 for the root
  std::vector<uint8_t> desc_;         // nodeCount * 32
  std::vector<double> weight_;        // IDF for leaves, 0 for inner nodes
  std::vector<uint32_t> childBegin_;  // CSR: children of n are children_[childBegin_[n] .. childBegin_[n+1])
  std::vector<NodeId> children_;
  std::vector<int32_t> nodeWord_;  // word id of a leaf, -1 for inner nodes
  std::vector<NodeId> words_;      // word id -> node
};

}  // namespace interpslam
