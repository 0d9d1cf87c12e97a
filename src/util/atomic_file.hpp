#pragma once
// Output files are never written in place: write to "<path>.tmp.<pid>", then rename over <path>.
// A failure (or an exception before commit()) leaves no partial file behind.
#include <filesystem>
#include <fstream>
#include <functional>
#include <string>

namespace interpslam {

class AtomicFile {
 public:
  explicit AtomicFile(std::filesystem::path path);
  ~AtomicFile();  // removes the temporary file unless commit() succeeded
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;

  std::ofstream& stream() { return out_; }
  const std::filesystem::path& tempPath() const { return tmp_; }
  // Flushes, checks the stream, renames onto the target. Throws Error on failure.
  void commit();

 private:
  std::filesystem::path path_;
  std::filesystem::path tmp_;
  std::ofstream out_;
  bool committed_ = false;
};

// Writes the whole text atomically. Throws Error naming the file on failure.
void writeFileAtomic(const std::filesystem::path& path, const std::string& text);

// Writes a file through a callback that gets the temporary path (for writers such as cv::imwrite
// that want a file name), then renames it onto path. The callback returns false on failure.
void writeViaTemp(const std::filesystem::path& path,
                  const std::function<bool(const std::filesystem::path& tmp)>& writer);

}  // namespace interpslam
