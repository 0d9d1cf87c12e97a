#include "vocabulary/vocabulary.hpp"

#include <algorithm>
#include <array>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <deque>
#include <memory>

#include "features/descriptor_distance.hpp"
#include "util/atomic_file.hpp"
#include "util/error.hpp"
#include "util/splitmix64.hpp"

namespace interpslam {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'I', 'S', 'V', 'O', 'C', '1', '\0', '\0'};
constexpr uint32_t kBinaryVersion = 1;
constexpr std::size_t kBinaryHeader = 8 + 4 * 4;
constexpr std::size_t kBinaryRecord = 4 + 1 + kDescriptorBytes + 8;

using Descriptor = std::array<uint8_t, kDescriptorBytes>;

using Rng = SplitMix64;  // a fixed algorithm: a seed trains the same tree with any standard library

struct Clustering {
  std::vector<Descriptor> centroids;
  std::vector<std::vector<uint32_t>> groups;  // members of each centroid, none empty
};

// One k-means step of the hierarchy on the descriptors `members` (row indices into data).
Clustering clusterNode(const uint8_t* data, const std::vector<uint32_t>& members, int k, Rng& rng) {
  const std::size_t n = members.size();
  auto row = [&](uint32_t m) { return data + std::size_t(m) * kDescriptorBytes; };
  Clustering out;
  if (n <= static_cast<std::size_t>(k)) {
    // No clustering needed: every distinct descriptor is its own child (DBoW2 does the same). Identical
    // ones are merged, since a second child with the same descriptor could never win a transform().
    std::vector<uint32_t> sorted = members;
    std::stable_sort(sorted.begin(), sorted.end(), [&](uint32_t a, uint32_t b) {
      return std::memcmp(row(a), row(b), kDescriptorBytes) < 0;
    });
    for (uint32_t m : sorted) {
      if (out.groups.empty() || std::memcmp(out.centroids.back().data(), row(m), kDescriptorBytes) != 0) {
        out.centroids.emplace_back();
        std::memcpy(out.centroids.back().data(), row(m), kDescriptorBytes);
        out.groups.emplace_back();
      }
      out.groups.back().push_back(m);
    }
    return out;
  }

  // k-means++ seeding: each next seed with probability proportional to the squared distance to the
  // nearest seed so far. Stops early when every descriptor coincides with a seed.
  std::vector<Descriptor> centers;
  std::vector<uint32_t> nearest(n);
  auto addCenter = [&](uint32_t m) {
    centers.emplace_back();
    std::memcpy(centers.back().data(), row(m), kDescriptorBytes);
  };
  addCenter(members[rng.below(n)]);
  for (std::size_t i = 0; i < n; ++i) nearest[i] = descriptorDistance(row(members[i]), centers[0].data());
  while (centers.size() < static_cast<std::size_t>(k)) {
    uint64_t sum = 0;
    for (uint32_t d : nearest) sum += uint64_t(d) * d;
    if (sum == 0) break;
    uint64_t r = rng.below(sum);
    std::size_t pick = 0;
    for (uint64_t acc = 0; pick < n; ++pick) {
      acc += uint64_t(nearest[pick]) * nearest[pick];
      if (acc > r) break;
    }
    addCenter(members[pick]);
    for (std::size_t i = 0; i < n; ++i)
      nearest[i] = std::min<uint32_t>(nearest[i], descriptorDistance(row(members[i]), centers.back().data()));
  }

  const std::size_t c = centers.size();
  std::vector<uint32_t> assign(n, 0);
  // Nearest centroid, the first on a tie: the same rule as transform(), so that after the final
  // assignment each training descriptor descends the tree exactly the way it was clustered.
  auto assignAll = [&] {
    bool changed = false;
    for (std::size_t i = 0; i < n; ++i) {
      const uint8_t* d = row(members[i]);
      uint32_t best = 0;
      int bestD = descriptorDistance(d, centers[0].data());
      for (std::size_t j = 1; j < c; ++j) {
        int dj = descriptorDistance(d, centers[j].data());
        if (dj < bestD) bestD = dj, best = static_cast<uint32_t>(j);
      }
      changed |= best != assign[i];
      assign[i] = best;
    }
    return changed;
  };
  std::vector<uint32_t> bitCount(c * 256), size(c);
  // Binary centroid: per-bit majority vote (a bit is set when at least half the members set it, as
  // DBoW2's FORB::meanValue). An emptied cluster keeps its centroid.
  auto updateCentroids = [&] {
    std::fill(bitCount.begin(), bitCount.end(), 0u);
    std::fill(size.begin(), size.end(), 0u);
    for (std::size_t i = 0; i < n; ++i) {
      const uint8_t* d = row(members[i]);
      uint32_t* counts = &bitCount[std::size_t(assign[i]) * 256];
      ++size[assign[i]];
      for (int b = 0; b < kDescriptorBytes; ++b)
        for (int bit = 0; bit < 8; ++bit) counts[b * 8 + bit] += (d[b] >> bit) & 1u;
    }
    for (std::size_t j = 0; j < c; ++j) {
      if (size[j] == 0) continue;
      const uint32_t* counts = &bitCount[j * 256];
      for (int b = 0; b < kDescriptorBytes; ++b) {
        uint8_t v = 0;
        for (int bit = 0; bit < 8; ++bit)
          if (2 * counts[b * 8 + bit] >= size[j]) v |= uint8_t(1u << bit);
        centers[j][b] = v;
      }
    }
  };
  assignAll();
  for (int it = 0; it < Vocabulary::kLloydIterations; ++it) {
    updateCentroids();
    if (!assignAll()) break;
  }

  std::vector<int> groupOf(c, -1);
  for (std::size_t i = 0; i < n; ++i) {
    uint32_t j = assign[i];
    if (groupOf[j] < 0) {
      groupOf[j] = static_cast<int>(out.groups.size());
      out.groups.emplace_back();
      out.centroids.push_back(centers[j]);
    }
    out.groups[groupOf[j]].push_back(members[i]);
  }
  // Children in centroid order (deterministic and independent of which member came first).
  std::vector<std::size_t> order(out.groups.size());
  std::vector<uint32_t> centerOfGroup(out.groups.size());
  for (std::size_t j = 0; j < c; ++j)
    if (groupOf[j] >= 0) centerOfGroup[groupOf[j]] = static_cast<uint32_t>(j);
  for (std::size_t g = 0; g < order.size(); ++g) order[g] = g;
  std::sort(order.begin(), order.end(),
            [&](std::size_t a, std::size_t b) { return centerOfGroup[a] < centerOfGroup[b]; });
  Clustering sorted;
  for (std::size_t g : order) {
    sorted.centroids.push_back(out.centroids[g]);
    sorted.groups.push_back(std::move(out.groups[g]));
  }
  return sorted;
}

bool allIdentical(const uint8_t* data, const std::vector<uint32_t>& members) {
  for (std::size_t i = 1; i < members.size(); ++i)
    if (std::memcmp(data + std::size_t(members[0]) * kDescriptorBytes,
                    data + std::size_t(members[i]) * kDescriptorBytes, kDescriptorBytes) != 0)
      return false;
  return true;
}

void checkShape(int k, int L) {
  if (k < Vocabulary::kMinBranching || k > Vocabulary::kMaxBranching)
    throw Error("vocabulary: branching factor k must be in 2..64 (got " + std::to_string(k) + ")");
  if (L < Vocabulary::kMinDepth || L > Vocabulary::kMaxDepth)
    throw Error("vocabulary: depth L must be in 1..8 (got " + std::to_string(L) + ")");
}

std::string readWholeFile(const fs::path& path) {
  std::unique_ptr<FILE, int (*)(FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw Error(path.string(), std::string("cannot open: ") + std::strerror(errno));
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw Error(path.string(), "is a directory, not a vocabulary file");
  std::fseek(f.get(), 0, SEEK_END);
  long size = std::ftell(f.get());
  std::fseek(f.get(), 0, SEEK_SET);
  if (size < 0) throw Error(path.string(), "cannot read");
  std::string data(static_cast<std::size_t>(size), '\0');
  if (size > 0 && std::fread(data.data(), 1, data.size(), f.get()) != data.size())
    throw Error(path.string(), "read failed");
  return data;
}

bool hasMagic(const std::string& data) {
  return data.size() >= sizeof kMagic && std::memcmp(data.data(), kMagic, sizeof kMagic) == 0;
}

uint32_t getU32(const char* p) {
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  return uint32_t(u[0]) | uint32_t(u[1]) << 8 | uint32_t(u[2]) << 16 | uint32_t(u[3]) << 24;
}
void putU32(std::string& out, uint32_t v) {
  for (int i = 0; i < 4; ++i) out.push_back(static_cast<char>((v >> (8 * i)) & 0xFF));
}
double getF64(const char* p) {
  uint64_t bits = 0;
  const auto* u = reinterpret_cast<const unsigned char*>(p);
  for (int i = 7; i >= 0; --i) bits = bits << 8 | u[i];
  return std::bit_cast<double>(bits);
}
void putF64(std::string& out, double v) {
  uint64_t bits = std::bit_cast<uint64_t>(v);
  for (int i = 0; i < 8; ++i) out.push_back(static_cast<char>((bits >> (8 * i)) & 0xFF));
}

bool validWeight(double w) { return std::isfinite(w) && w >= 0.0; }

std::string shortText(std::string_view t) {
  return std::string(t.size() > 20 ? t.substr(0, 20) : t) + (t.size() > 20 ? "..." : "");
}

}  // namespace

// ---------------------------------------------------------------- training

Vocabulary Vocabulary::train(const std::vector<cv::Mat>& descriptorsPerImage, int k, int L, uint64_t seed,
                             const VocabularyProgress& progress) {
  checkShape(k, L);
  std::size_t total = 0;
  for (std::size_t i = 0; i < descriptorsPerImage.size(); ++i) {
    const cv::Mat& d = descriptorsPerImage[i];
    if (d.empty()) continue;
    if (d.type() != CV_8U || d.cols != kDescriptorBytes || d.dims != 2)
      throw Error("vocabulary training: descriptors of image " + std::to_string(i) +
                  " must be N x 32 CV_8U (got " + std::to_string(d.rows) + " x " + std::to_string(d.cols) +
                  " of type " + std::to_string(d.type()) + ")");
    total += static_cast<std::size_t>(d.rows);
  }
  if (total == 0) throw Error("vocabulary training: no descriptors to train on");
  if (total > std::size_t(UINT32_MAX)) throw Error("vocabulary training: too many descriptors");

  // One contiguous copy of all descriptors; the tree is built on row indices into it.
  std::vector<uint8_t> data(total * kDescriptorBytes);
  std::vector<uint32_t> imageOf(total);
  {
    std::size_t r = 0;
    for (std::size_t i = 0; i < descriptorsPerImage.size(); ++i) {
      const cv::Mat& d = descriptorsPerImage[i];
      for (int y = 0; y < d.rows; ++y, ++r) {
        std::memcpy(&data[r * kDescriptorBytes], d.ptr<uint8_t>(y), kDescriptorBytes);
        imageOf[r] = static_cast<uint32_t>(i);
      }
    }
  }

  Vocabulary v;
  v.k_ = k;
  v.L_ = L;
  std::vector<uint8_t> leaf;
  auto newNode = [&](NodeId parent, const uint8_t* descriptor, bool isLeaf) {
    v.parent_.push_back(parent);
    v.desc_.insert(v.desc_.end(), descriptor, descriptor + kDescriptorBytes);
    v.weight_.push_back(0.0);
    leaf.push_back(isLeaf ? 1 : 0);
    return static_cast<NodeId>(v.parent_.size() - 1);
  };
  const Descriptor zero{};
  newNode(0, zero.data(), false);

  // Breadth first, so that nodes are numbered parents before children with siblings together (the
  // numbering of the text format).
  struct Task {
    NodeId node;
    int depth;
    std::vector<uint32_t> members;
  };
  std::deque<Task> queue;
  {
    std::vector<uint32_t> all(total);
    for (std::size_t i = 0; i < total; ++i) all[i] = static_cast<uint32_t>(i);
    queue.push_back({0, 0, std::move(all)});
  }
  // Progress in descriptor-levels: a descriptor counts once per level it is clustered at, and the
  // levels it skips by ending in a shallower leaf are counted when that leaf is made.
  const std::size_t work = total * static_cast<std::size_t>(L);
  std::size_t done = 0;
  while (!queue.empty()) {
    Task t = std::move(queue.front());
    queue.pop_front();
    // Per-node generators, so that the tree does not depend on the order the nodes are processed in.
    Rng rng{seed ^ (0xD1B54A32D192ED03ull * (uint64_t(t.node) + 1))};
    Clustering c = clusterNode(data.data(), t.members, k, rng);
    done += t.members.size();
    if (c.groups.size() < 2 && t.node != 0) {
      // Degenerate split (it can happen when the majority-vote centroids drift together): this node
      // becomes a word instead of getting a single child.
      leaf[t.node] = 1;
      done += t.members.size() * static_cast<std::size_t>(L - t.depth - 1);
    } else {
      for (std::size_t g = 0; g < c.groups.size(); ++g) {
        const int childDepth = t.depth + 1;
        const bool isLeaf =
            childDepth >= L || c.groups[g].size() < 2 || allIdentical(data.data(), c.groups[g]);
        NodeId child = newNode(t.node, c.centroids[g].data(), isLeaf);
        if (isLeaf)
          done += c.groups[g].size() * static_cast<std::size_t>(L - childDepth);
        else
          queue.push_back({child, childDepth, std::move(c.groups[g])});
      }
    }
    if (progress) progress(done, work);
  }
  v.finalize(leaf, "vocabulary training");

  // IDF from the training images: a word's weight is log(N / n), n the images with a descriptor on it.
  const std::size_t images = descriptorsPerImage.size();
  std::vector<uint32_t> imagesWith(v.words_.size(), 0);
  std::vector<uint32_t> lastImage(v.words_.size(), UINT32_MAX);
  for (std::size_t r = 0; r < total; ++r) {
    WordId w = v.transform(&data[r * kDescriptorBytes]);
    if (lastImage[w] != imageOf[r]) {
      lastImage[w] = imageOf[r];
      ++imagesWith[w];
    }
  }
  for (std::size_t w = 0; w < v.words_.size(); ++w)
    // every leaf holds training descriptors, so n > 0; guard anyway (an unseen word carries no weight)
    v.weight_[v.words_[w]] = imagesWith[w] > 0 ? std::log(double(images) / double(imagesWith[w])) : 0.0;
  if (progress) progress(work, work);
  return v;
}

Vocabulary Vocabulary::train(const std::vector<std::vector<cv::Mat>>& descriptorsPerImage, int k, int L,
                             uint64_t seed, const VocabularyProgress& progress) {
  std::vector<cv::Mat> mats;
  mats.reserve(descriptorsPerImage.size());
  for (std::size_t i = 0; i < descriptorsPerImage.size(); ++i) {
    const auto& rows = descriptorsPerImage[i];
    cv::Mat m(static_cast<int>(rows.size()), kDescriptorBytes, CV_8U);
    for (std::size_t j = 0; j < rows.size(); ++j) {
      const cv::Mat& d = rows[j];
      if (d.type() != CV_8U || d.rows != 1 || d.cols != kDescriptorBytes)
        throw Error("vocabulary training: descriptor " + std::to_string(j) + " of image " +
                    std::to_string(i) + " must be 1 x 32 CV_8U");
      d.copyTo(m.row(static_cast<int>(j)));
    }
    mats.push_back(std::move(m));
  }
  return train(mats, k, L, seed, progress);
}

// ---------------------------------------------------------------- tree

void Vocabulary::finalize(const std::vector<uint8_t>& leaf, const std::string& source) {
  const std::size_t n = parent_.size();
  if (n < 2) throw Error(source, "vocabulary has no words");
  childBegin_.assign(n + 1, 0);
  for (std::size_t i = 1; i < n; ++i) ++childBegin_[parent_[i] + 1];
  for (std::size_t i = 0; i < n; ++i) childBegin_[i + 1] += childBegin_[i];
  children_.assign(n - 1, 0);
  {
    std::vector<uint32_t> fill(childBegin_.begin(), childBegin_.end() - 1);
    for (std::size_t i = 1; i < n; ++i) children_[fill[parent_[i]]++] = static_cast<NodeId>(i);
  }
  std::vector<uint8_t> depth(n, 0);
  nodeWord_.assign(n, -1);
  words_.clear();
  for (std::size_t i = 0; i < n; ++i) {
    const uint32_t count = childBegin_[i + 1] - childBegin_[i];
    if (i > 0) depth[i] = static_cast<uint8_t>(depth[parent_[i]] + 1);
    if (depth[i] > L_)
      throw Error(source, "node " + std::to_string(i) + " is at depth " + std::to_string(depth[i]) +
                              ", deeper than L = " + std::to_string(L_));
    if (count > static_cast<uint32_t>(k_))
      throw Error(source, "node " + std::to_string(i) + " has " + std::to_string(count) +
                              " children, more than k = " + std::to_string(k_));
    if (i > 0 && leaf[i]) {
      if (count > 0) throw Error(source, "node " + std::to_string(i) + " is marked a leaf but has children");
      nodeWord_[i] = static_cast<int32_t>(words_.size());
      words_.push_back(static_cast<NodeId>(i));
    } else if (count == 0) {
      throw Error(source, i == 0 ? std::string("the root has no children")
                                 : "node " + std::to_string(i) + " is not a leaf but has no children");
    }
  }
}

WordId Vocabulary::transform(const uint8_t* d, NodeId* nodeAtLevel, int levelsUp) const {
  const int target = L_ - levelsUp;
  NodeId node = 0;
  int level = 0;
  if (nodeAtLevel) *nodeAtLevel = 0;
  while (nodeWord_[node] < 0) {
    const NodeId* b = children_.data() + childBegin_[node];
    const NodeId* e = children_.data() + childBegin_[node + 1];
    NodeId best = *b;
    int bestD = descriptorDistance(d, descriptor(best));
    for (const NodeId* p = b + 1; p < e; ++p) {
      int dp = descriptorDistance(d, descriptor(*p));
      if (dp < bestD) bestD = dp, best = *p;
    }
    node = best;
    ++level;
    if (nodeAtLevel && level <= target) *nodeAtLevel = node;
  }
  return static_cast<WordId>(nodeWord_[node]);
}

static void checkDescriptors(const cv::Mat& descriptors) {
  if (!descriptors.empty() && (descriptors.type() != CV_8U || descriptors.cols != kDescriptorBytes))
    throw Error("vocabulary: descriptors must be N x 32 CV_8U (got " + std::to_string(descriptors.rows) +
                " x " + std::to_string(descriptors.cols) + " of type " + std::to_string(descriptors.type()) +
                ")");
}

static void normaliseL1(BowVector& bow) {
  double sum = 0;
  for (const auto& [w, v] : bow) sum += std::abs(v);
  if (sum > 0)
    for (auto& [w, v] : bow) v /= sum;
}

BowVector Vocabulary::transform(const cv::Mat& descriptors) const {
  checkDescriptors(descriptors);
  if (empty()) throw Error("vocabulary: transform() on an empty vocabulary");
  BowVector bow;
  for (int i = 0; i < descriptors.rows; ++i) {
    WordId w = transform(descriptors.ptr<uint8_t>(i));
    // TF-IDF: each occurrence adds the IDF; normalising afterwards turns counts into frequencies
    double idf = wordWeight(w);
    if (idf > 0) bow[w] += idf;
  }
  normaliseL1(bow);
  return bow;
}

void Vocabulary::transform(const cv::Mat& descriptors, BowVector& bow, FeatureVector& features,
                           int levelsUp) const {
  checkDescriptors(descriptors);
  if (empty()) throw Error("vocabulary: transform() on an empty vocabulary");
  if (levelsUp < 0) throw Error("vocabulary: levelsUp must be >= 0 (got " + std::to_string(levelsUp) + ")");
  bow.clear();
  features.clear();
  for (int i = 0; i < descriptors.rows; ++i) {
    NodeId node = 0;
    WordId w = transform(descriptors.ptr<uint8_t>(i), &node, levelsUp);
    double idf = wordWeight(w);
    if (idf > 0) {
      bow[w] += idf;
      features[node].push_back(static_cast<unsigned>(i));
    }
  }
  normaliseL1(bow);
}

double Vocabulary::score(const BowVector& a, const BowVector& b) {
  // Only shared words need visiting: for normalised vectors sum |a_i - b_i| over all words equals
  // 2 + sum over shared words of (|a_i - b_i| - |a_i| - |b_i|) (DBoW2's L1Scoring).
  double s = 0;
  auto ia = a.begin(), ib = b.begin();
  while (ia != a.end() && ib != b.end()) {
    if (ia->first < ib->first) {
      ++ia;
    } else if (ib->first < ia->first) {
      ++ib;
    } else {
      s += std::abs(ia->second - ib->second) - std::abs(ia->second) - std::abs(ib->second);
      ++ia, ++ib;
    }
  }
  return -s / 2.0;
}

std::string Vocabulary::summary() const {
  return "k=" + std::to_string(k_) + " L=" + std::to_string(L_) + " words=" + std::to_string(wordCount()) +
         " nodes=" + std::to_string(nodeCount());
}

// ---------------------------------------------------------------- files

VocabularyFormat Vocabulary::formatForPath(const fs::path& path) {
  std::string ext = path.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char ch) { return std::tolower(ch); });
  return ext == ".txt" ? VocabularyFormat::Text : VocabularyFormat::Binary;
}

Vocabulary Vocabulary::load(const fs::path& path, VocabularyFormat* format) {
  std::string data = readWholeFile(path);
  const bool binary = hasMagic(data);
  if (format) *format = binary ? VocabularyFormat::Binary : VocabularyFormat::Text;
  return binary ? parseBinary(data, path.string()) : parseText(data, path.string());
}

Vocabulary Vocabulary::loadText(const fs::path& path) {
  return parseText(readWholeFile(path), path.string());
}

Vocabulary Vocabulary::loadBinary(const fs::path& path) {
  return parseBinary(readWholeFile(path), path.string());
}

void Vocabulary::save(const fs::path& path) const {
  if (formatForPath(path) == VocabularyFormat::Text)
    saveText(path);
  else
    saveBinary(path);
}

Vocabulary Vocabulary::parseText(const std::string& text, const std::string& source) {
  // A hand-rolled tokenizer with from_chars: ORBvoc.txt has a million lines of 35 numbers, which
  // stream extraction reads several times slower.
  const char* p = text.data();
  const char* end = p + text.size();
  int lineNo = 0;
  constexpr int kMaxFields = 40;
  std::array<std::string_view, kMaxFields> fields;
  auto nextLine = [&](int& count) {
    const char* eol = static_cast<const char*>(std::memchr(p, '\n', static_cast<std::size_t>(end - p)));
    if (!eol) eol = end;
    count = 0;
    const char* q = p;
    while (q < eol) {
      while (q < eol && (*q == ' ' || *q == '\t' || *q == '\r')) ++q;
      if (q >= eol) break;
      const char* s = q;
      while (q < eol && *q != ' ' && *q != '\t' && *q != '\r') ++q;
      if (count < kMaxFields) fields[count] = std::string_view(s, static_cast<std::size_t>(q - s));
      ++count;
    }
    p = eol < end ? eol + 1 : end;
    ++lineNo;
  };
  auto toInt = [](std::string_view t, long long& v) {
    auto r = std::from_chars(t.data(), t.data() + t.size(), v);
    return r.ec == std::errc() && r.ptr == t.data() + t.size();
  };

  int count = 0;
  nextLine(count);
  long long hdr[4];
  if (count != 4 || !toInt(fields[0], hdr[0]) || !toInt(fields[1], hdr[1]) || !toInt(fields[2], hdr[2]) ||
      !toInt(fields[3], hdr[3]))
    throw Error(source,
                "not a vocabulary (the first line of a DBoW2 text vocabulary is 'k L scoring weighting', "
                "a binary one starts with ISVOC1)");
  if (hdr[0] < kMinBranching || hdr[0] > kMaxBranching)
    throw Error(source, 1, "branching factor k = " + std::to_string(hdr[0]) + " is not in 2..64");
  if (hdr[1] < kMinDepth || hdr[1] > kMaxDepth)
    throw Error(source, 1, "depth L = " + std::to_string(hdr[1]) + " is not in 1..8");
  if (hdr[2] != 0)
    throw Error(source, 1, "scoring type " + std::to_string(hdr[2]) + " is not supported (only 0, L1-norm)");
  if (hdr[3] != 0)
    throw Error(source, 1, "weighting type " + std::to_string(hdr[3]) + " is not supported (only 0, TF-IDF)");

  Vocabulary v;
  v.k_ = static_cast<int>(hdr[0]);
  v.L_ = static_cast<int>(hdr[1]);
  const std::size_t estimate = text.size() / 90;  // a typical node line is ~90 characters
  v.parent_.reserve(estimate);
  v.desc_.reserve(estimate * kDescriptorBytes);
  v.weight_.reserve(estimate);
  std::vector<uint8_t> leaf;
  leaf.reserve(estimate);
  v.parent_.push_back(0);
  v.desc_.resize(kDescriptorBytes, 0);
  v.weight_.push_back(0.0);
  leaf.push_back(0);
  while (p < end) {
    nextLine(count);
    if (count == 0) continue;  // blank lines (a trailing newline, CRLF leftovers) carry nothing
    const std::size_t node = v.parent_.size();
    if (count != 3 + kDescriptorBytes) {
      if (count < 3)
        throw Error(source, lineNo,
                    "node line has " + std::to_string(count) +
                        " fields; expected 'parent isLeaf d0 ... d31 weight' (35 fields)");
      throw Error(source, lineNo,
                  "descriptor has " + std::to_string(count - 3) +
                      " bytes, expected 32 (line: parent isLeaf d0 ... d31 weight)");
    }
    long long parent = 0, isLeaf = 0;
    if (!toInt(fields[0], parent) || parent < 0)
      throw Error(source, lineNo, "parent '" + shortText(fields[0]) + "' is not a node id");
    if (parent >= static_cast<long long>(node))
      throw Error(source, lineNo,
                  "parent " + std::to_string(parent) + " does not exist (this is node " +
                      std::to_string(node) + "; a parent must come before its children)");
    if (leaf[static_cast<std::size_t>(parent)])
      throw Error(source, lineNo, "parent " + std::to_string(parent) + " is a leaf");
    if (!toInt(fields[1], isLeaf) || (isLeaf != 0 && isLeaf != 1))
      throw Error(source, lineNo, "isLeaf '" + shortText(fields[1]) + "' is not 0 or 1");
    uint8_t bytes[kDescriptorBytes];
    for (int b = 0; b < kDescriptorBytes; ++b) {
      long long x = 0;
      if (!toInt(fields[2 + b], x) || x < 0 || x > 255)
        throw Error(source, lineNo,
                    "descriptor byte " + std::to_string(b) + " '" + shortText(fields[2 + b]) +
                        "' is not an integer in 0..255");
      bytes[b] = static_cast<uint8_t>(x);
    }
    double w = 0;
    std::string_view wt = fields[2 + kDescriptorBytes];
    auto r = std::from_chars(wt.data(), wt.data() + wt.size(), w);
    if (r.ec != std::errc() || r.ptr != wt.data() + wt.size() || !validWeight(w))
      throw Error(source, lineNo, "weight '" + shortText(wt) + "' is not a finite number >= 0");
    if (node > UINT32_MAX - 1) throw Error(source, lineNo, "too many nodes");
    v.parent_.push_back(static_cast<NodeId>(parent));
    v.desc_.insert(v.desc_.end(), bytes, bytes + kDescriptorBytes);
    v.weight_.push_back(w);
    leaf.push_back(static_cast<uint8_t>(isLeaf));
  }
  v.finalize(leaf, source);
  return v;
}

Vocabulary Vocabulary::parseBinary(const std::string& data, const std::string& source) {
  if (!hasMagic(data)) throw Error(source, "not an ISVOC1 vocabulary (bad magic)");
  if (data.size() < kBinaryHeader)
    throw Error(source, "truncated: " + std::to_string(data.size()) + " bytes, shorter than the " +
                            std::to_string(kBinaryHeader) + "-byte header");
  const char* h = data.data() + 8;
  const uint32_t version = getU32(h), k = getU32(h + 4), L = getU32(h + 8), nodes = getU32(h + 12);
  if (version != kBinaryVersion)
    throw Error(source, "unsupported ISVOC version " + std::to_string(version) + " (this build reads 1)");
  if (k < uint32_t(kMinBranching) || k > uint32_t(kMaxBranching))
    throw Error(source, "branching factor k = " + std::to_string(k) + " is not in 2..64");
  if (L < uint32_t(kMinDepth) || L > uint32_t(kMaxDepth))
    throw Error(source, "depth L = " + std::to_string(L) + " is not in 1..8");
  const uint64_t expected = kBinaryHeader + uint64_t(nodes) * kBinaryRecord;
  if (data.size() < expected)
    throw Error(source, "truncated: " + std::to_string(nodes) + " nodes need " + std::to_string(expected) +
                            " bytes, the file has " + std::to_string(data.size()));
  if (data.size() > expected)
    throw Error(source, std::to_string(data.size() - expected) + " unexpected bytes after the last node");
  if (nodes == UINT32_MAX) throw Error(source, "too many nodes");

  Vocabulary v;
  v.k_ = static_cast<int>(k);
  v.L_ = static_cast<int>(L);
  const std::size_t n = std::size_t(nodes) + 1;
  v.parent_.resize(n);
  v.desc_.resize(n * kDescriptorBytes);
  v.weight_.resize(n);
  std::vector<uint8_t> leaf(n, 0);
  v.parent_[0] = 0;
  std::memset(v.desc_.data(), 0, kDescriptorBytes);
  v.weight_[0] = 0.0;
  const char* rec = data.data() + kBinaryHeader;
  for (std::size_t i = 1; i < n; ++i, rec += kBinaryRecord) {
    const uint32_t parent = getU32(rec);
    const uint8_t isLeaf = static_cast<uint8_t>(rec[4]);
    if (parent >= i)
      throw Error(source, "node " + std::to_string(i) + ": parent " + std::to_string(parent) +
                              " does not exist (a parent must come before its children)");
    if (leaf[parent])
      throw Error(source, "node " + std::to_string(i) + ": parent " + std::to_string(parent) + " is a leaf");
    if (isLeaf > 1)
      throw Error(source,
                  "node " + std::to_string(i) + ": isLeaf " + std::to_string(isLeaf) + " is not 0 or 1");
    const double w = getF64(rec + 5 + kDescriptorBytes);
    if (!validWeight(w))
      throw Error(source, "node " + std::to_string(i) + ": weight is not a finite number >= 0");
    v.parent_[i] = parent;
    leaf[i] = isLeaf;
    std::memcpy(&v.desc_[i * kDescriptorBytes], rec + 5, kDescriptorBytes);
    v.weight_[i] = w;
  }
  v.finalize(leaf, source);
  return v;
}

void Vocabulary::saveText(const fs::path& path) const {
  if (empty()) throw Error(path.string(), "cannot save an empty vocabulary");
  std::string out;
  out.reserve(nodeCount() * 100);
  out += std::to_string(k_) + " " + std::to_string(L_) + " 0 0\n";
  char buf[64];
  for (std::size_t i = 1; i < nodeCount(); ++i) {
    out += std::to_string(parent_[i]);
    out += isLeaf(static_cast<NodeId>(i)) ? " 1" : " 0";
    const uint8_t* d = descriptor(static_cast<NodeId>(i));
    for (int b = 0; b < kDescriptorBytes; ++b) {
      out += ' ';
      out += std::to_string(d[b]);
    }
    // shortest representation that reads back to the same double: text -> binary -> text is exact
    auto r = std::to_chars(buf, buf + sizeof buf, weight_[i]);
    out += ' ';
    out.append(buf, r.ptr);
    out += '\n';
  }
  AtomicFile f(path);
  f.stream().write(out.data(), static_cast<std::streamsize>(out.size()));
  f.commit();
}

void Vocabulary::saveBinary(const fs::path& path) const {
  if (empty()) throw Error(path.string(), "cannot save an empty vocabulary");
  std::string out;
  out.reserve(kBinaryHeader + (nodeCount() - 1) * kBinaryRecord);
  out.append(kMagic, sizeof kMagic);
  putU32(out, kBinaryVersion);
  putU32(out, static_cast<uint32_t>(k_));
  putU32(out, static_cast<uint32_t>(L_));
  putU32(out, static_cast<uint32_t>(nodeCount() - 1));
  for (std::size_t i = 1; i < nodeCount(); ++i) {
    putU32(out, parent_[i]);
    out.push_back(isLeaf(static_cast<NodeId>(i)) ? 1 : 0);
    out.append(reinterpret_cast<const char*>(descriptor(static_cast<NodeId>(i))), kDescriptorBytes);
    putF64(out, weight_[i]);
  }
  AtomicFile f(path);
  f.stream().write(out.data(), static_cast<std::streamsize>(out.size()));
  f.commit();
}

}  // namespace interpslam
