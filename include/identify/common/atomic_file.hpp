// Nothing lost: every output is written to a temporary file beside its target and renamed into
// place, so an interrupted run leaves either the old file or the new one, never half a file.
//
// The temporary is, where the system allows it (Linux, O_TMPFILE), an anonymous file that is given
// a name only for the instant of the rename: a run killed outright (SIGKILL, power loss) while
// writing leaves nothing to clean up. Otherwise it is a hidden file `.<name>.tmp-<pid>-<n>`, which
// the handler of InstallInterruptCleanup() removes when SIGINT, SIGTERM or SIGHUP arrives.
#pragma once

#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "identify/common/diagnostics.hpp"

namespace identify {

/// Outputs that appear together. Add() writes each file's contents to its temporary (flushed to
/// the disk); Commit() renames them all into place and flushes their folders. Until Commit(), and
/// whenever a write fails (read-only folder, full disk), every target keeps its old contents: a
/// batch destroyed without Commit() removes its temporaries. So a fit that cannot write its
/// report leaves the previous fitted model and FRF overlay as they were, not a mix of runs.
///
/// A target that is a symbolic link is written through the link (the file it points to is
/// replaced); a target that exists and is a device or a pipe (/dev/stdout) is written directly at
/// Commit(), there being nothing to replace atomically; a folder is refused. Add() and Commit()
/// throw IoError naming the path and the system's reason, adding that the previous file, if any,
/// is unchanged.
class AtomicWriteBatch {
 public:
  AtomicWriteBatch() = default;
  AtomicWriteBatch(const AtomicWriteBatch&) = delete;
  AtomicWriteBatch& operator=(const AtomicWriteBatch&) = delete;
  ~AtomicWriteBatch();  ///< removes the temporaries of a batch not committed

  void Add(const std::filesystem::path& path, std::string_view contents);
  void Commit();

 private:
  struct Pending {
    std::filesystem::path target;  ///< the file to replace (symbolic links resolved)
    std::filesystem::path shown;   ///< the path as the caller gave it, for messages
    std::string temp;              ///< the named temporary, once it has a name
    int fd = -1;                   ///< open anonymous temporary (O_TMPFILE), or -1
    int slot = -1;                 ///< interrupt-cleanup registration of `temp`, or -1
    std::string direct;            ///< contents of a device or pipe target, written at Commit()
    bool is_direct = false;
  };
  void Discard();
  std::vector<Pending> pending_;
};

/// One file through an AtomicWriteBatch. Creates missing parent directories. Throws IoError
/// naming the path when it cannot write (read-only directory, full disk); the old file, if any,
/// is then left untouched.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// For the program's main(): on SIGINT, SIGTERM and SIGHUP, removes the named temporaries of the
/// writes in progress, then dies of the signal as it would have (exit status 128 + signal for the
/// shell). Signals the program was started with ignored (nohup) stay ignored. Also ignores
/// SIGXFSZ, so that exceeding a file-size limit is a write error with a message, not a kill.
void InstallInterruptCleanup();

namespace internal {
/// The interrupt handler's table of named temporaries (exposed for its test): a registered path
/// is removed if SIGINT, SIGTERM or SIGHUP arrives before it is unregistered. Returns the slot,
/// or -1 if the table is full or the path too long.
int RegisterTemporary(const std::string& path);
void UnregisterTemporary(int slot);
}  // namespace internal

/// Refuses an output path that is one of the inputs (same file after resolving links), so that
/// an input is never overwritten. A check of the command line's options: throws InputError
/// naming the option and the path.
void RefuseOverwritingInputs(const std::filesystem::path& output, const std::vector<std::filesystem::path>& inputs,
                             const std::string& option_name);

/// Reads a whole input file; one that cannot be read (missing, unreadable, a folder) appends an
/// error naming it and returns nullopt.
std::optional<std::string> ReadInputFile(const std::filesystem::path& path, Diagnostics* diagnostics);

/// ReadInputFile() or throw its findings as an InputError (ValueOrThrow): for the command line
/// and tests.
std::string ReadFileToString(const std::filesystem::path& path);

}  // namespace identify
