// Nothing lost: every output is written to a temporary file beside its target and renamed into
// place, so an interrupted run leaves either the old file or the new one, never half a file.
#pragma once

#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace identify {

/// Writes `contents` to `path` atomically (temporary file in the same directory, fsync, rename).
/// Creates missing parent directories. Throws InputError naming the path when it cannot write
/// (read-only directory, full disk); the old file, if any, is then left untouched.
void WriteFileAtomically(const std::filesystem::path& path, std::string_view contents);

/// Refuses an output path that is one of the inputs (same file after resolving links), so that
/// an input is never overwritten. Throws InputError naming the option and the path.
void RefuseOverwritingInputs(const std::filesystem::path& output,
                             const std::vector<std::filesystem::path>& inputs,
                             const std::string& option_name);

/// Reads a whole file; throws InputError naming the file when it cannot be read.
std::string ReadFileToString(const std::filesystem::path& path);

}  // namespace identify
