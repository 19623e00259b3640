// Child processes for the tests that run the real programs (build/closeup,
// Xvfb): posix_spawnp without a shell, stdin from /dev/null, stdout and
// stderr to files, the environment with "NAME=value" entries added or
// replacing.
#pragma once

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

extern char** environ;

namespace closeup {

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(f), {});
}

// Starts `args` (args[0] looked up on PATH when it has no slash). Returns
// the pid, 0 (with a test failure) when it cannot start.
inline pid_t spawn_child(const std::vector<std::string>& args, const std::vector<std::string>& env,
                         const std::filesystem::path& out, const std::filesystem::path& err) {
  std::vector<std::string> argv_s = args;
  std::vector<char*> argv;
  for (auto& s : argv_s) argv.push_back(s.data());
  argv.push_back(nullptr);
  std::vector<std::string> env_s;
  for (char** e = environ; *e; ++e) {
    const std::string entry = *e;
    bool replaced = false;
    for (const std::string& n : env) replaced = replaced || entry.rfind(n.substr(0, n.find('=') + 1), 0) == 0;
    if (!replaced) env_s.push_back(entry);
  }
  env_s.insert(env_s.end(), env.begin(), env.end());
  std::vector<char*> envp;
  for (auto& s : env_s) envp.push_back(s.data());
  envp.push_back(nullptr);

  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  const int rc = posix_spawnp(&pid, argv[0], &fa, nullptr, argv.data(), envp.data());
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    ADD_FAILURE() << "posix_spawn " << argv[0] << ": " << std::strerror(rc);
    return 0;
  }
  return pid;
}

struct ChildResult {
  bool exited = false;  // ended by exit(), not by a signal
  int exit_code = -1;
  int signal = 0;       // the signal that ended it, when !exited
  std::string out, err;
};

// Runs `args` to its end; its stdout and stderr go to `out` and `err` and
// come back in the result.
inline ChildResult run_child(const std::vector<std::string>& args, const std::vector<std::string>& env,
                             const std::filesystem::path& out, const std::filesystem::path& err) {
  ChildResult r;
  const pid_t pid = spawn_child(args, env, out, err);
  if (!pid) return r;
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      ADD_FAILURE() << "waitpid: " << std::strerror(errno);
      return r;
    }
  }
  r.exited = WIFEXITED(status);
  if (r.exited) r.exit_code = WEXITSTATUS(status);
  if (WIFSIGNALED(status)) r.signal = WTERMSIG(status);
  r.out = read_text(out);
  r.err = read_text(err);
  return r;
}

}  // namespace closeup
