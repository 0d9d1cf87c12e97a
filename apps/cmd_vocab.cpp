// interpslam vocab: train, convert and inspect bag-of-words vocabularies (DBoW2 text or ISVOC1 binary).
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <opencv2/imgcodecs.hpp>
#include <string>
#include <vector>

#include "commands.hpp"
#include "features/orb_extractor.hpp"
#include "util/error.hpp"
#include "util/progress.hpp"
#include "vocabulary/vocabulary.hpp"

namespace interpslam::cli {

namespace {

namespace fs = std::filesystem;

struct VocabArgs {
  std::vector<std::string> images;
  int k = 10;
  int levels = 6;
  int features = 1000;
  int every = 1;
  long long seed = 1;
  std::string out;
  bool quiet = false;
  std::string in, convertOut;
  std::string infoFile;
};

bool isImageFile(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return std::tolower(c); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg" || ext == ".pgm" || ext == ".ppm" || ext == ".bmp";
}

std::vector<fs::path> imagesIn(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.is_regular_file() && isImageFile(e.path())) out.push_back(e.path());
  std::sort(out.begin(), out.end());
  return out;
}

// A folder of images, or a dataset folder whose images are in rgb/ (TUM), image_0/ (KITTI) or
// cam0/data/ (EuRoC, also under mav0/).
std::vector<fs::path> listTrainingImages(const std::string& dir) {
  if (!fs::is_directory(dir)) throw Error("--images " + dir, "folder not found");
  for (const char* sub : {"", "rgb", "image_0", "cam0/data", "mav0/cam0/data"}) {
    fs::path d = *sub ? fs::path(dir) / sub : fs::path(dir);
    if (!fs::is_directory(d)) continue;
    auto list = imagesIn(d);
    if (!list.empty()) return list;
  }
  throw Error("--images " + dir,
              "no images (png/jpg/pgm/ppm/bmp) in the folder or in its rgb/ or image_0/ subfolder");
}

const char* formatName(VocabularyFormat f) {
  return f == VocabularyFormat::Text ? "DBoW2 text" : "ISVOC1 binary";
}

int runTrain(const VocabArgs& a) {
  if (a.k < Vocabulary::kMinBranching || a.k > Vocabulary::kMaxBranching)
    throw Error("--k must be in 2..64 (got " + std::to_string(a.k) + ")");
  if (a.levels < Vocabulary::kMinDepth || a.levels > Vocabulary::kMaxDepth)
    throw Error("--levels must be in 1..8 (got " + std::to_string(a.levels) + ")");
  if (a.features < 1) throw Error("--features must be at least 1 (got " + std::to_string(a.features) + ")");
  if (a.seed < 0) throw Error("--seed must be non-negative (got " + std::to_string(a.seed) + ")");
  if (a.every < 1) throw Error("--every must be at least 1 (got " + std::to_string(a.every) + ")");
  fs::path out(a.out);
  fs::path outDir = out.parent_path().empty() ? fs::path(".") : out.parent_path();
  if (!fs::is_directory(outDir))
    throw Error("--out " + a.out, "folder " + outDir.string() + " does not exist");

  std::vector<fs::path> images;
  for (const auto& dir : a.images) {
    auto list = listTrainingImages(dir);
    for (std::size_t i = 0; i < list.size(); i += static_cast<std::size_t>(a.every)) images.push_back(list[i]);
  }

  auto t0 = std::chrono::steady_clock::now();
  OrbSettings orb;
  orb.nFeatures = a.features;
  OrbExtractor extractor(orb);
  std::vector<cv::Mat> descriptors;
  descriptors.reserve(images.size());
  std::size_t total = 0;
  {
    Progress progress("vocab extract", images.size(), a.quiet);
    std::vector<cv::KeyPoint> keypoints;
    for (std::size_t i = 0; i < images.size(); ++i) {
      cv::Mat img = cv::imread(images[i].string(), cv::IMREAD_GRAYSCALE);
      if (img.empty()) throw Error(images[i].string(), "cannot read image");
      cv::Mat d;
      extractor.extract(img, keypoints, d);
      total += static_cast<std::size_t>(d.rows);
      descriptors.push_back(std::move(d));
      progress.update(i + 1);
    }
    progress.finish();
  }
  if (total == 0)
    throw Error("--images", "no ORB features found in " + std::to_string(images.size()) + " images");
  auto t1 = std::chrono::steady_clock::now();

  std::unique_ptr<Progress> progress;
  Vocabulary voc = Vocabulary::train(descriptors, a.k, a.levels, static_cast<uint64_t>(a.seed),
                                     [&](std::size_t done, std::size_t work) {
                                       if (!progress)
                                         progress = std::make_unique<Progress>("vocab train", work, a.quiet);
                                       progress->update(done);
                                     });
  if (progress) progress->finish();
  progress.reset();
  auto t2 = std::chrono::steady_clock::now();
  voc.save(out);
  std::printf("vocab train: %zu images, %zu descriptors -> %zu words (%zu nodes, k=%d L=%d)\n", images.size(),
              total, voc.wordCount(), voc.nodeCount(), voc.branching(), voc.depth());
  std::printf("  extract %.1f s, train %.1f s; wrote %s (%s)\n",
              std::chrono::duration<double>(t1 - t0).count(), std::chrono::duration<double>(t2 - t1).count(),
              out.string().c_str(), formatName(Vocabulary::formatForPath(out)));
  return 0;
}

int runConvert(const VocabArgs& a) {
  VocabularyFormat from;
  Vocabulary voc = Vocabulary::load(a.in, &from);
  voc.save(a.convertOut);
  std::printf("vocab convert: %s (%s) -> %s (%s), %s\n", a.in.c_str(), formatName(from), a.convertOut.c_str(),
              formatName(Vocabulary::formatForPath(a.convertOut)), voc.summary().c_str());
  return 0;
}

int runInfo(const VocabArgs& a) {
  VocabularyFormat format;
  auto t0 = std::chrono::steady_clock::now();
  Vocabulary voc = Vocabulary::load(a.infoFile, &format);
  double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  std::size_t zero = 0;
  for (WordId w = 0; w < voc.wordCount(); ++w) zero += voc.wordWeight(w) == 0.0;
  std::printf("file:    %s\n", a.infoFile.c_str());
  std::printf("format:  %s\n", formatName(format));
  std::printf("k:       %d\n", voc.branching());
  std::printf("L:       %d\n", voc.depth());
  std::printf("words:   %zu (%zu with weight 0)\n", voc.wordCount(), zero);
  std::printf("nodes:   %zu (with the root)\n", voc.nodeCount());
  std::printf("load:    %.1f ms\n", ms);
  return 0;
}

}  // namespace

void addVocabCommand(CLI::App& root, Commands& cmds) {
  auto args = std::make_shared<VocabArgs>();
  auto* app =
      root.add_subcommand("vocab", "Train, convert or inspect a bag-of-words vocabulary of ORB descriptors.");
  app->require_subcommand(1);

  auto* train = app->add_subcommand(
      "train",
      "Extract ORB features from images and train a hierarchical k-means vocabulary (TF-IDF weights).\n"
      "Writes the ISVOC1 binary format, or the DBoW2 text format (ORBvoc.txt layout) when --out ends in "
      ".txt.");
  train
      ->add_option("--images", args->images,
                   "image folder (png/jpg, sorted) or dataset folder with rgb/ or image_0/; repeatable")
      ->required();
  train->add_option("--k", args->k, "branching factor, 2..64 (default 10)");
  train->add_option("--levels", args->levels, "depth L, 1..8 (default 6)");
  train->add_option("--features", args->features, "ORB features per image (default 1000)");
  train->add_option("--every", args->every, "use every N-th image of each folder (consecutive video frames are near-duplicates; default 1)");
  train->add_option("--seed", args->seed, "seed of the k-means++ seeding (default 1)");
  train->add_option("--out", args->out, "output vocabulary file (.txt: DBoW2 text; otherwise binary)")
      ->required();
  train->add_flag("--quiet", args->quiet, "no progress line");

  auto* convert =
      app->add_subcommand("convert", "Convert between the DBoW2 text (.txt) and binary (other) formats.");
  convert->add_option("in", args->in, "input vocabulary (either format)")->required();
  convert->add_option("out", args->convertOut, "output vocabulary (.txt: text; otherwise binary)")
      ->required();

  auto* info = app->add_subcommand("info", "Print a vocabulary's shape, format and load time.");
  info->add_option("file", args->infoFile, "vocabulary file (either format)")->required();

  cmds.push_back({app, [args, train, convert, info]() -> int {
                    if (train->parsed()) return runTrain(*args);
                    if (convert->parsed()) return runConvert(*args);
                    if (info->parsed()) return runInfo(*args);
                    return 2;
                  }});
}

}  // namespace interpslam::cli
