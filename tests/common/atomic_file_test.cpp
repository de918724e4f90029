#include "identify/common/atomic_file.hpp"

#include <gtest/gtest.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <unistd.h>

#include <csignal>
#include <filesystem>
#include <fstream>

#include "identify/common/diagnostics.hpp"

namespace identify {
namespace {

namespace fs = std::filesystem;

// A fresh folder per test (ctest runs tests in parallel processes).
class AtomicFile : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("identify_atomic_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()) + "_" +
            std::to_string(::getpid()));
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  // Every entry of the folder, hidden temporaries included.
  int Entries() const {
    int n = 0;
    for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_)) ++n;
    return n;
  }
  static void Write(const fs::path& p, const std::string& text) { std::ofstream(p, std::ios::binary) << text; }
  static std::string Message(const InputError& e) { return e.diagnostics().first_error().ToString(); }
  static std::string Message(const IoError& e) { return e.diagnostics().first_error().ToString(); }

  fs::path dir_;
};

TEST_F(AtomicFile, WritesAndReplacesWholeFiles) {
  const auto path = dir_ / "sub" / "out.txt";
  WriteFileAtomically(path, "first");
  EXPECT_EQ(ReadFileToString(path), "first");
  WriteFileAtomically(path, "second, longer");
  EXPECT_EQ(ReadFileToString(path), "second, longer");
  int entries = 0;  // no temporary file is left behind
  for ([[maybe_unused]] const auto& e : fs::directory_iterator(dir_ / "sub")) ++entries;
  EXPECT_EQ(entries, 1);
}

TEST_F(AtomicFile, KeepsThePermissionsOfTheFileItReplaces) {
  const auto path = dir_ / "out.txt";
  Write(path, "old");
  fs::permissions(path, fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
  WriteFileAtomically(path, "new");
  EXPECT_EQ(fs::status(path).permissions(), fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read);
}

TEST_F(AtomicFile, ABatchNotCommittedChangesNothingAndLeavesNoTemporary) {
  Write(dir_ / "a", "old a");
  Write(dir_ / "b", "old b");
  {
    AtomicWriteBatch batch;
    batch.Add(dir_ / "a", "new a");
    batch.Add(dir_ / "b", "new b");
    batch.Add(dir_ / "c", "new c");
  }  // e.g. an exception between writing and committing
  EXPECT_EQ(ReadFileToString(dir_ / "a"), "old a");
  EXPECT_EQ(ReadFileToString(dir_ / "b"), "old b");
  EXPECT_FALSE(fs::exists(dir_ / "c"));
  EXPECT_EQ(Entries(), 2);
}

TEST_F(AtomicFile, ABatchCommitsEveryFile) {
  Write(dir_ / "a", "old a");
  AtomicWriteBatch batch;
  batch.Add(dir_ / "a", "new a");
  batch.Add(dir_ / "b", "new b");
  batch.Commit();
  EXPECT_EQ(ReadFileToString(dir_ / "a"), "new a");
  EXPECT_EQ(ReadFileToString(dir_ / "b"), "new b");
  EXPECT_EQ(Entries(), 2);
}

// A full disk, simulated by a file-size limit (RLIMIT_FSIZE; with SIGXFSZ ignored, as
// InstallInterruptCleanup() does, the write fails with EFBIG instead of killing the process).
TEST_F(AtomicFile, AWriteThatFailsHalfWayLeavesEveryOldFile) {
  Write(dir_ / "a", "old a");
  Write(dir_ / "b", "old b");
  rlimit old_limit{};
  ASSERT_EQ(::getrlimit(RLIMIT_FSIZE, &old_limit), 0);
  const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);
  rlimit small = old_limit;
  small.rlim_cur = 4096;
  ASSERT_EQ(::setrlimit(RLIMIT_FSIZE, &small), 0);
  std::string message;
  try {
    AtomicWriteBatch batch;
    batch.Add(dir_ / "a", "new a");                   // fits
    batch.Add(dir_ / "b", std::string(100000, 'x'));  // does not
    batch.Commit();
  } catch (const IoError& e) {
    message = Message(e);
  }
  ::setrlimit(RLIMIT_FSIZE, &old_limit);
  std::signal(SIGXFSZ, old_handler);
  EXPECT_EQ(message, (dir_ / "b").string() +
                         ": error: cannot write: File too large (the previous file, if any, is "
                         "unchanged)");
  EXPECT_EQ(ReadFileToString(dir_ / "a"), "old a");  // not "new a": the batch is all or nothing
  EXPECT_EQ(ReadFileToString(dir_ / "b"), "old b");
  EXPECT_EQ(Entries(), 2);
}

TEST_F(AtomicFile, WritesThroughASymbolicLink) {
  Write(dir_ / "real.txt", "old");
  fs::create_symlink(dir_ / "real.txt", dir_ / "link.txt");
  WriteFileAtomically(dir_ / "link.txt", "new");
  EXPECT_TRUE(fs::is_symlink(dir_ / "link.txt"));
  EXPECT_EQ(ReadFileToString(dir_ / "real.txt"), "new");
  EXPECT_EQ(Entries(), 2);
}

TEST_F(AtomicFile, WritesADeviceDirectlyAndReportsAFullOne) {
  WriteFileAtomically("/dev/null", "discarded");
  try {
    WriteFileAtomically("/dev/full", "no room");  // writes fail with ENOSPC, as on a full disk
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(Message(e),
              "/dev/full: error: cannot write: No space left on device (the previous file, if any, is "
              "unchanged)");
  }
  EXPECT_TRUE(fs::is_character_file("/dev/full"));  // not replaced by a regular file
}

TEST_F(AtomicFile, RefusesAFolder) {
  try {
    WriteFileAtomically(dir_, "x");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(Message(e), dir_.string() + ": error: is a directory; expected the path of a file to write");
  }
}

TEST_F(AtomicFile, UnwritableDirectoryIsAnIoError) {
  EXPECT_THROW(WriteFileAtomically("/proc/identify_cannot_write_here/x", "x"), IoError);
  // A folder that cannot be created (a file is in the way): the error names the path, nothing is left.
  Write(dir_ / "file", "a file");
  try {
    WriteFileAtomically(dir_ / "file" / "sub" / "x", "x");
    FAIL() << "expected IoError";
  } catch (const IoError& e) {
    EXPECT_EQ(Message(e).rfind((dir_ / "file" / "sub" / "x").string() + ": error: cannot create directory '", 0), 0u)
        << Message(e);
  }
  EXPECT_EQ(Entries(), 1);
}

TEST_F(AtomicFile, ReadsAnInputFileOrReportsWhyNot) {
  Write(dir_ / "in.txt", "contents");
  Diagnostics d;
  EXPECT_EQ(ReadInputFile(dir_ / "in.txt", &d), "contents");
  EXPECT_FALSE(ReadInputFile(dir_ / "missing.txt", &d));
  EXPECT_FALSE(ReadInputFile(dir_, &d));
  EXPECT_EQ(d.ToString(), (dir_ / "missing.txt").string() +
                              ": error: cannot open for reading: No such file or directory\n" + dir_.string() +
                              ": error: is a directory, expected a file\n");
  try {
    ReadFileToString(dir_ / "missing.txt");
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_EQ(Message(e),
              (dir_ / "missing.txt").string() + ": error: cannot open for reading: No such file or directory");
  }
}

TEST_F(AtomicFile, RefusesToOverwriteAnInput) {
  const auto input = dir_ / "in.csv";
  Write(input, "data");
  fs::create_symlink(input, dir_ / "link.csv");
  fs::create_hard_link(input, dir_ / "hard.csv");
  EXPECT_THROW(RefuseOverwritingInputs(input, {input}, "-o"), InputError);
  EXPECT_THROW(RefuseOverwritingInputs(dir_ / "." / "in.csv", {input}, "-o"), InputError);
  EXPECT_THROW(RefuseOverwritingInputs(dir_ / "link.csv", {input}, "-o"), InputError);
  EXPECT_THROW(RefuseOverwritingInputs(dir_ / "hard.csv", {input}, "-o"), InputError);
  EXPECT_NO_THROW(RefuseOverwritingInputs(dir_ / "out.csv", {input}, "-o"));
  try {
    RefuseOverwritingInputs(input, {input}, "--stab");
  } catch (const InputError& e) {
    EXPECT_EQ(Message(e), "error: field '--stab': output path '" + input.string() + "' is the input '" +
                              input.string() + "': refusing to overwrite an input; choose another output path");
  }
}

// The signal handler: a registered temporary is removed, and the process dies of the signal.
TEST_F(AtomicFile, AnInterruptRemovesTheRegisteredTemporaries) {
  // The "fast" death test (fork without exec): the child shares this test's folder and paths.
  const auto temp = dir_ / ".out.txt.tmp-1-2-3";
  const auto kept = dir_ / "out.txt";
  Write(temp, "half a file");
  Write(kept, "old");
  EXPECT_EXIT(
      {
        InstallInterruptCleanup();
        internal::RegisterTemporary(temp.string());
        std::raise(SIGTERM);
      },
      ::testing::KilledBySignal(SIGTERM), "");
  EXPECT_FALSE(fs::exists(temp));
  EXPECT_EQ(ReadFileToString(kept), "old");
}

}  // namespace
}  // namespace identify
