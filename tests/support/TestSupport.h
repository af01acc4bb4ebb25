// Shared test helpers: scratch folders, running flamectl and other programs, reading outputs.
#pragma once

#include <functional>
#include <string>
#include <vector>

namespace flame::test {

/// A fresh, empty folder for one test, under $FLAME_TEST_TMP (or the system temp dir), named after
/// the running test (and tag). Emptied at its first call in a run; kept afterwards for inspection.
std::string scratchDir(const std::string& tag = "");

/// A folder made once for all the test processes of a run: the first process that asks for `key`
/// calls `make(dir)` under an exclusive lock (flock on KEY.lock) while the others wait, then reuse
/// it. The folder is under $FLAME_TEST_TMP/shared (or the system temp dir) and is made again when
/// flamectl or the test program changed since (their sizes and mtimes are stamped) or a previous
/// `make` failed.
/// Read-only by convention: a test that changes it copies it first. Returns "" and adds a test
/// failure when `make` fails.
std::string sharedOnce(const std::string& key, const std::function<bool(const std::string& dir)>& make);

/// The repository root and the build folder.
std::string sourceDir();
std::string binaryDir();
/// Path of the built flamectl.
std::string flamectl();

struct RunResult {
  int exitCode = -1;  ///< the program's exit code, or 128 + signal
  std::string out;
  std::string err;
};
/// Runs argv[0] with arguments (no shell), capturing stdout and stderr; `timeoutS` kills it.
RunResult run(const std::vector<std::string>& argv, double timeoutS = 300.0);
/// Runs flamectl with the given arguments.
RunResult runFlamectl(const std::vector<std::string>& args, double timeoutS = 300.0);

/// Whole file as a string ("" when unreadable); writes a string to a file.
std::string readFile(const std::string& path);
void writeFile(const std::string& path, const std::string& content);

/// Runs `body` in a forked child whose file-size limit (RLIMIT_FSIZE) is `bytes`, with SIGXFSZ
/// ignored, so that a write past it fails with EFBIG, as on a full disk, while the test process
/// keeps its own limit. True when `body` returned true there.
bool underFileSizeLimit(unsigned long bytes, const std::function<bool()>& body);

/// True when `program` is found on PATH.
bool haveProgram(const std::string& program);

/// Checks `condition` every `pollS` seconds until it holds (true) or `timeoutS` have passed (false):
/// for conditions outside this process (another program starting up), never a fixed wait.
bool waitUntil(const std::function<bool()>& condition, double timeoutS, double pollS = 0.05);

}  // namespace flame::test
