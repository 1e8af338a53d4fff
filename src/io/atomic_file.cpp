// A file written under a temporary name and renamed when complete (atomic_file.hpp).
#include "granheat/io/atomic_file.hpp"

#include <cerrno>
#include <cstring>
#include <utility>

#include "granheat/core/error.hpp"

namespace granheat::io {

AtomicFile::AtomicFile(std::string path) : path_(std::move(path)), temporary_(path_ + ".tmp") {
  file_ = std::fopen(temporary_.c_str(), "w");
  if (file_ == nullptr) throw IoError(path_ + ": cannot create: " + std::strerror(errno));
}

AtomicFile::~AtomicFile() { discard(); }

void AtomicFile::discard() noexcept {
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove(temporary_.c_str());
  }
}

void AtomicFile::commit() {
  if (file_ == nullptr) throw IoError(path_ + ": written already");
  if (std::ferror(file_) != 0) {
    discard();
    throw IoError(path_ + ": write error");
  }
  std::FILE* f = std::exchange(file_, nullptr);
  if (std::fclose(f) != 0) {
    const int error = errno;
    std::remove(temporary_.c_str());
    throw IoError(path_ + ": write error on close: " + std::strerror(error));
  }
  if (std::rename(temporary_.c_str(), path_.c_str()) != 0) {
    const int error = errno;
    std::remove(temporary_.c_str());
    throw IoError(path_ + ": cannot rename the finished file onto it: " + std::strerror(error));
  }
}

}  // namespace granheat::io
