#include "io/settings.hpp"

#include <cmath>
#include <cstdio>
#include <fstream>
#include <opencv2/core/persistence.hpp>
#include <sstream>

#include "util/atomic_file.hpp"
#include "util/error.hpp"

namespace interpslam {

namespace fs = std::filesystem;

namespace {

class Reader {
 public:
  Reader(const cv::FileStorage& fs, std::string file) : fs_(fs), file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& problem) const {
    throw Error(file_, "key " + key + ": " + problem);
  }

  std::optional<double> number(const std::string& key, double lo, double hi, bool required = false) const {
    cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) {
      if (required) fail(key, "missing (required)");
      return std::nullopt;
    }
    if (!n.isReal() && !n.isInt()) fail(key, "expected a number, got " + describe(n));
    double v = static_cast<double>(n);
    if (!std::isfinite(v)) fail(key, "not a finite number");
    checkRange(key, v, lo, hi);
    return v;
  }

  void checkRange(const std::string& key, double v, double lo, double hi) const {
    if (v < lo || v > hi) {
      std::ostringstream os;
      os << "value " << v << " out of range [" << lo << ", " << hi << "]";
      fail(key, os.str());
    }
  }

  std::optional<int> integer(const std::string& key, int lo, int hi) const {
    cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return std::nullopt;
    if (!n.isInt()) {
      // ORB-SLAM2 files sometimes write integers as 640.0; accept whole reals
      if (n.isReal()) {
        double d = static_cast<double>(n);
        if (std::isfinite(d) && d == std::floor(d)) {
          // the range first: a huge value (3e51) has no long to convert to
          checkRange(key, d, lo, hi);
          return static_cast<int>(d);
        }
      }
      fail(key, "expected an integer, got " + describe(n));
    }
    return checkedInt(key, static_cast<int>(n), lo, hi);
  }

  std::optional<bool> flag(const std::string& key) const {
    auto v = integer(key, 0, 1);
    if (!v) return std::nullopt;
    return *v == 1;
  }

  std::optional<std::string> anyText(const std::string& key) const {
    cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return std::nullopt;
    if (!n.isString()) fail(key, "expected a string, got " + describe(n));
    std::string s = static_cast<std::string>(n);
    if (s.empty()) fail(key, "empty");
    return s;
  }

  std::optional<std::string> text(const std::string& key, std::initializer_list<const char*> allowed) const {
    cv::FileNode n = fs_[key];
    if (n.empty() || n.isNone()) return std::nullopt;
    if (!n.isString()) fail(key, "expected a string, got " + describe(n));
    std::string s = static_cast<std::string>(n);
    std::string list;
    for (const char* a : allowed) {
      if (s == a) return s;
      list += (list.empty() ? "" : "|") + std::string(a);
    }
    fail(key, "'" + s + "' is not one of " + list);
  }

 private:
  int checkedInt(const std::string& key, long v, int lo, int hi) const {
    if (v < lo || v > hi)
      fail(key, "value " + std::to_string(v) + " out of range [" + std::to_string(lo) + ", " +
                    std::to_string(hi) + "]");
    return static_cast<int>(v);
  }
  static std::string describe(const cv::FileNode& n) {
    if (n.isString()) return "'" + static_cast<std::string>(n) + "'";
    if (n.isSeq()) return "a sequence";
    if (n.isMap()) return "a mapping";
    return "a value of another type";
  }
  const cv::FileStorage& fs_;
  std::string file_;
};

// A settings file is one YAML document. OpenCV 4.6's parser loops forever on some
// malformed document markers (a line "----p" followed by "----", indented or not), so
// "---" and "..." lines are checked here, before FileStorage sees the file: "---" may
// open the document once, before any key; "..." may only close it.
void checkDocumentMarkers(std::istream& in, const std::string& file) {
  std::string line;
  int lineNo = 1;
  bool content = false, started = false, ended = false;
  auto markerOnly = [](const std::string& rest) {
    const size_t k = rest.find_first_not_of(" \t\r");
    return k == std::string::npos || rest[k] == '#';
  };
  while (std::getline(in, line)) {
    ++lineNo;
    const size_t b = line.find_first_not_of(" \t\r");
    if (b == std::string::npos || line[b] == '#') continue;
    const std::string where = "line " + std::to_string(lineNo) + ": ";
    if (ended)
      throw Error(file, "malformed YAML: " + where + "text after the end-of-document marker '...' (a settings file is one YAML document)");
    if (line.compare(b, 3, "---") == 0) {
      if (!markerOnly(line.substr(b + 3)))
        throw Error(file, "malformed YAML: " + where + "a line starting with '---' that is not a document marker");
      if (started || content)
        throw Error(file, "malformed YAML: " + where + "a second document marker '---' (a settings file is one YAML document)");
      started = true;
      continue;
    }
    if (line.compare(b, 3, "...") == 0) {
      if (!markerOnly(line.substr(b + 3)))
        throw Error(file, "malformed YAML: " + where + "a line starting with '...' that is not an end-of-document marker");
      ended = true;
      continue;
    }
    if (line[b] != '%') content = true;
  }
}

}  // namespace

Settings loadSettings(const fs::path& path) {
  const std::string file = path.string();
  if (!fs::exists(path)) throw Error(file, "settings file not found");
  if (fs::is_directory(path)) throw Error(file, "is a directory, expected a settings YAML file");
  {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw Error(file, "cannot open for reading");
    std::ostringstream whole;
    whole << in.rdbuf();
    const std::string text = whole.str();
    // OpenCV's YAML reader loops forever on a NUL byte inside a comment (found by fuzzing)
    const size_t nul = text.find('\0');
    if (nul != std::string::npos)
      throw Error(file, "not a text file (a NUL byte at offset " + std::to_string(nul) + ")");
    std::istringstream probe(text);
    std::string first;
    std::getline(probe, first);
    if (first.rfind("%YAML", 0) != 0)
      throw Error(file, "not an ORB-SLAM2 settings file (the first line must be %YAML:1.0)");
    checkDocumentMarkers(probe, file);
  }
  cv::FileStorage storage;
  try {
    if (!storage.open(file, cv::FileStorage::READ)) throw Error(file, "cannot parse as YAML");
  } catch (const cv::Exception& e) {
    std::string msg = e.err.empty() ? e.what() : e.err;
    throw Error(file, "malformed YAML: " + msg);
  }
  // FileStorage::operator[] asserts on a document whose top level is a list or a scalar
  if (!storage.root().isMap()) throw Error(file, "malformed YAML: the top level is not a mapping of keys");
  Reader r(storage, file);
  Settings s;
  s.file = path;
  PinholeCamera& c = s.camera;
  c.fx = *r.number("Camera.fx", 1e-3, 1e6, true);
  c.fy = *r.number("Camera.fy", 1e-3, 1e6, true);
  c.cx = *r.number("Camera.cx", -1e5, 1e5, true);
  c.cy = *r.number("Camera.cy", -1e5, 1e5, true);
  const char* distKeys[5] = {"Camera.k1", "Camera.k2", "Camera.p1", "Camera.p2", "Camera.k3"};
  for (int i = 0; i < 5; ++i) c.dist[i] = r.number(distKeys[i], -1e3, 1e3).value_or(0.0);
  c.width = r.integer("Camera.width", 1, 100000).value_or(0);
  c.height = r.integer("Camera.height", 1, 100000).value_or(0);
  s.fps = r.number("Camera.fps", 1e-3, 1e5).value_or(30.0);
  if (s.fps <= 0) r.fail("Camera.fps", "must be positive");
  s.bf = r.number("Camera.bf", 0.0, 1e7).value_or(0.0);
  if (auto readout = r.number("Camera.readoutTime", 0.0, 1.0 / s.fps)) {
    s.readoutTime = *readout;
    s.hasReadoutTime = true;
  }
  s.rgb = r.flag("Camera.RGB").value_or(true);
  s.thDepth = r.number("ThDepth", 1e-3, 1e6).value_or(40.0);
  if (auto f = r.number("DepthMapFactor", 1e-9, 1e9)) {
    s.depthMapFactor = *f;
    s.hasDepthMapFactor = true;
  }
  OrbSettings& o = s.orb;
  o.nFeatures = r.integer("ORBextractor.nFeatures", 1, 100000).value_or(o.nFeatures);
  o.scaleFactor = r.number("ORBextractor.scaleFactor", 1.001, 4.0).value_or(o.scaleFactor);
  o.nLevels = r.integer("ORBextractor.nLevels", 1, 32).value_or(o.nLevels);
  o.iniThFAST = r.integer("ORBextractor.iniThFAST", 1, 255).value_or(o.iniThFAST);
  o.minThFAST = r.integer("ORBextractor.minThFAST", 1, 255).value_or(o.minThFAST);
  if (o.minThFAST > o.iniThFAST)
    r.fail("ORBextractor.minThFAST", "must not exceed ORBextractor.iniThFAST (" + std::to_string(o.iniThFAST) + ")");
  InterpolationSettings& in = s.interpolation;
  in.beta = r.number("Interpolation.beta", 1e-6, M_PI).value_or(in.beta);
  in.betaPerSecond = r.number("Interpolation.betaPerSecond", 1e-6, 1e3);
  in.maxFrames = r.integer("Interpolation.maxFrames", 1, 16).value_or(in.maxFrames);
  in.allowKeyframes = r.flag("Interpolation.allowKeyframes").value_or(in.allowKeyframes);
  in.synthesizedWeight = r.number("Interpolation.synthesizedWeight", 1e-6, 1.0);
  in.policy = r.text("Interpolation.policy", {"off", "paper", "always", "adaptive"}).value_or("");
  in.interpolator = r.text("Interpolation.interpolator", {"blend", "flow", "sepconv"}).value_or("");
  s.loopClosing = r.flag("loopClosing");
  if (auto v = r.anyText("Vocabulary.file")) {
    fs::path p(*v);
    s.vocabulary = *v == "none" || p.is_absolute() ? *v : (path.parent_path() / p).string();
  }
  return s;
}

void writeSettings(const fs::path& path, const Settings& s, const std::string& comment) {
  AtomicFile f(path);
  auto& o = f.stream();
  char buf[128];
  auto line = [&](const char* key, double v) {
    std::snprintf(buf, sizeof buf, "%s: %.10g\n", key, v);
    o << buf;
  };
  auto real = [&](const char* key, double v) {  // keep a decimal point so YAML reads a real
    std::snprintf(buf, sizeof buf, "%s: %.10g%s\n", key, v, v == std::floor(v) && std::abs(v) < 1e15 ? ".0" : "");
    o << buf;
  };
  o << "%YAML:1.0\n";
  if (!comment.empty()) {
    std::istringstream is(comment);
    std::string l;
    while (std::getline(is, l)) o << "# " << l << "\n";
  }
  const PinholeCamera& c = s.camera;
  real("Camera.fx", c.fx);
  real("Camera.fy", c.fy);
  real("Camera.cx", c.cx);
  real("Camera.cy", c.cy);
  real("Camera.k1", c.dist[0]);
  real("Camera.k2", c.dist[1]);
  real("Camera.p1", c.dist[2]);
  real("Camera.p2", c.dist[3]);
  real("Camera.k3", c.dist[4]);
  if (c.width > 0) line("Camera.width", c.width);
  if (c.height > 0) line("Camera.height", c.height);
  real("Camera.fps", s.fps);
  real("Camera.bf", s.bf);
  if (s.hasReadoutTime || s.readoutTime > 0) real("Camera.readoutTime", s.readoutTime);
  line("Camera.RGB", s.rgb ? 1 : 0);
  real("ThDepth", s.thDepth);
  if (s.hasDepthMapFactor) real("DepthMapFactor", s.depthMapFactor);
  line("ORBextractor.nFeatures", s.orb.nFeatures);
  real("ORBextractor.scaleFactor", s.orb.scaleFactor);
  line("ORBextractor.nLevels", s.orb.nLevels);
  line("ORBextractor.iniThFAST", s.orb.iniThFAST);
  line("ORBextractor.minThFAST", s.orb.minThFAST);
  const InterpolationSettings& in = s.interpolation;
  real("Interpolation.beta", in.beta);
  if (in.betaPerSecond) real("Interpolation.betaPerSecond", *in.betaPerSecond);
  line("Interpolation.maxFrames", in.maxFrames);
  line("Interpolation.allowKeyframes", in.allowKeyframes ? 1 : 0);
  if (in.synthesizedWeight) real("Interpolation.synthesizedWeight", *in.synthesizedWeight);
  if (!in.policy.empty()) o << "Interpolation.policy: \"" << in.policy << "\"\n";
  if (!in.interpolator.empty()) o << "Interpolation.interpolator: \"" << in.interpolator << "\"\n";
  if (s.loopClosing) line("loopClosing", *s.loopClosing ? 1 : 0);
  if (!s.vocabulary.empty()) o << "Vocabulary.file: \"" << s.vocabulary << "\"\n";
  f.commit();
}

}  // namespace interpslam
