#include "run/compare_preset.hpp"

#include <algorithm>
#include <fstream>
#include <sstream>

#include "util/error.hpp"
#include "util/parse.hpp"
#include "util/shipped_file.hpp"

namespace interpslam {

namespace fs = std::filesystem;

namespace {

std::vector<std::string> split(const std::string& text, char sep) {
  std::vector<std::string> out;
  std::string part;
  std::istringstream in(text);
  while (std::getline(in, part, sep)) out.push_back(part);
  if (!text.empty() && text.back() == sep) out.emplace_back();
  return out;
}

PublishedResult publishedCell(const std::string& label, const std::string& text, const std::string& where) {
  PublishedResult p;
  p.label = label;
  if (text.empty()) {
    p.inTable = false;
  } else if (text != "-") {
    const std::optional<double> v = parseFinite(text);
    if (!v || *v < 0) throw Error(where, "'" + text + "' is not an ATE in metres, '-' or empty");
    p.ateRmse = *v;
  }
  return p;
}

}  // namespace

std::vector<PaperTableRow> readPaperTables(const fs::path& csv) {
  std::ifstream in(csv);
  if (!in) throw Error(csv.string(), "cannot open the table of published results");
  const std::vector<std::string> header = {"preset", "sequence", "dataset", "ground_truth",
                                           "settings", "orbslam2", "interpolationslam"};
  std::vector<PaperTableRow> rows;
  std::string line;
  bool sawHeader = false;
  for (int number = 1; std::getline(in, line); ++number) {
    line = std::string(trim(line));
    if (line.empty() || line[0] == '#') continue;
    const std::string where = csv.string() + ":" + std::to_string(number);
    std::vector<std::string> f = split(line, ',');
    for (auto& s : f) s = std::string(trim(s));
    if (f.size() != header.size()) throw Error(where, "expected " + std::to_string(header.size()) + " fields, got " + std::to_string(f.size()));
    if (!sawHeader) {
      if (f != header) throw Error(where, "the header must be preset,sequence,dataset,ground_truth,settings,orbslam2,interpolationslam");
      sawHeader = true;
      continue;
    }
    PaperTableRow r;
    r.preset = f[0];
    r.sequence = f[1];
    for (const auto& d : split(f[2], '|'))
      if (!d.empty()) r.datasetNames.push_back(d);
    r.groundTruth = f[3];
    r.settings = f[4];
    if (r.preset.empty() || r.sequence.empty() || r.datasetNames.empty() || r.settings.empty())
      throw Error(where, "preset, sequence, dataset and settings must not be empty");
    r.published.push_back(publishedCell("paper ORB-SLAM2", f[5], where));
    r.published.push_back(publishedCell("paper InterpolationSLAM", f[6], where));
    rows.push_back(std::move(r));
  }
  if (rows.empty()) throw Error(csv.string(), "no rows (empty table of published results)");
  return rows;
}

const std::vector<std::string>& presetNames() {
  static const std::vector<std::string> names = {"paper-kitti", "paper-tum"};
  return names;
}

PresetSelection selectPreset(const std::string& preset, const fs::path& dataRoot, const fs::path& table) {
  const auto& names = presetNames();
  if (std::find(names.begin(), names.end(), preset) == names.end())
    throw Error("--preset: '" + preset + "' is not one of paper-kitti, paper-tum");
  if (dataRoot.empty()) throw Error("--data-root: give the folder that holds the preset's sequences");
  std::error_code ec;
  if (!fs::is_directory(dataRoot, ec)) throw Error("--data-root: " + dataRoot.string() + ": folder not found");
  fs::path csv = table;
  if (csv.empty()) {
    const std::string shipped = findShippedConfig("paper-tables.csv");
    if (shipped.empty()) throw Error("--preset: config/paper-tables.csv (shipped with interpslam) not found");
    csv = shipped;
  }
  const fs::path configDir = fs::path(csv).parent_path();
  PresetSelection sel;
  sel.preset = preset;
  sel.configs = {"off", "paper", "adaptive"};
  sel.runArgs = {"--beta", "0.03"};  // the paper's threshold
  for (const PaperTableRow& r : readPaperTables(csv)) {
    if (r.preset != preset) continue;
    std::optional<fs::path> dataset;
    for (const auto& d : r.datasetNames)
      if (fs::is_directory(dataRoot / d, ec)) {
        dataset = dataRoot / d;
        break;
      }
    if (!dataset) {
      sel.missing.push_back(r.sequence);
      continue;
    }
    PresetSequence s;
    s.name = r.sequence;
    s.dataset = *dataset;
    s.settings = configDir / r.settings;
    if (!fs::is_regular_file(s.settings, ec))
      throw Error(csv.string(), "sequence " + r.sequence + ": settings file " + s.settings.string() + " not found");
    if (!r.groundTruth.empty() && fs::is_regular_file(dataRoot / r.groundTruth, ec)) s.groundTruth = dataRoot / r.groundTruth;
    s.published = r.published;
    sel.found.push_back(std::move(s));
  }
  if (sel.found.empty())
    throw Error("--data-root: " + dataRoot.string() + " holds none of the " + preset +
                " sequences (looked for the published folder names, e.g. sequences/00 or rgbd_dataset_freiburg1_360)");
  return sel;
}

}  // namespace interpslam
