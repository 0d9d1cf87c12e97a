#pragma once
// `interpslam compare --preset paper-kitti|paper-tum --data-root DIR`: the paper's experiments in
// one command. The sequences of the InterpolationSLAM paper's Table I (KITTI odometry 00-10,
// monocular) or Table II (the eight TUM RGB-D sequences), each with the settings file it was run
// with (config/KITTI*.yaml, config/TUM1-3.yaml) and the ATE the paper publishes for ORB-SLAM2 and
// for InterpolationSLAM, all read from config/paper-tables.csv (shipped data, not code). The
// sequences found under DIR in their published layouts are compared; the missing ones are listed.
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace interpslam {

// A published ATE rmse beside ours (compare's tables): `label` names the column ("paper
// ORB-SLAM2"); no value: the method lost track ("-"); `inTable` false: the sequence is not in the
// published table (an empty cell).
struct PublishedResult {
  std::string label;
  std::optional<double> ateRmse;
  bool inTable = true;
};

struct PaperTableRow {
  std::string preset, sequence;
  std::vector<std::string> datasetNames;  // folders tried under the data root, in order
  std::string groundTruth;                // relative to the data root; "" : the dataset's own
  std::string settings;                   // a file under config/
  std::vector<PublishedResult> published;
};

// Reads the table (the format of config/paper-tables.csv: '#' comments, a header, one row a
// sequence). Throws Error naming the file and line.
std::vector<PaperTableRow> readPaperTables(const std::filesystem::path& csv);

struct PresetSequence {
  std::string name;  // as in the paper's table: "00", "fr1_360"
  std::filesystem::path dataset, settings;
  std::optional<std::filesystem::path> groundTruth;  // where the dataset reader would not look
  std::vector<PublishedResult> published;
};

struct PresetSelection {
  std::string preset;
  std::vector<std::string> configs;  // the preset's policies: off, paper, adaptive
  std::vector<std::string> runArgs;  // for every run (the paper's beta)
  std::vector<PresetSequence> found;
  std::vector<std::string> missing;  // the table's sequences not under the data root
};

// "paper-kitti", "paper-tum".
const std::vector<std::string>& presetNames();

// The preset's sequences under dataRoot, from the shipped table (or `table` when given). Throws
// Error naming --preset for an unknown preset, --data-root for a folder that does not exist or
// holds none of the sequences.
PresetSelection selectPreset(const std::string& preset, const std::filesystem::path& dataRoot,
                             const std::filesystem::path& table = {});

}  // namespace interpslam
