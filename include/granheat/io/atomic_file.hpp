#pragma once
// A text file written under a temporary name beside its final path and
// renamed onto it only when complete (commit): a failed or interrupted
// write leaves no half-written file at the path (an older file there stays
// as it was).
#include <cstdio>
#include <string>

namespace granheat::io {

class AtomicFile {
 public:
  // Opens PATH.tmp for writing; IoError naming `path` if it cannot.
  explicit AtomicFile(std::string path);
  AtomicFile(const AtomicFile&) = delete;
  AtomicFile& operator=(const AtomicFile&) = delete;
  ~AtomicFile();  // removes the temporary file unless committed

  [[nodiscard]] std::FILE* get() const { return file_; }
  // Closes the temporary file and renames it onto the path; IoError on a
  // write, close or rename error (the temporary file is removed).
  void commit();

 private:
  void discard() noexcept;
  std::string path_, temporary_;
  std::FILE* file_ = nullptr;
};

}  // namespace granheat::io
