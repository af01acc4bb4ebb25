// runProcess: runs a program as a user would (posix_spawn, output to a file), for the benches that time whole commands.
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/resource.h>
#include <sys/wait.h>

#include <chrono>
#include <string>
#include <vector>

extern char** environ;

namespace flame::bench {

struct ProcessRun {
  int exitCode = 127;  ///< the program's exit code, 128 + signal, or 127 when it did not start
  double wallS = 0;    ///< process start to exit
  double cpuMs = 0;    ///< user + system time of the process (wait4)
};

/// Runs argv[0] (a path) with its arguments; stdout and stderr go to `outPath`.
inline ProcessRun runProcess(const std::vector<std::string>& args, const std::string& outPath = "/dev/null") {
  std::vector<std::string> all = args;
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, outPath.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  ProcessRun r;
  const auto t0 = std::chrono::steady_clock::now();
  pid_t pid = 0;
  const bool started = posix_spawn(&pid, argv[0], &actions, nullptr, argv.data(), environ) == 0;
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  rusage usage{};
  if (!started || wait4(pid, &status, 0, &usage) < 0) return r;
  r.wallS = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  r.cpuMs =
      (usage.ru_utime.tv_sec + usage.ru_stime.tv_sec) * 1e3 + (usage.ru_utime.tv_usec + usage.ru_stime.tv_usec) / 1e3;
  r.exitCode = WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  return r;
}

}  // namespace flame::bench
