#include "vocabulary/vocabulary.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <fstream>
#include <functional>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <random>
#include <set>
#include <sstream>

#include "features/descriptor_distance.hpp"
#include "test_support.hpp"
#include "util/error.hpp"
#include "vocabulary/keyframe_database.hpp"

using namespace interpslam;
using interpslam::test::errorOf;
using interpslam::test::readText;
using interpslam::test::runCli;
using interpslam::test::TempDir;
using interpslam::test::writeText;
namespace fs = std::filesystem;

namespace {

cv::Mat randomDescriptors(int n, std::mt19937& rng) {
  cv::Mat d(n, 32, CV_8U);
  for (int i = 0; i < n; ++i)
    for (int b = 0; b < 32; ++b) d.at<uint8_t>(i, b) = static_cast<uint8_t>(rng() & 0xFF);
  return d;
}

// A copy of `center` with `flips` distinct random bits flipped.
void noisyCopy(const uint8_t* center, uint8_t* out, int flips, std::mt19937& rng) {
  std::memcpy(out, center, 32);
  std::set<int> bits;
  while (static_cast<int>(bits.size()) < flips) bits.insert(static_cast<int>(rng() % 256));
  for (int bit : bits) out[bit / 8] ^= static_cast<uint8_t>(1u << (bit % 8));
}

// Four centres far apart in Hamming space (random 256-bit strings are ~128 bits apart; we insist on > 90).
cv::Mat fourCentres(std::mt19937& rng) {
  for (;;) {
    cv::Mat c = randomDescriptors(4, rng);
    bool ok = true;
    for (int i = 0; i < 4; ++i)
      for (int j = i + 1; j < 4; ++j) ok &= descriptorDistance(c, i, c, j) > 90;
    if (ok) return c;
  }
}

// An image whose descriptors are `perCluster` noisy copies (up to 6 flipped bits) of each listed centre.
cv::Mat imageFrom(const cv::Mat& centres, const std::vector<int>& clusters, int perCluster,
                  std::mt19937& rng) {
  cv::Mat d(static_cast<int>(clusters.size()) * perCluster, 32, CV_8U);
  int r = 0;
  for (int c : clusters)
    for (int i = 0; i < perCluster; ++i, ++r)
      noisyCopy(centres.ptr<uint8_t>(c), d.ptr<uint8_t>(r), static_cast<int>(rng() % 7), rng);
  return d;
}

std::string fileBytes(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream s;
  s << f.rdbuf();
  return s.str();
}

std::string descriptorText(int byte) {
  std::string s;
  for (int i = 0; i < 32; ++i) s += " " + std::to_string(byte);
  return s;
}

std::string nodeLine(const std::string& parentAndLeaf, int byte, const std::string& weight) {
  return parentAndLeaf + descriptorText(byte) + " " + weight + "\n";
}

// k=2 L=2 in DBoW2's layout: nodes 1 (all 0x00) and 2 (all 0xFF) under the root, leaves 3, 4 under 1 and
// 5, 6 under 2; the leaves are words 0..3.
std::string handWrittenText() {
  return "2 2 0 0\n" + nodeLine("0 0", 0, "0") + nodeLine("0 0", 255, "0") + nodeLine("1 1", 0, "0.5") +
         nodeLine("1 1", 3, "1.25") + nodeLine("2 1", 255, "2") + nodeLine("2 1", 252, "0.75");
}

cv::Mat constantDescriptor(int byte) { return cv::Mat(1, 32, CV_8U, cv::Scalar(byte)); }

std::vector<cv::Mat> randomImages(int images, int perImage, unsigned seed) {
  std::mt19937 rng(seed);
  std::vector<cv::Mat> out;
  for (int i = 0; i < images; ++i) out.push_back(randomDescriptors(perImage, rng));
  return out;
}

}  // namespace

// ---------------------------------------------------------------- training

TEST(VocabularyTrain, SeparatedClustersGetOneWordEach) {
  std::mt19937 rng(7);
  cv::Mat centres = fourCentres(rng);
  std::vector<cv::Mat> images;
  for (int i = 0; i < 6; ++i) images.push_back(imageFrom(centres, {0, 1, 2, 3}, 20, rng));
  Vocabulary voc = Vocabulary::train(images, 4, 1, 42);
  EXPECT_EQ(voc.branching(), 4);
  EXPECT_EQ(voc.depth(), 1);
  ASSERT_EQ(voc.wordCount(), 4u);
  EXPECT_EQ(voc.nodeCount(), 5u);
  std::set<WordId> words;
  for (int c = 0; c < 4; ++c) {
    WordId w = voc.transform(centres.ptr<uint8_t>(c));
    words.insert(w);
    cv::Mat noisy = imageFrom(centres, {c}, 30, rng);  // fresh noisy samples, not seen in training
    for (int r = 0; r < noisy.rows; ++r)
      EXPECT_EQ(voc.transform(noisy.ptr<uint8_t>(r)), w) << "cluster " << c;
    // the majority-vote centroid of a cluster of few-bit perturbations lands on (or next to) the centre
    EXPECT_LE(descriptorDistance(voc.descriptor(voc.wordNode(w)), centres.ptr<uint8_t>(c)), 3);
  }
  EXPECT_EQ(words.size(), 4u);
}

TEST(VocabularyTrain, DeterministicForASeed) {
  auto images = randomImages(10, 200, 3);
  TempDir dir("voc");
  Vocabulary a = Vocabulary::train(images, 5, 3, 99);
  Vocabulary b = Vocabulary::train(images, 5, 3, 99);
  a.saveBinary(dir / "a.bin");
  b.saveBinary(dir / "b.bin");
  EXPECT_EQ(fileBytes(dir / "a.bin"), fileBytes(dir / "b.bin"));
  EXPECT_GT(a.wordCount(), 25u);  // 2000 random descriptors fill most of the 125 possible words
  EXPECT_LE(a.wordCount(), 125u);
  // every node has at most k children, and leaves are at depth <= L
  for (NodeId n = 0; n < a.nodeCount(); ++n) {
    auto [b0, e0] = a.children(n);
    EXPECT_LE(e0 - b0, 5);
    EXPECT_EQ(a.isLeaf(n), b0 == e0);
  }
}

TEST(VocabularyTrain, ReportsProgressUpToTheTotal) {
  auto images = randomImages(4, 100, 5);
  std::size_t last = 0, total = 0;
  bool monotonic = true;
  Vocabulary::train(images, 4, 3, 1, [&](std::size_t done, std::size_t work) {
    monotonic &= done >= last;
    last = done;
    total = work;
  });
  EXPECT_TRUE(monotonic);
  EXPECT_EQ(total, 400u * 3u);
  EXPECT_EQ(last, total);
}

TEST(VocabularyTrain, IdfFromImageCounts) {
  std::mt19937 rng(11);
  cv::Mat centres = fourCentres(rng);
  // cluster 0 in all 8 images, 1 in 4, 2 in 2, 3 in 1
  std::vector<cv::Mat> images;
  for (int i = 0; i < 8; ++i) {
    std::vector<int> cl{0};
    if (i % 2 == 0) cl.push_back(1);
    if (i % 4 == 0) cl.push_back(2);
    if (i == 0) cl.push_back(3);
    images.push_back(imageFrom(centres, cl, 10, rng));
  }
  Vocabulary voc = Vocabulary::train(images, 4, 1, 5);
  ASSERT_EQ(voc.wordCount(), 4u);
  const double expected[4] = {0.0, std::log(2.0), std::log(4.0), std::log(8.0)};
  WordId word[4];
  for (int c = 0; c < 4; ++c) {
    word[c] = voc.transform(centres.ptr<uint8_t>(c));
    EXPECT_NEAR(voc.wordWeight(word[c]), expected[c], 1e-12) << "cluster " << c;
  }
  EXPECT_EQ(voc.wordWeight(word[0]), 0.0);
  // A word in every image carries no information: it is left out of the BowVector.
  BowVector bow = voc.transform(imageFrom(centres, {0, 1}, 5, rng));
  ASSERT_EQ(bow.size(), 1u);
  EXPECT_EQ(bow.begin()->first, word[1]);
  EXPECT_DOUBLE_EQ(bow.begin()->second, 1.0);
  // TF-IDF: 3 features on word 1 (idf log 2) and 1 on word 3 (idf log 8), L1-normalised
  cv::Mat mixed;
  cv::vconcat(imageFrom(centres, {1}, 3, rng), imageFrom(centres, {3}, 1, rng), mixed);
  bow = voc.transform(mixed);
  ASSERT_EQ(bow.size(), 2u);
  const double sum = 3 * std::log(2.0) + std::log(8.0);
  EXPECT_NEAR(bow[word[1]], 3 * std::log(2.0) / sum, 1e-12);
  EXPECT_NEAR(bow[word[3]], std::log(8.0) / sum, 1e-12);
}

TEST(VocabularyTrain, RejectsBadShapeAndInput) {
  auto images = randomImages(2, 20, 1);
  EXPECT_NE(errorOf([&] { Vocabulary::train(images, 1, 2, 0); }).find("k must be in 2..64"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { Vocabulary::train(images, 65, 2, 0); }).find("k must be in 2..64"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { Vocabulary::train(images, 4, 0, 0); }).find("L must be in 1..8"),
            std::string::npos);
  EXPECT_NE(errorOf([&] { Vocabulary::train(images, 4, 9, 0); }).find("L must be in 1..8"),
            std::string::npos);
  std::vector<cv::Mat> wrong{cv::Mat(5, 16, CV_8U, cv::Scalar(0))};
  EXPECT_NE(errorOf([&] { Vocabulary::train(wrong, 4, 2, 0); }).find("N x 32 CV_8U"), std::string::npos);
  std::vector<cv::Mat> none{cv::Mat(), cv::Mat()};
  EXPECT_NE(errorOf([&] { Vocabulary::train(none, 4, 2, 0); }).find("no descriptors"), std::string::npos);
}

TEST(VocabularyTrain, RowPerDescriptorOverloadMatchesMatrixOne) {
  auto images = randomImages(3, 50, 9);
  std::vector<std::vector<cv::Mat>> rows(images.size());
  for (std::size_t i = 0; i < images.size(); ++i)
    for (int r = 0; r < images[i].rows; ++r) rows[i].push_back(images[i].row(r).clone());
  TempDir dir("voc");
  Vocabulary::train(images, 3, 2, 4).saveBinary(dir / "a.bin");
  Vocabulary::train(rows, 3, 2, 4).saveBinary(dir / "b.bin");
  EXPECT_EQ(fileBytes(dir / "a.bin"), fileBytes(dir / "b.bin"));
}

// ---------------------------------------------------------------- transform and score

TEST(VocabularyScore, IdenticalIsOneDisjointIsZero) {
  BowVector a{{1, 0.25}, {4, 0.75}};
  BowVector b{{2, 0.5}, {3, 0.5}};
  EXPECT_NEAR(Vocabulary::score(a, a), 1.0, 1e-12);
  EXPECT_NEAR(Vocabulary::score(a, b), 0.0, 1e-12);
  BowVector c{{1, 0.5}, {2, 0.5}};
  BowVector d{{1, 0.5}, {3, 0.5}};
  EXPECT_NEAR(Vocabulary::score(c, d), 0.5, 1e-12);  // 1 - 0.5 * (0 + 0.5 + 0.5)
  EXPECT_NEAR(Vocabulary::score(c, d), Vocabulary::score(d, c), 1e-15);
  EXPECT_EQ(Vocabulary::score({}, a), 0.0);
}

TEST(VocabularyTransform, FeatureVectorGroupsFeaturesByNode) {
  auto images = randomImages(12, 150, 21);
  Vocabulary voc = Vocabulary::train(images, 4, 3, 8);
  const cv::Mat& d = images[0];
  for (int levelsUp : {0, 1, 2, 3}) {
    BowVector bow;
    FeatureVector fv;
    voc.transform(d, bow, fv, levelsUp);
    EXPECT_EQ(bow, voc.transform(d));
    std::size_t features = 0;
    for (const auto& [node, idx] : fv) {
      features += idx.size();
      for (unsigned i : idx) {
        NodeId at = 0;
        voc.transform(d.ptr<uint8_t>(static_cast<int>(i)), &at, levelsUp);
        EXPECT_EQ(at, node);
        if (levelsUp == 0) {
          EXPECT_EQ(voc.wordNode(voc.transform(d.ptr<uint8_t>(static_cast<int>(i)))), node);
        }
      }
    }
    std::size_t positive = 0;
    for (int r = 0; r < d.rows; ++r) positive += voc.wordWeight(voc.transform(d.ptr<uint8_t>(r))) > 0;
    EXPECT_EQ(features, positive);
    if (levelsUp == 3) {
      ASSERT_EQ(fv.size(), 1u);
      EXPECT_EQ(fv.begin()->first, 0u);  // L levels up is the root
    }
  }
  double sum = 0;
  for (const auto& [w, v] : voc.transform(d)) sum += v;
  EXPECT_NEAR(sum, 1.0, 1e-12);
}

// ---------------------------------------------------------------- formats

TEST(VocabularyFormat, ReadsHandWrittenDbow2Text) {
  TempDir dir("voc");
  writeText(dir / "voc.txt", handWrittenText());
  VocabularyFormat format;
  Vocabulary voc = Vocabulary::load(dir / "voc.txt", &format);
  EXPECT_EQ(format, VocabularyFormat::Text);
  EXPECT_EQ(voc.branching(), 2);
  EXPECT_EQ(voc.depth(), 2);
  EXPECT_EQ(voc.nodeCount(), 7u);
  ASSERT_EQ(voc.wordCount(), 4u);
  EXPECT_EQ(voc.wordNode(1), 4u);
  EXPECT_DOUBLE_EQ(voc.wordWeight(1), 1.25);
  EXPECT_DOUBLE_EQ(voc.nodeWeight(5), 2.0);
  EXPECT_EQ(voc.parent(6), 2u);
  EXPECT_FALSE(voc.isLeaf(2));
  EXPECT_TRUE(voc.isLeaf(3));
  // a descriptor equal to node 4's lands in that word; node 1 is its ancestor one level up
  NodeId up = 0;
  EXPECT_EQ(voc.transform(constantDescriptor(3).ptr<uint8_t>(0), &up, 1), 1u);
  EXPECT_EQ(up, 1u);
  EXPECT_EQ(voc.transform(constantDescriptor(252).ptr<uint8_t>(0)), 3u);
  BowVector bow = voc.transform(constantDescriptor(3));
  ASSERT_EQ(bow.size(), 1u);
  EXPECT_EQ(bow.begin()->first, 1u);
  EXPECT_DOUBLE_EQ(bow.begin()->second, 1.0);
  // CRLF line ends and a missing final newline are fine
  std::string crlf;
  for (char ch : handWrittenText()) crlf += ch == '\n' ? std::string("\r\n") : std::string(1, ch);
  crlf.resize(crlf.size() - 2);
  writeText(dir / "crlf.txt", crlf);
  EXPECT_EQ(Vocabulary::loadText(dir / "crlf.txt").wordCount(), 4u);
}

TEST(VocabularyFormat, WritesTheDbow2Layout) {
  TempDir dir("voc");
  writeText(dir / "voc.txt", handWrittenText());
  Vocabulary::load(dir / "voc.txt").save(dir / "again.txt");
  EXPECT_EQ(readText(dir / "again.txt"), handWrittenText());
}

TEST(VocabularyFormat, TextBinaryTextRoundTripKeepsTransforms) {
  TempDir dir("voc");
  auto images = randomImages(8, 120, 33);
  Vocabulary trained = Vocabulary::train(images, 4, 3, 17);
  trained.save(dir / "a.txt");
  Vocabulary fromText = Vocabulary::load(dir / "a.txt");
  fromText.save(dir / "b.isvoc");
  VocabularyFormat format;
  Vocabulary fromBinary = Vocabulary::load(dir / "b.isvoc", &format);
  EXPECT_EQ(format, VocabularyFormat::Binary);
  fromBinary.save(dir / "c.txt");
  EXPECT_EQ(readText(dir / "a.txt"), readText(dir / "c.txt"));
  EXPECT_EQ(fromBinary.nodeCount(), trained.nodeCount());
  EXPECT_EQ(fromBinary.wordCount(), trained.wordCount());
  std::mt19937 rng(1);
  cv::Mat probe = randomDescriptors(300, rng);
  for (int r = 0; r < probe.rows; ++r) {
    WordId w = trained.transform(probe.ptr<uint8_t>(r));
    EXPECT_EQ(fromText.transform(probe.ptr<uint8_t>(r)), w);
    EXPECT_EQ(fromBinary.transform(probe.ptr<uint8_t>(r)), w);
  }
  EXPECT_EQ(fromText.transform(probe), trained.transform(probe));  // weights survive exactly
  EXPECT_EQ(fromBinary.transform(probe), trained.transform(probe));
  // the binary file is exactly the documented size
  EXPECT_EQ(fs::file_size(dir / "b.isvoc"), 24u + (trained.nodeCount() - 1) * 45u);
}

TEST(VocabularyFormat, BadFilesThrowErrorNamingTheFile) {
  TempDir dir("voc");
  writeText(dir / "voc.txt", handWrittenText());
  Vocabulary voc = Vocabulary::load(dir / "voc.txt");
  voc.save(dir / "voc.bin");
  std::string bin = fileBytes(dir / "voc.bin");

  auto expectError = [&](const fs::path& p, const std::string& what) {
    std::string e = errorOf([&] { Vocabulary::load(p); });
    EXPECT_NE(e.find(p.string()), std::string::npos) << e;
    EXPECT_NE(e.find(what), std::string::npos) << e;
    EXPECT_EQ(e.find('\n'), std::string::npos) << e;
  };
  writeText(dir / "truncated.bin", bin.substr(0, bin.size() - 10));
  expectError(dir / "truncated.bin", "truncated");
  writeText(dir / "short.bin", bin.substr(0, 12));
  expectError(dir / "short.bin", "truncated");
  writeText(dir / "long.bin", bin + "xx");
  expectError(dir / "long.bin", "unexpected bytes");
  writeText(dir / "garbage.txt", "this is not a vocabulary\n\x01\x02\x03");
  expectError(dir / "garbage.txt", "not a vocabulary");
  writeText(dir / "empty.txt", "");
  expectError(dir / "empty.txt", "not a vocabulary");
  expectError(dir / "missing.txt", "cannot open");

  std::string text = handWrittenText();
  auto replaceLine = [&](int line, const std::string& with) {  // 1-based
    std::istringstream in(text);
    std::string l, out;
    for (int i = 1; std::getline(in, l); ++i) out += (i == line ? with : l) + "\n";
    return out;
  };
  writeText(dir / "short-desc.txt", replaceLine(4, "1 1" + descriptorText(0).substr(2) + " 0.5"));
  expectError(dir / "short-desc.txt", "descriptor has 31 bytes");
  expectError(dir / "short-desc.txt", "short-desc.txt:4:");
  writeText(dir / "bad-parent.txt", replaceLine(4, "9 1" + descriptorText(0) + " 0.5"));
  expectError(dir / "bad-parent.txt", "parent 9 does not exist");
  writeText(dir / "leaf-parent.txt", replaceLine(6, "3 1" + descriptorText(0) + " 0.5"));
  expectError(dir / "leaf-parent.txt", "parent 3 is a leaf");
  writeText(dir / "byte.txt", replaceLine(5, "1 1" + descriptorText(256) + " 0.5"));
  expectError(dir / "byte.txt", "not an integer in 0..255");
  writeText(dir / "weight.txt", replaceLine(5, "1 1" + descriptorText(1) + " -1"));
  expectError(dir / "weight.txt", "weight");
  writeText(dir / "k.txt", replaceLine(1, "1 2 0 0"));
  expectError(dir / "k.txt", "k = 1 is not in 2..64");
  writeText(dir / "scoring.txt", replaceLine(1, "2 2 3 0"));
  expectError(dir / "scoring.txt", "scoring type 3");
  // an inner node without children (node 2 loses its leaves)
  std::string cut = "2 2 0 0\n0 0" + descriptorText(0) + " 0\n0 0" + descriptorText(255) + " 0\n1 1" +
                    descriptorText(0) + " 0.5\n";
  writeText(dir / "childless.txt", cut);
  expectError(dir / "childless.txt", "node 2 is not a leaf but has no children");
  // too deep for L = 1
  writeText(dir / "deep.txt", replaceLine(1, "2 1 0 0"));
  expectError(dir / "deep.txt", "deeper than L");

  // binary: a parent id that does not exist (node 3's parent field set to 7)
  std::string badParent = bin;
  badParent[24 + 2 * 45] = 7;
  writeText(dir / "parent.bin", badParent);
  expectError(dir / "parent.bin", "parent 7 does not exist");
  std::string badVersion = bin;
  badVersion[8] = 9;
  writeText(dir / "version.bin", badVersion);
  expectError(dir / "version.bin", "unsupported ISVOC version 9");
}

TEST(VocabularyFormat, SaveIsAtomicAndNeedsWords) {
  TempDir dir("voc");
  Vocabulary empty;
  EXPECT_NE(errorOf([&] { empty.save(dir / "e.bin"); }).find("empty"), std::string::npos);
  EXPECT_FALSE(fs::exists(dir / "e.bin"));
  writeText(dir / "voc.txt", handWrittenText());
  Vocabulary voc = Vocabulary::load(dir / "voc.txt");
  EXPECT_NE(errorOf([&] { voc.save(dir / "no-such-dir" / "v.bin"); }).find("no-such-dir"), std::string::npos);
  voc.save(dir / "v.bin");
  std::size_t files = 0;
  for (const auto& e : fs::directory_iterator(dir.path())) files += e.is_regular_file();
  EXPECT_EQ(files, 2u);  // voc.txt and v.bin, no temporary left behind
}

// ---------------------------------------------------------------- database

TEST(KeyframeDatabase, AddQueryErase) {
  auto images = randomImages(20, 150, 77);
  Vocabulary voc = Vocabulary::train(images, 8, 2, 3);
  std::vector<BowVector> bows;
  KeyframeDatabase db;
  for (std::size_t i = 0; i < images.size(); ++i) {
    bows.push_back(voc.transform(images[i]));
    db.add(100 + i, bows.back());
  }
  EXPECT_EQ(db.size(), 20u);
  for (std::size_t i = 0; i < images.size(); ++i) {
    auto r = db.query(bows[i], 5);
    ASSERT_FALSE(r.empty());
    EXPECT_EQ(r[0].first, 100 + i);
    EXPECT_NEAR(r[0].second, 1.0, 1e-9);
    EXPECT_LE(r.size(), 5u);
    for (std::size_t j = 1; j < r.size(); ++j) EXPECT_GE(r[j - 1].second, r[j].second);
  }
  // all results: sorted, scores >= minScore, equal to Vocabulary::score
  auto all = db.query(bows[3], 0, 0.05);
  for (const auto& [id, s] : all) {
    EXPECT_GE(s, 0.05);
    EXPECT_EQ(s, Vocabulary::score(bows[3], bows[id - 100]));
  }
  auto shared = db.sharedWords(bows[3]);
  ASSERT_FALSE(shared.empty());
  for (const auto& [id, n] : shared) EXPECT_GT(n, 0);

  db.erase(103);
  db.erase(103);   // twice is fine
  db.erase(9999);  // unknown is fine
  EXPECT_FALSE(db.contains(103));
  EXPECT_EQ(db.size(), 19u);
  for (std::size_t i = 0; i < images.size(); ++i)
    for (const auto& [id, s] : db.query(bows[i], 0)) EXPECT_NE(id, 103u);
  for (const auto& [id, n] : db.sharedWords(bows[3])) EXPECT_NE(id, 103u);
  // re-adding brings it back; replacing an id's vector drops its old words
  db.add(103, bows[3]);
  EXPECT_EQ(db.query(bows[3], 1)[0].first, 103u);
  db.add(103, bows[4]);
  EXPECT_EQ(db.size(), 19u + 1u);
  EXPECT_NE(db.query(bows[3], 1)[0].first, 103u);
  EXPECT_NE(errorOf([&] { db.query(bows[0], -1); }).find("maxResults"), std::string::npos);
}

TEST(KeyframeDatabase, TiesAreOrderedById) {
  KeyframeDatabase db;
  BowVector v{{1, 0.5}, {2, 0.5}};
  db.add(7, v);
  db.add(3, v);
  db.add(5, BowVector{{9, 1.0}});
  auto r = db.query(v, 0);
  ASSERT_EQ(r.size(), 2u);  // id 5 shares no word
  EXPECT_EQ(r[0].first, 3u);
  EXPECT_EQ(r[1].first, 7u);
  EXPECT_TRUE(db.query(BowVector{{42, 1.0}}, 0).empty());
  db.clear();
  EXPECT_EQ(db.size(), 0u);
  EXPECT_TRUE(db.query(v, 0).empty());
}

// ---------------------------------------------------------------- command line

TEST(VocabCli, TrainInfoConvert) {
  TempDir dir("voccli");
  fs::create_directories(dir / "seq" / "rgb");
  cv::RNG rng(5);
  for (int i = 0; i < 4; ++i) {
    cv::Mat img(240, 320, CV_8U);
    rng.fill(img, cv::RNG::UNIFORM, 0, 255);
    cv::GaussianBlur(img, img, cv::Size(5, 5), 1.5);
    ASSERT_TRUE(cv::imwrite((dir / "seq" / "rgb" / ("f" + std::to_string(i) + ".png")).string(), img));
  }
  const std::string d = dir.path().string();
  auto r = runCli("vocab train --images '" + d +
                  "/seq' --k 4 --levels 2 --features 300 --seed 3 --quiet --out '" + d + "/voc.bin'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("4 images"), std::string::npos) << r.output;
  ASSERT_TRUE(fs::exists(dir / "voc.bin"));
  Vocabulary voc = Vocabulary::load(dir / "voc.bin");
  EXPECT_EQ(voc.branching(), 4);
  EXPECT_EQ(voc.depth(), 2);
  EXPECT_GT(voc.wordCount(), 8u);

  r = runCli("vocab info '" + d + "/voc.bin'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("ISVOC1 binary"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("k:       4"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("L:       2"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("words:   " + std::to_string(voc.wordCount())), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("load:"), std::string::npos) << r.output;

  r = runCli("vocab convert '" + d + "/voc.bin' '" + d + "/voc.txt'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  r = runCli("vocab info '" + d + "/voc.txt'");
  EXPECT_NE(r.output.find("DBoW2 text"), std::string::npos) << r.output;
  r = runCli("vocab convert '" + d + "/voc.txt' '" + d + "/back.bin'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(fileBytes(dir / "voc.bin"), fileBytes(dir / "back.bin"));

  // the same seed trains the same vocabulary, here written as text
  r = runCli("vocab train --images '" + d +
             "/seq/rgb' --k 4 --levels 2 --features 300 --seed 3 --quiet --out '" + d + "/again.txt'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_EQ(readText(dir / "again.txt"), readText(dir / "voc.txt"));

  // --every 3 keeps images 0 and 3 of the four
  r = runCli("vocab train --images '" + d +
             "/seq' --every 3 --k 4 --levels 2 --features 300 --seed 3 --quiet --out '" + d + "/every.bin'");
  ASSERT_EQ(r.exitCode, 0) << r.output;
  EXPECT_NE(r.output.find("2 images"), std::string::npos) << r.output;
}

TEST(VocabCli, BadInputIsOneLineAndExitCode2) {
  TempDir dir("voccli");
  const std::string d = dir.path().string();
  auto oneLine = [](const std::string& s) { return s.find('\n') == s.size() - 1; };
  auto r = runCli("vocab info '" + d + "/missing.bin'");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_TRUE(oneLine(r.output)) << r.output;
  EXPECT_NE(r.output.find("missing.bin"), std::string::npos) << r.output;

  writeText(dir / "junk.bin", "junk");
  r = runCli("vocab convert '" + d + "/junk.bin' '" + d + "/out.bin'");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_TRUE(oneLine(r.output)) << r.output;
  EXPECT_NE(r.output.find("not a vocabulary"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "out.bin"));

  fs::create_directories(dir / "empty");
  r = runCli("vocab train --images '" + d + "/empty' --quiet --out '" + d + "/v.bin'");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_TRUE(oneLine(r.output)) << r.output;
  EXPECT_NE(r.output.find("no images"), std::string::npos) << r.output;

  r = runCli("vocab train --images '" + d + "' --k 100 --quiet --out '" + d + "/v.bin'");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_TRUE(oneLine(r.output)) << r.output;
  EXPECT_NE(r.output.find("--k must be in 2..64"), std::string::npos) << r.output;

  r = runCli("vocab train --images '" + d + "' --every 0 --quiet --out '" + d + "/v.bin'");
  EXPECT_EQ(r.exitCode, 2);
  EXPECT_TRUE(oneLine(r.output)) << r.output;
  EXPECT_NE(r.output.find("--every must be at least 1"), std::string::npos) << r.output;
  EXPECT_FALSE(fs::exists(dir / "v.bin"));
}
