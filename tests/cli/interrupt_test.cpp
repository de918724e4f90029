// Nothing lost when a run is interrupted: the built program, fitting with many starts into a
// folder that holds a previous run's outputs, is stopped by SIGTERM, SIGINT or SIGKILL in the
// middle of the multistart, and while writing; each time the old files are intact and no
// temporary file remains.
//
// "In the middle" is decided by what the program has done, not by a delay: the test waits until
// the program has used some CPU time (it is then inside the fit, which has read its inputs), or
// until it has printed its result (it is then writing; the report goes to a named pipe that
// nobody reads, so the program waits there, its outputs prepared but not renamed into place).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "support/cli_files.hpp"
#include "support/run_cli.hpp"
#include "support/test_models.hpp"

extern char** environ;

namespace identify {
namespace {

const std::vector<std::string> kOutputs = {"fitted_model.json", "frf_fit.csv", "report.html"};

class Interrupt : public ::testing::Test {
 protected:
  void SetUp() override {
    std::filesystem::create_directories(dir_ / "out");
    for (const auto& name : kOutputs) testing::WriteText(dir_ / ("out/" + name), "previous run's " + name + "\n");
  }
  void TearDown() override {
    if (pid_ > 0) {
      ::kill(pid_, SIGKILL);
      ::waitpid(pid_, nullptr, 0);
    }
    if (out_fd_ >= 0) ::close(out_fd_);
  }

  // Starts `identify <args>` with stdout into a pipe (read by WaitForOutput) and stderr to a file.
  void Start(const std::vector<std::string>& args) {
    std::vector<std::string> argv_s = {IDENTIFY_BINARY};
    argv_s.insert(argv_s.end(), args.begin(), args.end());
    std::vector<char*> argv;
    for (auto& a : argv_s) argv.push_back(a.data());
    argv.push_back(nullptr);
    int fds[2];
    ASSERT_EQ(::pipe(fds), 0);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    const std::string err = dir_ / "stderr.txt";
    posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    // Default signal actions in the child, whatever the test runner ignores.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    sigset_t defaults;
    sigemptyset(&defaults);
    for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&defaults, sig);
    posix_spawnattr_setsigdefault(&attr, &defaults);
    sigset_t none;
    sigemptyset(&none);
    posix_spawnattr_setsigmask(&attr, &none);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETSIGDEF | POSIX_SPAWN_SETSIGMASK);
    ASSERT_EQ(posix_spawn(&pid_, argv[0], &actions, &attr, argv.data(), environ), 0);
    posix_spawnattr_destroy(&attr);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[1]);
    out_fd_ = fds[0];
  }

  // CPU time the child has used [s], from /proc/<pid>/stat (utime + stime); -1 once it is gone.
  double CpuSeconds() const {
    std::ifstream in("/proc/" + std::to_string(pid_) + "/stat");
    std::string stat((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
    const size_t close = stat.rfind(')');
    if (close == std::string::npos) return -1;
    std::istringstream fields(stat.substr(close + 2));
    std::string state, f;
    fields >> state;
    if (state == "Z") return -1;
    for (int i = 0; i < 10; ++i) fields >> f;  // fields 4..13
    long utime = 0, stime = 0;
    fields >> utime >> stime;
    return static_cast<double>(utime + stime) / static_cast<double>(::sysconf(_SC_CLK_TCK));
  }

  // Waits until the child has used `seconds` of CPU time; false if it ended first.
  bool WaitForCpu(double seconds) {
    while (true) {
      const double t = CpuSeconds();
      if (t < 0) return false;
      if (t >= seconds) return true;
      ::usleep(20000);
    }
  }

  // Reads the child's stdout until it holds `text`; false if the child closed it first.
  bool WaitForOutput(const std::string& text) {
    char buf[4096];
    while (out_.find(text) == std::string::npos) {
      const ssize_t n = ::read(out_fd_, buf, sizeof(buf));
      if (n <= 0) return false;
      out_.append(buf, static_cast<size_t>(n));
    }
    return true;
  }

  // Sends `sig` and expects the child to die of it.
  void KillAndReap(int sig) {
    ASSERT_EQ(::kill(pid_, sig), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid_, &status, 0), pid_);
    pid_ = -1;
    EXPECT_TRUE(WIFSIGNALED(status)) << "exit status " << WEXITSTATUS(status) << "\n"
                                     << testing::ReadText(dir_ / "stderr.txt");
    if (WIFSIGNALED(status)) {
      EXPECT_EQ(WTERMSIG(status), sig);
    }
  }

  void ExpectPreviousRunIntact() {
    for (const auto& name : kOutputs)
      EXPECT_EQ(testing::ReadText(dir_ / ("out/" + name)), "previous run's " + name + "\n") << name;
    EXPECT_EQ(dir_.Entries("out"), (std::vector<std::string>{"fitted_model.json", "frf_fit.csv", "report.html"}))
        << "a temporary file was left behind";
  }

  // A fit that runs long: many starts on one thread.
  std::vector<std::string> LongFit() const {
    return {testing::SourcePath("models/droop_rein.json"),
            testing::SourcePath("measurements/droop_rein/frf.csv"),
            "-o",
            dir_ / "out",
            "--starts",
            "100000",
            "--threads",
            "1"};
  }

  testing::TempDir dir_;
  pid_t pid_ = -1;
  int out_fd_ = -1;
  std::string out_;
};

TEST_F(Interrupt, SigtermInTheMultistartLeavesThePreviousOutputs) {
  Start(LongFit());
  ASSERT_TRUE(WaitForCpu(0.5)) << testing::ReadText(dir_ / "stderr.txt");
  KillAndReap(SIGTERM);
  ExpectPreviousRunIntact();
}

TEST_F(Interrupt, SigintInTheMultistartLeavesThePreviousOutputs) {
  Start(LongFit());
  ASSERT_TRUE(WaitForCpu(0.5)) << testing::ReadText(dir_ / "stderr.txt");
  KillAndReap(SIGINT);
  ExpectPreviousRunIntact();
}

// While writing: the outputs are prepared, the program waits to write the report into a pipe.
// Neither an interrupt nor a kill (no handler runs) leaves a temporary or a changed file.
TEST_F(Interrupt, AnyKillWhileWritingLeavesThePreviousOutputs) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();  // the program waits in writing the report
  for (const int sig : {SIGTERM, SIGINT, SIGKILL}) {
    SCOPED_TRACE(sig);
    const std::string fifo = dir_ / "report.fifo";
    std::filesystem::remove(fifo);
    ASSERT_EQ(::mkfifo(fifo.c_str(), 0644), 0);
    out_.clear();
    Start({testing::SourcePath("models/droop_rein.json"), testing::SourcePath("measurements/droop_rein/frf.csv"), "-o",
           dir_ / "out", "--starts", "2", "--report", fifo});
    ASSERT_TRUE(WaitForOutput("\nstarts: ")) << out_ << testing::ReadText(dir_ / "stderr.txt");
    KillAndReap(sig);
    ::close(out_fd_);
    out_fd_ = -1;
    ExpectPreviousRunIntact();
  }
}

// Left to finish, the same run replaces all three files with complete new ones.
TEST_F(Interrupt, AnUninterruptedRunReplacesEveryOutput) {
  IDENTIFY_SKIP_WITHOUT_HTML_REPORT();  // the report is one of the three
  Start({testing::SourcePath("models/droop_rein.json"), testing::SourcePath("measurements/droop_rein/frf.csv"), "-o",
         dir_ / "out", "--starts", "2"});
  WaitForOutput("\nwrote: ");
  int status = 0;
  ASSERT_EQ(::waitpid(pid_, &status, 0), pid_);
  pid_ = -1;
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0) << out_ << testing::ReadText(dir_ / "stderr.txt");
  EXPECT_EQ(dir_.Entries("out"), (std::vector<std::string>{"fitted_model.json", "frf_fit.csv", "report.html"}));
  Diagnostics d;
  EXPECT_TRUE(LoadChainModel(dir_ / "out/fitted_model.json", &d)) << d.ToString();
  const std::string report = testing::ReadText(dir_ / "out/report.html");
  EXPECT_EQ(report.substr(report.size() - 8), "</html>\n");
}

}  // namespace
}  // namespace identify
