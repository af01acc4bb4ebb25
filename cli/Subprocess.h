// Running flamectl's own subcommands as child processes (the demo), with inherited stdout/stderr.
#pragma once

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <climits>
#include <string>
#include <vector>

extern char** environ;

namespace flame::cli {

/// Path of the running executable.
inline std::string selfPath() {
  char buf[PATH_MAX];
  ssize_t n = readlink("/proc/self/exe", buf, sizeof buf - 1);
  if (n <= 0) return "flamectl";
  buf[n] = '\0';
  return buf;
}

/// Runs argv (no shell), sharing this process's stdout and stderr; returns its exit code, or
/// 128 + signal, or 127 when it cannot start.
inline int runInherited(const std::vector<std::string>& argv) {
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawn(&pid, args[0], nullptr, nullptr, args.data(), environ) != 0) return 127;
  int status = 0;
  if (waitpid(pid, &status, 0) < 0) return 127;
  return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
}

}  // namespace flame::cli
