// `compare --preset` (src/run/compare_preset.hpp): the shipped table of the paper's published
// results, its reader's errors, finding a preset's sequences under a data root, and the published
// columns in compare's tables.
#include "run/compare_preset.hpp"

#include <gtest/gtest.h>

#include "run/compare.hpp"
#include "test_support.hpp"
#include "util/shipped_file.hpp"

using namespace interpslam;
using namespace interpslam::test;
namespace fs = std::filesystem;

namespace {

const PaperTableRow* rowOf(const std::vector<PaperTableRow>& rows, const std::string& preset, const std::string& seq) {
  for (const auto& r : rows)
    if (r.preset == preset && r.sequence == seq) return &r;
  return nullptr;
}

}  // namespace

TEST(ComparePreset, TheShippedTableHoldsThePapersTablesOneAndTwo) {
  const std::string csv = findShippedConfig("paper-tables.csv");
  ASSERT_FALSE(csv.empty()) << "config/paper-tables.csv not found";
  const std::vector<PaperTableRow> rows = readPaperTables(csv);
  int kitti = 0, tum = 0;
  for (const auto& r : rows) (r.preset == "paper-kitti" ? kitti : tum)++;
  EXPECT_EQ(kitti, 11);  // 00-10
  EXPECT_EQ(tum, 8);     // Table II
  const PaperTableRow* k00 = rowOf(rows, "paper-kitti", "00");
  ASSERT_TRUE(k00);
  ASSERT_EQ(k00->published.size(), 2u);
  EXPECT_DOUBLE_EQ(*k00->published[0].ateRmse, 0.307741);  // ORB-SLAM2
  EXPECT_DOUBLE_EQ(*k00->published[1].ateRmse, 0.354470);  // InterpolationSLAM
  EXPECT_EQ(k00->settings, "KITTI00-02.yaml");
  EXPECT_EQ(rowOf(rows, "paper-kitti", "03")->settings, "KITTI03.yaml");
  EXPECT_EQ(rowOf(rows, "paper-kitti", "10")->settings, "KITTI04-12.yaml");
  EXPECT_FALSE(rowOf(rows, "paper-kitti", "04")->published[0].inTable);  // not in Table I
  const PaperTableRow* pioneer = rowOf(rows, "paper-tum", "fr2_pioneer_360");
  ASSERT_TRUE(pioneer);
  EXPECT_TRUE(pioneer->published[0].inTable);
  EXPECT_FALSE(pioneer->published[0].ateRmse);  // ORB-SLAM2 lost track
  EXPECT_DOUBLE_EQ(*pioneer->published[1].ateRmse, 0.020144);
  EXPECT_EQ(pioneer->datasetNames.front(), "rgbd_dataset_freiburg2_pioneer_360");
  EXPECT_EQ(rowOf(rows, "paper-tum", "fr3_teddy")->settings, "TUM3.yaml");
  for (const auto& r : rows) EXPECT_TRUE(fs::is_regular_file(fs::path(csv).parent_path() / r.settings)) << r.settings;
}

TEST(ComparePreset, ABadTableIsAnErrorNamingFileAndLine) {
  TempDir dir("preset");
  const std::string header = "preset,sequence,dataset,ground_truth,settings,orbslam2,interpolationslam\n";
  writeText(dir / "a.csv", "# comment\n" + header + "paper-tum,x,x,,TUM1.yaml,0.1,abc\n");
  EXPECT_NE(errorOf([&] { readPaperTables(dir / "a.csv"); }).find("a.csv:3: 'abc' is not an ATE"), std::string::npos);
  writeText(dir / "b.csv", header + "paper-tum,x,x,,TUM1.yaml,0.1\n");
  EXPECT_NE(errorOf([&] { readPaperTables(dir / "b.csv"); }).find("b.csv:2: expected 7 fields"), std::string::npos);
  writeText(dir / "c.csv", "sequence,preset,dataset,ground_truth,settings,orbslam2,interpolationslam\n");
  EXPECT_NE(errorOf([&] { readPaperTables(dir / "c.csv"); }).find("c.csv:1: the header"), std::string::npos);
  writeText(dir / "d.csv", header);
  EXPECT_NE(errorOf([&] { readPaperTables(dir / "d.csv"); }).find("no rows"), std::string::npos);
  EXPECT_NE(errorOf([&] { readPaperTables(dir / "none.csv"); }).find("none.csv: cannot open"), std::string::npos);
}

TEST(ComparePreset, TheSequencesFoundUnderTheDataRootAndTheMissingOnes) {
  TempDir root("preset-root");
  fs::create_directories(root / "sequences/00");
  fs::create_directories(root / "03");  // the short name works too
  fs::create_directories(root / "poses");
  writeText(root / "poses/00.txt", "1 0 0 0 0 1 0 0 0 0 1 0\n");
  const PresetSelection k = selectPreset("paper-kitti", root.path());
  ASSERT_EQ(k.found.size(), 2u);
  EXPECT_EQ(k.found[0].name, "00");
  EXPECT_EQ(k.found[0].dataset, root / "sequences/00");
  EXPECT_EQ(k.found[0].settings.filename(), "KITTI00-02.yaml");
  ASSERT_TRUE(k.found[0].groundTruth);
  EXPECT_EQ(*k.found[0].groundTruth, root / "poses/00.txt");
  EXPECT_EQ(k.found[1].name, "03");
  EXPECT_EQ(k.found[1].settings.filename(), "KITTI03.yaml");
  EXPECT_FALSE(k.found[1].groundTruth);  // no poses/03.txt: the dataset's own, if any
  EXPECT_EQ(k.missing.size(), 9u);
  EXPECT_EQ(k.configs, (std::vector<std::string>{"off", "paper", "adaptive"}));
  EXPECT_EQ(k.runArgs, (std::vector<std::string>{"--beta", "0.03"}));

  fs::create_directories(root / "rgbd_dataset_freiburg2_coke");
  const PresetSelection t = selectPreset("paper-tum", root.path());
  ASSERT_EQ(t.found.size(), 1u);
  EXPECT_EQ(t.found[0].name, "fr2_coke");
  EXPECT_EQ(t.found[0].settings.filename(), "TUM2.yaml");
  EXPECT_EQ(t.missing.size(), 7u);

  EXPECT_NE(errorOf([&] { selectPreset("paper-euroc", root.path()); }).find("--preset: 'paper-euroc'"), std::string::npos);
  EXPECT_NE(errorOf([&] { selectPreset("paper-tum", root / "nope"); }).find("--data-root:"), std::string::npos);
  TempDir empty("preset-empty");
  EXPECT_NE(errorOf([&] { selectPreset("paper-tum", empty.path()); }).find("holds none of the paper-tum"), std::string::npos);
}

TEST(ComparePreset, ThePublishedColumnsFollowOurs) {
  CompareResults r;
  r.configs = {"off"};
  RunOutcome ok;
  ok.status = RunStatus::Ok;
  ok.mode = "mono";
  ok.frames = ok.tracked = 10;
  ok.ateRmse = 0.25;
  ok.atePairs = 10;
  CompareRow row{"00", true, {CompareCell{"off", {ok}}}, {}};
  row.published = {{"paper ORB-SLAM2", std::nullopt, true}, {"paper InterpolationSLAM", 0.35447, true}};
  r.rows.push_back(row);
  CompareRow other{"04", true, {CompareCell{"off", {ok}}}, {}};
  other.published = {{"paper ORB-SLAM2", std::nullopt, false}, {"paper InterpolationSLAM", std::nullopt, false}};
  r.rows.push_back(other);
  const std::string md = formatTableMarkdown(r);
  EXPECT_NE(md.find("| sequence | off | paper ORB-SLAM2 | paper InterpolationSLAM |"), std::string::npos) << md;
  EXPECT_NE(md.find("| 00 | **0.2500** | - | 0.3545 |"), std::string::npos) << md;  // '-': it lost track
  EXPECT_NE(md.find("| 04 | **0.2500** |  |  |"), std::string::npos) << md;        // not in its table
  EXPECT_NE(resultsCsv(r).find("paper InterpolationSLAM 0.3545"), std::string::npos);
  EXPECT_NE(resultsJson(r).find("\"paper InterpolationSLAM\""), std::string::npos);
  // without a preset the table is as before
  r.rows[0].published.clear();
  r.rows[1].published.clear();
  EXPECT_EQ(formatTableMarkdown(r).find("paper ORB-SLAM2"), std::string::npos);
}
