#include "util/atomic_file.hpp"

#include <unistd.h>

#include "util/error.hpp"

namespace interpslam {

namespace fs = std::filesystem;

static fs::path tempName(const fs::path& path) {
  // keep the extension last so that writers choosing a format by extension still work
  fs::path tmp = path;
  tmp.replace_filename(path.stem().string() + ".tmp" + std::to_string(::getpid()) +
                       path.extension().string());
  return tmp;
}

AtomicFile::AtomicFile(fs::path path) : path_(std::move(path)), tmp_(tempName(path_)) {
  out_.open(tmp_, std::ios::out | std::ios::trunc);
  if (!out_) throw Error(path_.string(), "cannot open for writing");
  out_.precision(9);
}

AtomicFile::~AtomicFile() {
  if (!committed_) {
    out_.close();
    std::error_code ec;
    fs::remove(tmp_, ec);
  }
}

void AtomicFile::commit() {
  out_.flush();
  if (!out_) throw Error(path_.string(), "write failed");
  out_.close();
  std::error_code ec;
  fs::rename(tmp_, path_, ec);
  if (ec) throw Error(path_.string(), "cannot rename temporary file: " + ec.message());
  committed_ = true;
}

void writeFileAtomic(const fs::path& path, const std::string& text) {
  AtomicFile f(path);
  f.stream() << text;
  f.commit();
}

void writeViaTemp(const fs::path& path, const std::function<bool(const fs::path&)>& writer) {
  fs::path tmp = tempName(path);
  bool ok = false;
  try {
    ok = writer(tmp);
  } catch (...) {
    std::error_code ec;
    fs::remove(tmp, ec);
    throw;
  }
  std::error_code ec;
  if (!ok) {
    fs::remove(tmp, ec);
    throw Error(path.string(), "write failed");
  }
  fs::rename(tmp, path, ec);
  if (ec) {
    fs::remove(tmp, ec);
    throw Error(path.string(), "cannot rename temporary file: " + ec.message());
  }
}

}  // namespace interpslam
