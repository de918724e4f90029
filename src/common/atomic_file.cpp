#include "identify/common/atomic_file.hpp"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <random>
#include <set>
#include <sstream>

#include "identify/common/diagnostics.hpp"

namespace identify {
namespace fs = std::filesystem;
namespace {

// --- the named temporaries that exist now, for the signal handler ---------------------------
// A fixed table of lock-free slots: the handler may only read memory and call unlink().
constexpr int kSlots = 64;
constexpr size_t kMaxPath = 4096;
enum SlotState : int { kFree = 0, kFilling = 1, kInUse = 2 };
struct Slot {
  std::atomic<int> state{kFree};
  char path[kMaxPath];
};
Slot g_slots[kSlots];
static_assert(std::atomic<int>::is_always_lock_free, "the signal handler reads the slots");

}  // namespace

// Registered before the file is created, unregistered once it is renamed or removed: the
// handler may unlink a name that does not exist yet (harmless), never miss one that does.
int internal::RegisterTemporary(const std::string& path) {
  if (path.size() >= kMaxPath) return -1;
  for (int i = 0; i < kSlots; ++i) {
    int expected = kFree;
    if (g_slots[i].state.compare_exchange_strong(expected, kFilling)) {
      std::memcpy(g_slots[i].path, path.c_str(), path.size() + 1);
      g_slots[i].state.store(kInUse);
      return i;
    }
  }
  return -1;  // more than kSlots writes at once: this one is not cleaned on a signal
}

void internal::UnregisterTemporary(int slot) {
  if (slot >= 0) g_slots[slot].state.store(kFree);
}

namespace {
using internal::RegisterTemporary;
using internal::UnregisterTemporary;

void RemoveTemporariesAndDie(int sig) {
  for (Slot& s : g_slots)
    if (s.state.load() == kInUse) ::unlink(s.path);
  // SA_RESETHAND restored the default action; the signal raised here is delivered when the
  // handler returns, and the process dies of it as it would have without the handler.
  ::raise(sig);
}

IoError WriteError(const fs::path& shown, const std::string& what, int err) {
  return IoError(shown.string(), what + ": " + std::strerror(err) + " (the previous file, if any, is unchanged)");
}

// Writes everything or returns false with errno set (a full disk gives ENOSPC here or at fsync).
bool WriteAll(int fd, std::string_view contents) {
  size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      return false;
    }
    written += static_cast<size_t>(n);
  }
  return true;
}

fs::path ParentOf(const fs::path& target) { return target.has_parent_path() ? target.parent_path() : fs::path("."); }

// Hidden and unique per process and call, so that a reader of the folder never takes it for an
// output and two runs writing into one folder do not collide.
std::string TemporaryName(const fs::path& target) {
  static std::atomic<unsigned long long> counter{0};
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  return (ParentOf(target) / ("." + target.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                              std::to_string(counter++) + "-" + std::to_string(rng() % 1000000ULL)))
      .string();
}

}  // namespace

AtomicWriteBatch::~AtomicWriteBatch() { Discard(); }

void AtomicWriteBatch::Discard() {
  for (Pending& p : pending_) {
    if (p.fd >= 0) ::close(p.fd);  // an anonymous temporary vanishes with its descriptor
    if (!p.temp.empty()) ::unlink(p.temp.c_str());
    UnregisterTemporary(p.slot);
  }
  pending_.clear();
}

void AtomicWriteBatch::Add(const fs::path& path, std::string_view contents) {
  Pending p;
  p.shown = path;
  p.target = path;
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);  // through symbolic links
  if (fs::exists(st)) {
    if (fs::is_directory(st)) throw IoError(path.string(), "is a directory; expected the path of a file to write");
    if (!fs::is_regular_file(st)) {
      // A device or a pipe: nothing to replace atomically (and renaming over /dev/... would
      // replace the device itself).
      p.is_direct = true;
      p.direct.assign(contents);
      pending_.push_back(std::move(p));
      return;
    }
  }
  if (fs::is_symlink(path, ec)) {
    // Replace the file the link points to, not the link (a dangling link's target is created).
    const fs::path resolved = fs::weakly_canonical(path, ec);
    if (!ec) p.target = resolved;
  }
  const fs::path parent = ParentOf(p.target);
  fs::create_directories(parent, ec);
  if (ec) throw IoError(path.string(), "cannot create directory '" + parent.string() + "': " + ec.message());
  struct stat old {};
  const bool replaces = ::stat(p.target.c_str(), &old) == 0;

  int fd = -1;
#ifdef O_TMPFILE
  // Anonymous until Commit() links it (through /proc/self/fd): a kill leaves nothing behind.
  if (::access("/proc/self/fd", X_OK) == 0) fd = ::open(parent.c_str(), O_TMPFILE | O_WRONLY | O_CLOEXEC, 0644);
#endif
  const bool anonymous = fd >= 0;
  if (!anonymous) {
    p.temp = TemporaryName(p.target);
    p.slot = RegisterTemporary(p.temp);
    fd = ::open(p.temp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0) {
      const int err = errno;
      UnregisterTemporary(p.slot);
      throw WriteError(path, "cannot write", err);
    }
  } else {
    p.fd = fd;
  }
  pending_.push_back(std::move(p));  // from here the destructor removes the temporary
  auto fail = [&](const char* what) {
    const int err = errno;
    if (!anonymous) ::close(fd);
    throw WriteError(path, what, err);
  };
  if (replaces) ::fchmod(fd, old.st_mode & 07777);  // the new file keeps the old one's permissions
  if (!WriteAll(fd, contents)) fail("cannot write");
  if (::fsync(fd) != 0) fail("cannot flush to the disk");
  if (!anonymous && ::close(fd) != 0) throw WriteError(path, "cannot close", errno);
}

void AtomicWriteBatch::Commit() {
  // Devices and pipes first: if one fails (/dev/full), no file of the batch has been replaced.
  for (Pending& p : pending_) {
    if (!p.is_direct) continue;
    const int fd = ::open(p.target.c_str(), O_WRONLY | O_CLOEXEC);
    if (fd < 0) throw WriteError(p.shown, "cannot write", errno);
    const bool ok = WriteAll(fd, p.direct);
    const int err = errno;
    if (::close(fd) != 0 || !ok) throw WriteError(p.shown, "cannot write", ok ? errno : err);
  }
  std::set<std::string> folders;
  for (Pending& p : pending_) {
    if (p.is_direct) continue;
    if (p.fd >= 0) {
      p.temp = TemporaryName(p.target);
      p.slot = RegisterTemporary(p.temp);
      const std::string self = "/proc/self/fd/" + std::to_string(p.fd);
      if (::linkat(AT_FDCWD, self.c_str(), AT_FDCWD, p.temp.c_str(), AT_SYMLINK_FOLLOW) != 0) {
        const int err = errno;
        p.temp.clear();
        throw WriteError(p.shown, "cannot give the temporary file a name", err);
      }
      ::close(p.fd);
      p.fd = -1;
    }
    if (::rename(p.temp.c_str(), p.target.c_str()) != 0) throw WriteError(p.shown, "cannot rename into place", errno);
    p.temp.clear();
    UnregisterTemporary(p.slot);
    p.slot = -1;
    folders.insert(ParentOf(p.target).string());
  }
  // The renames themselves reach the disk only with their folder.
  for (const std::string& folder : folders) {
    const int dfd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (dfd >= 0) {
      ::fsync(dfd);
      ::close(dfd);
    }
  }
  pending_.clear();
}

void WriteFileAtomically(const fs::path& path, std::string_view contents) {
  AtomicWriteBatch batch;
  batch.Add(path, contents);
  batch.Commit();
}

void InstallInterruptCleanup() {
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) {
    struct sigaction old {};
    if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue;
    struct sigaction sa {};
    sa.sa_handler = &RemoveTemporariesAndDie;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    ::sigaction(sig, &sa, nullptr);
  }
  ::signal(SIGXFSZ, SIG_IGN);
}

void RefuseOverwritingInputs(const fs::path& output, const std::vector<fs::path>& inputs,
                             const std::string& option_name) {
  for (const auto& input : inputs) {
    std::error_code ec_exists, ec_same, ec_out, ec_in;
    bool same = fs::exists(output, ec_exists) && fs::exists(input, ec_exists) &&
                fs::equivalent(output, input, ec_same) && !ec_same;
    if (!same) {
      // Not (yet) there, or not comparable: compare the paths with links and '..' resolved.
      const fs::path out = fs::weakly_canonical(output, ec_out), in = fs::weakly_canonical(input, ec_in);
      same = !ec_out && !ec_in && out == in;
    }
    if (same)
      throw InputError("", 0, option_name,
                       "output path '" + output.string() + "' is the input '" + input.string() +
                           "': refusing to overwrite an input; choose another output path");
  }
}

std::optional<std::string> ReadInputFile(const fs::path& path, Diagnostics* diagnostics) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) {
    diagnostics->Error(path.string(), 0, "", "is a directory, expected a file");
    return std::nullopt;
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diagnostics->Error(path.string(), 0, "", std::string("cannot open for reading: ") + std::strerror(errno));
    return std::nullopt;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    diagnostics->Error(path.string(), 0, "", "read error");
    return std::nullopt;
  }
  return ss.str();
}

std::string ReadFileToString(const fs::path& path) {
  Diagnostics d;
  return ValueOrThrow(ReadInputFile(path, &d), d);
}

}  // namespace identify
