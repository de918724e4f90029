#include "identify/common/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <random>
#include <sstream>

#include "identify/common/diagnostics.hpp"

namespace identify {
namespace fs = std::filesystem;

void WriteFileAtomically(const fs::path& path, std::string_view contents) {
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  std::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw InputError(path.string(), 0, "", "cannot create directory '" + parent.string() + "': " + ec.message());

  // The temporary name is unique per process and call, and hidden, so that a reader of the
  // directory never mistakes it for an output.
  static thread_local std::mt19937_64 rng{std::random_device{}()};
  const fs::path tmp = parent / ("." + path.filename().string() + ".tmp-" + std::to_string(::getpid()) + "-" +
                                 std::to_string(rng() % 1000000000ULL));
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(path.string(), 0, "", std::string("cannot write: ") + std::strerror(errno));
  auto fail = [&](const char* what) {
    const int err = errno;
    ::close(fd);
    ::unlink(tmp.c_str());
    throw InputError(path.string(), 0, "", std::string(what) + ": " + std::strerror(err) +
                                               " (the previous file, if any, is unchanged)");
  };
  size_t written = 0;
  while (written < contents.size()) {
    const ssize_t n = ::write(fd, contents.data() + written, contents.size() - written);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("cannot write");
    }
    written += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0) fail("cannot flush");
  if (::close(fd) != 0) {
    ::unlink(tmp.c_str());
    throw InputError(path.string(), 0, "", std::string("cannot close: ") + std::strerror(errno));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    throw InputError(path.string(), 0, "", std::string("cannot rename into place: ") + std::strerror(err));
  }
}

void RefuseOverwritingInputs(const fs::path& output, const std::vector<fs::path>& inputs,
                             const std::string& option_name) {
  std::error_code ec;
  for (const auto& input : inputs) {
    if (fs::exists(output, ec) && fs::exists(input, ec) && fs::equivalent(output, input, ec)) {
      throw InputError("", 0, option_name,
                       "output path '" + output.string() + "' is the input '" + input.string() +
                           "': refusing to overwrite an input; choose another output path");
    }
    if (fs::weakly_canonical(output, ec) == fs::weakly_canonical(input, ec)) {
      throw InputError("", 0, option_name,
                       "output path '" + output.string() + "' is the input '" + input.string() +
                           "': refusing to overwrite an input; choose another output path");
    }
  }
}

std::string ReadFileToString(const fs::path& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) throw InputError(path.string(), 0, "", "is a directory, expected a file");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path.string(), 0, "", std::string("cannot open for reading: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path.string(), 0, "", "read error");
  return ss.str();
}

}  // namespace identify
