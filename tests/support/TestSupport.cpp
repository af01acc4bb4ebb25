// Shared test helpers: scratch folders and running programs without a shell.
#include "support/TestSupport.h"

#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <spawn.h>
#include <sys/file.h>
#include <sys/resource.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>
#include <thread>

#include <gtest/gtest.h>

extern char** environ;

namespace flame::test {

namespace fs = std::filesystem;

std::string sourceDir() { return FLAME_SOURCE_DIR; }
std::string binaryDir() { return FLAME_BINARY_DIR; }
std::string flamectl() { return FLAMECTL_PATH; }

namespace {
/// Where every test folder lives: $FLAME_TEST_TMP, or flame-tests in the system temp dir.
fs::path testRoot() {
  const char* base = std::getenv("FLAME_TEST_TMP");
  return base ? fs::path(base) : fs::temp_directory_path() / "flame-tests";
}
}  // namespace

std::string sharedOnce(const std::string& key, const std::function<bool(const std::string& dir)>& make) {
  const fs::path root = testRoot() / "shared";
  std::error_code ec;
  fs::create_directories(root, ec);
  const fs::path dir = root / key, stampFile = root / (key + ".done");
  // Remade when flamectl or the test program itself (which may make it with library code) changed.
  std::string stamp;
  for (const char* file : {FLAMECTL_PATH, "/proc/self/exe"}) {
    struct stat st {};
    stamp += ::stat(file, &st) == 0 ? std::to_string(st.st_size) + " " + std::to_string(st.st_mtim.tv_sec) + "." +
                                          std::to_string(st.st_mtim.tv_nsec) + "\n"
                                    : std::string("missing ") + file + "\n";
  }
  const std::string lockPath = (root / (key + ".lock")).string();
  const int fd = ::open(lockPath.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd < 0) {
    ADD_FAILURE() << lockPath << ": cannot open the lock";
    return {};
  }
  while (::flock(fd, LOCK_EX) != 0 && errno == EINTR) {
  }
  bool ok = readFile(stampFile.string()) == stamp && fs::is_directory(dir);
  if (!ok) {
    fs::remove(stampFile, ec);
    fs::remove_all(dir, ec);
    fs::create_directories(dir, ec);
    ok = make(dir.string());
    if (ok) writeFile(stampFile.string(), stamp);
  }
  ::flock(fd, LOCK_UN);
  ::close(fd);
  if (!ok) {
    ADD_FAILURE() << dir.string() << ": making the shared " << key << " failed (see above)";
    return {};
  }
  return dir.string();
}

std::string scratchDir(const std::string& tag) {
  const fs::path root = testRoot();
  std::string name = "test";
  if (const auto* info = ::testing::UnitTest::GetInstance()->current_test_info())
    name = std::string(info->test_suite_name()) + "." + info->name();
  for (char& c : name)
    if (c == '/') c = '_';
  if (!tag.empty()) name += "." + tag;
  fs::path dir = root / name;
  // Emptied the first time a test asks for it in this process; later calls return the same folder.
  static std::set<std::string> cleared;
  std::error_code ec;
  if (cleared.insert(dir.string()).second) fs::remove_all(dir, ec);
  fs::create_directories(dir);
  return dir.string();
}

RunResult run(const std::vector<std::string>& argv, double timeoutS) {
  RunResult result;
  int outPipe[2], errPipe[2];
  if (pipe(outPipe) != 0 || pipe(errPipe) != 0) return result;
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, outPipe[1], 1);
  posix_spawn_file_actions_adddup2(&actions, errPipe[1], 2);
  posix_spawn_file_actions_addclose(&actions, outPipe[0]);
  posix_spawn_file_actions_addclose(&actions, errPipe[0]);
  posix_spawn_file_actions_addopen(&actions, 0, "/dev/null", O_RDONLY, 0);
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  int rc = posix_spawnp(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  close(outPipe[1]);
  close(errPipe[1]);
  if (rc != 0) {
    close(outPipe[0]);
    close(errPipe[0]);
    result.err = "cannot start " + argv[0];
    return result;
  }
  auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutS);
  pollfd fds[2] = {{outPipe[0], POLLIN, 0}, {errPipe[0], POLLIN, 0}};
  int open = 2;
  char buf[65536];
  bool killed = false;
  while (open > 0) {
    int left = static_cast<int>(
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - std::chrono::steady_clock::now()).count());
    if (left <= 0 && !killed) {
      kill(pid, SIGKILL);
      killed = true;
    }
    if (poll(fds, 2, left > 0 ? left : 100) < 0) break;
    for (int i = 0; i < 2; ++i) {
      if (fds[i].fd < 0 || !(fds[i].revents & (POLLIN | POLLHUP | POLLERR))) continue;
      ssize_t n = read(fds[i].fd, buf, sizeof buf);
      if (n <= 0) {
        close(fds[i].fd);
        fds[i].fd = -1;
        --open;
      } else {
        (i == 0 ? result.out : result.err).append(buf, static_cast<size_t>(n));
      }
    }
  }
  int status = 0;
  waitpid(pid, &status, 0);
  result.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return result;
}

RunResult runFlamectl(const std::vector<std::string>& args, double timeoutS) {
  std::vector<std::string> argv{flamectl()};
  argv.insert(argv.end(), args.begin(), args.end());
  return run(argv, timeoutS);
}

std::string readFile(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

void writeFile(const std::string& path, const std::string& content) {
  std::ofstream out(path, std::ios::binary);
  out << content;
}

bool underFileSizeLimit(unsigned long bytes, const std::function<bool()>& body) {
  const pid_t pid = fork();
  if (pid < 0) return false;
  if (pid == 0) {
    std::signal(SIGXFSZ, SIG_IGN);
    rlimit lim{bytes, bytes};
    setrlimit(RLIMIT_FSIZE, &lim);
    _exit(body() ? 0 : 1);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

bool haveProgram(const std::string& program) {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && access((fs::path(dir) / program).c_str(), X_OK) == 0) return true;
  return false;
}

bool waitUntil(const std::function<bool()>& condition, double timeoutS, double pollS) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::duration<double>(timeoutS);
  while (true) {
    if (condition()) return true;
    if (std::chrono::steady_clock::now() >= deadline) return false;
    std::this_thread::sleep_for(std::chrono::duration<double>(pollS));
  }
}

}  // namespace flame::test
