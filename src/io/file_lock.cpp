#include "granheat/io/file_lock.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <mutex>
#include <string>
#include <thread>

#include "granheat/core/error.hpp"

namespace granheat::io {

struct FileLock::State {
  std::string key, path;
  int fd = -1;
  State(std::string k, std::string p, int f) : key(std::move(k)), path(std::move(p)), fd(f) {}
  State(const State&) = delete;
  State& operator=(const State&) = delete;
  ~State();
};

namespace {

std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}
// The locks this process holds, by absolute path.
std::map<std::string, std::weak_ptr<FileLock::State>>& registry() {
  static std::map<std::string, std::weak_ptr<FileLock::State>> r;
  return r;
}

std::string key_of(const std::string& path) {
  std::error_code ec;
  const std::filesystem::path p = std::filesystem::weakly_canonical(std::filesystem::absolute(path, ec), ec);
  return ec ? path : p.string();
}

bool same_inode(int fd, const std::string& path) {
  struct stat a = {};
  struct stat b = {};
  return ::fstat(fd, &a) == 0 && ::stat(path.c_str(), &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino;
}

bool locking_unsupported(int err) { return err == ENOLCK || err == ENOSYS || err == EOPNOTSUPP; }

[[noreturn]] void throw_lock_error(const std::string& lock_path, const std::string& what, const char* action, int err) {
  throw IoError(std::string(action) + " '" + lock_path + "' of " + what + ": " + std::strerror(err));
}

[[noreturn]] void throw_in_use(const std::string& lock_path, const std::string& what) {
  const std::string pid = FileLock::owner(lock_path);
  throw IoError(what + " is in use by another process (" + (pid.empty() ? "" : "pid " + pid + " ") +
                "holds the lock '" + lock_path + "'); nothing was changed");
}

}  // namespace

FileLock::State::~State() {
  // Unlinked while still locked, and only if the path is still this lock's
  // file: a process that opened it meanwhile finds it unlinked after its
  // flock and retries on a new file (acquire checks the inode).
  if (same_inode(fd, path)) ::unlink(path.c_str());
  ::close(fd);
  const std::lock_guard<std::mutex> guard(registry_mutex());
  const auto it = registry().find(key);
  if (it != registry().end() && it->second.expired()) registry().erase(it);
}

std::string FileLock::owner(const std::string& lock_path) {
  std::ifstream in(lock_path);
  std::string pid;
  in >> pid;
  return pid;
}

FileLock FileLock::acquire(const std::string& lock_path, const std::string& what) {
  const std::string key = key_of(lock_path);
  const std::lock_guard<std::mutex> guard(registry_mutex());
  if (const auto it = registry().find(key); it != registry().end())
    if (std::shared_ptr<State> existing = it->second.lock()) return FileLock(existing);
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) throw_lock_error(lock_path, what, "cannot create the lock file", errno);
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      const int err = errno;
      ::close(fd);
      if (locking_unsupported(err)) return FileLock();
      if (err == EWOULDBLOCK) throw_in_use(lock_path, what);
      throw_lock_error(lock_path, what, "cannot lock", err);
    }
    if (!same_inode(fd, lock_path)) {  // the previous owner removed it between our open and flock
      ::close(fd);
      continue;
    }
    const std::string pid = std::to_string(::getpid()) + "\n";
    if (::ftruncate(fd, 0) != 0 || ::write(fd, pid.data(), pid.size()) < 0) {
      // (the pid is only for messages)
    }
    auto state = std::make_shared<State>(key, lock_path, fd);
    registry()[key] = state;
    return FileLock(state);
  }
  throw IoError("cannot lock '" + lock_path + "' of " + what + ": the lock file keeps being replaced");
}

FileLock FileLock::acquire_waiting(const std::string& lock_path, const std::string& what, double seconds) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  for (;;) {
    try {
      return acquire(lock_path, what);
    } catch (const IoError&) {
      // Only "in use" is worth waiting for; the holder may also have let go
      // between the failed flock and this check (then simply try again).
      if (std::chrono::steady_clock::now() >= deadline) throw;
      if (!held_elsewhere(lock_path) && std::filesystem::exists(lock_path)) throw;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
}

bool FileLock::held_elsewhere(const std::string& lock_path) {
  {
    const std::lock_guard<std::mutex> guard(registry_mutex());
    if (const auto it = registry().find(key_of(lock_path)); it != registry().end() && !it->second.expired())
      return false;
  }
  const int fd = ::open(lock_path.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;  // no lock file: nobody holds it
  const bool locked = ::flock(fd, LOCK_SH | LOCK_NB) != 0 && errno == EWOULDBLOCK;
  ::close(fd);  // (releases the shared lock if it was taken)
  return locked;
}

}  // namespace granheat::io
