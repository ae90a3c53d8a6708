#include "fslam/train/worker_launcher.h"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fstream>
#include <iterator>
#include <thread>

#include "fslam/util/check.h"

extern char** environ;

namespace fslam::train {
namespace {

std::atomic<int> g_forward_signal{0};
extern "C" void remember_signal(int signal) {
  g_forward_signal = signal;
}

int64_t free_local_port(const std::string& address) {
  const int fd = ::socket(AF_INET, SOCK_STREAM, 0);
  FSLAM_CHECK(fd >= 0, "launcher: cannot open a socket: ", std::strerror(errno));
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = 0;
  FSLAM_CHECK(::inet_pton(AF_INET, address.c_str(), &addr.sin_addr) == 1, "launcher: MASTER_ADDR '", address,
              "' is not an IPv4 address (set MASTER_PORT to skip the free-port search)");
  socklen_t length = sizeof(addr);
  const bool ok = ::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0 &&
                  ::getsockname(fd, reinterpret_cast<sockaddr*>(&addr), &length) == 0;
  ::close(fd);
  FSLAM_CHECK(ok, "launcher: cannot find a free port on ", address, ": ", std::strerror(errno));
  return ntohs(addr.sin_port);
}

std::string describe(int status) {
  if (WIFEXITED(status)) return "exited with status " + std::to_string(WEXITSTATUS(status));
  if (WIFSIGNALED(status)) return std::string("was killed by signal ") + strsignal(WTERMSIG(status));
  return "stopped";
}

}  // namespace

std::vector<std::string> own_command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  FSLAM_CHECK(in.good(), "launcher: cannot read /proc/self/cmdline");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  std::vector<std::string> argv;
  for (size_t begin = 0; begin < text.size();) {
    const size_t end = text.find('\0', begin);
    argv.push_back(text.substr(begin, end == std::string::npos ? std::string::npos : end - begin));
    if (end == std::string::npos) break;
    begin = end + 1;
  }
  return argv;
}

void run_local_workers(const std::vector<std::string>& command, const WorkerLaunchOptions& options) {
  FSLAM_CHECK(!command.empty(), "launcher: empty worker command");
  FSLAM_CHECK(options.workers >= 1, "train --nproc must be >= 1, got ", options.workers);
  const int64_t port = options.master_port > 0 ? options.master_port : free_local_port(options.master_addr);

  // Everything the children need is prepared before fork (no allocation between fork and exec).
  std::vector<std::string> base_env;
  for (char** e = environ; *e != nullptr; ++e) {
    const std::string entry(*e);
    bool ours = false;
    for (const char* name : {"RANK=", "WORLD_SIZE=", "LOCAL_RANK=", "MASTER_ADDR=", "MASTER_PORT="})
      ours = ours || entry.rfind(name, 0) == 0;
    if (!ours) base_env.push_back(entry);
  }
  std::vector<char*> argv;
  for (const std::string& a : command) argv.push_back(const_cast<char*>(a.c_str()));
  argv.push_back(nullptr);
  std::vector<std::vector<std::string>> envs(options.workers, base_env);
  std::vector<std::vector<char*>> envps(options.workers);
  for (int64_t r = 0; r < options.workers; ++r) {
    envs[r].push_back("RANK=" + std::to_string(r));
    envs[r].push_back("LOCAL_RANK=" + std::to_string(r));
    envs[r].push_back("WORLD_SIZE=" + std::to_string(options.workers));
    envs[r].push_back("MASTER_ADDR=" + options.master_addr);
    envs[r].push_back("MASTER_PORT=" + std::to_string(port));
    for (std::string& e : envs[r]) envps[r].push_back(e.data());
    envps[r].push_back(nullptr);
  }

  g_forward_signal = 0;
  auto previous_int = std::signal(SIGINT, remember_signal);
  auto previous_term = std::signal(SIGTERM, remember_signal);
  std::vector<pid_t> pids(options.workers, -1);
  for (int64_t r = 0; r < options.workers; ++r) {
    const pid_t pid = ::fork();
    if (pid == 0) {
      std::signal(SIGINT, SIG_DFL);
      std::signal(SIGTERM, SIG_DFL);
      ::execve(options.executable.c_str(), argv.data(), envps[r].data());
      ::_exit(127);
    }
    if (pid < 0) {
      for (int64_t k = 0; k < r; ++k) ::kill(pids[k], SIGKILL);
      std::signal(SIGINT, previous_int);
      std::signal(SIGTERM, previous_term);
      throw Error(std::string("launcher: fork failed: ") + std::strerror(errno));
    }
    pids[r] = pid;
  }

  std::string failure;
  bool interrupted = false;
  int64_t running = options.workers;
  auto stop_deadline = std::chrono::steady_clock::time_point::max();
  auto signal_survivors = [&](int signal) {
    for (const pid_t pid : pids) {
      if (pid > 0) ::kill(pid, signal);
    }
  };
  while (running > 0) {
    if (const int signal = g_forward_signal.exchange(0); signal != 0) {
      // A terminal's Ctrl-C reaches the workers itself (same process group); a kill of the launcher does not.
      interrupted = true;
      signal_survivors(signal);
    }
    int status = 0;
    const pid_t done = ::waitpid(-1, &status, WNOHANG);
    if (done > 0) {
      for (int64_t r = 0; r < options.workers; ++r) {
        if (pids[r] != done) continue;
        pids[r] = -1;
        --running;
        const bool ok = WIFEXITED(status) && WEXITSTATUS(status) == 0;
        if (!ok && failure.empty() && !interrupted) {
          failure =
              "worker rank " + std::to_string(r) + " of " + std::to_string(options.workers) + " " + describe(status);
          signal_survivors(SIGTERM);
          stop_deadline = std::chrono::steady_clock::now() + options.grace;
        }
      }
      continue;
    }
    if (std::chrono::steady_clock::now() > stop_deadline) {
      signal_survivors(SIGKILL);
      stop_deadline = std::chrono::steady_clock::time_point::max();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::signal(SIGINT, previous_int);
  std::signal(SIGTERM, previous_term);
  FSLAM_CHECK(failure.empty(), "train --nproc: ", failure, "; the other workers were stopped");
  FSLAM_CHECK(!interrupted, "training interrupted by a signal; resume with --resume");
}

}  // namespace fslam::train
