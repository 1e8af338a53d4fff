#pragma once
// Ownership of outputs between processes: an exclusive flock(2) on a sidecar
// lock file (OUT.h5.lock for a run's output and its checkpoint,
// OUTPUT_DIR/batch.lock for a batch), taken before anything is created,
// truncated or removed, and held until the owner is done.
//
// Why a sidecar file and not HDF5's own lock: HDF5 1.10 locks the HDF5 file
// only after H5Fcreate has opened it with O_TRUNC (a second writer destroys
// the first's file and then fails on the lock); its lock is switched off by
// HDF5_USE_FILE_LOCKING=FALSE; and it cannot cover the checkpoint, which is
// renamed over (a lock on a renamed-over inode protects nothing). The
// sidecar lock exists before the output, covers the output, its checkpoint
// and the checkpoint's temporary file as one unit, and the kernel releases
// it when its process dies however it dies (no stale-lock cleanup). The lock
// file holds the owner's pid, for messages only.
//
// Within one process a lock is re-entrant: acquiring a path the process
// already holds shares that lock (flock locks of two open() of one file
// would exclude each other even in one process). Lock files are opened
// O_CLOEXEC, so processes a batch starts do not inherit its lock.
#include <memory>
#include <string>

namespace granheat::io {

class FileLock {
 public:
  FileLock() = default;
  // Takes the exclusive lock on `lock_path` (created if missing) without
  // waiting. If another process holds it: IoError "<what> is in use by
  // another process (pid N holds <lock_path>)". On a file system without
  // flock (ENOLCK, ENOSYS, EOPNOTSUPP) the returned lock is not held()
  // and the caller carries on unprotected.
  static FileLock acquire(const std::string& lock_path, const std::string& what);
  // As acquire, but while another process holds the lock it retries for up
  // to `seconds` (for short critical sections such as rewriting a summary
  // several processes share), then throws acquire's IoError.
  static FileLock acquire_waiting(const std::string& lock_path, const std::string& what, double seconds);
  // True if another live process holds the lock on `lock_path` (this
  // process's own locks do not count); never creates the file.
  static bool held_elsewhere(const std::string& lock_path);
  // The pid written in a lock file ("" if none can be read).
  static std::string owner(const std::string& lock_path);

  [[nodiscard]] bool held() const { return state_ != nullptr; }
  // Gives up this handle's share; the last share removes the lock file and
  // releases the lock (also done by the destructor).
  void release() { state_.reset(); }

  struct State;

 private:
  explicit FileLock(std::shared_ptr<State> state) : state_(std::move(state)) {}
  std::shared_ptr<State> state_;
};

// The lock file of a run's output (and of its checkpoint).
inline std::string output_lock_path(const std::string& output) { return output + ".lock"; }

}  // namespace granheat::io
