// The slurm backend of `proprio sweep` against a real single-node Slurm that the test starts in a
// temporary folder: munged (its own key, socket, pid and log files), slurmctld and slurmd in the
// foreground (-D) with a generated slurm.conf (this host as the one node, proctrack/linuxproc,
// task/none, free ports, state and spool folders in the temp folder, SlurmUser=root). The study
// (2 simulated logs x 2 thresholds, plus a broken log) runs as a job array; its table must equal
// the local backend's, the broken log's task must be listed as failed, and a second sweep must
// resubmit only that task. Every daemon started is stopped by its pid, also when a check fails
// (RAII). Skipped where the Slurm or MUNGE packages are absent, or when not root.
#include <gtest/gtest.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <signal.h>
#include <spawn.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "run_command.hpp"
#include "temp_dir.hpp"

extern char** environ;

namespace fs = std::filesystem;

namespace {

std::string slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

/// A daemon started in the foreground, stopped by its pid (SIGTERM, then SIGKILL) on destruction.
class Daemon {
 public:
  Daemon(const std::vector<std::string>& argv, const fs::path& log) {
    posix_spawn_file_actions_t fa;
    posix_spawn_file_actions_init(&fa);
    posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
    posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    if (::posix_spawn(&pid_, args[0], &fa, nullptr, args.data(), environ) != 0) pid_ = -1;
    posix_spawn_file_actions_destroy(&fa);
  }
  ~Daemon() { stop(); }
  Daemon(const Daemon&) = delete;
  Daemon& operator=(const Daemon&) = delete;
  bool running() {
    if (pid_ <= 0) return false;
    int status = 0;
    return ::waitpid(pid_, &status, WNOHANG) == 0;
  }
  void stop() {
    if (pid_ <= 0) return;
    ::kill(pid_, SIGTERM);
    int status = 0;
    for (int i = 0; i < 100; ++i) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        pid_ = -1;
        return;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    ::kill(pid_, SIGKILL);
    ::waitpid(pid_, &status, 0);
    pid_ = -1;
  }

 private:
  pid_t pid_ = -1;
};

int freePort() {
  const int s = ::socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  a.sin_port = 0;
  socklen_t len = sizeof a;
  int port = 0;
  if (::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0 && ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len) == 0)
    port = ntohs(a.sin_port);
  ::close(s);
  return port;
}

/// munged + slurmctld + slurmd in `dir`, SLURM_CONF set for the clients (and the sweep).
class SlurmCluster {
 public:
  explicit SlurmCluster(const fs::path& dir) : dir_(dir) {
    for (const char* d : {"munge", "run", "state", "spool", "log"}) fs::create_directories(dir_ / d);
    fs::permissions(dir_ / "munge", fs::perms::owner_all, fs::perm_options::replace);
    fs::permissions(dir_, fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                              fs::perms::others_exec, fs::perm_options::replace);
    fs::permissions(dir_ / "run", fs::perms::owner_all | fs::perms::group_read | fs::perms::group_exec | fs::perms::others_read |
                                      fs::perms::others_exec, fs::perm_options::replace);
    {  // a fresh 1 KiB key, readable by the owner only
      std::random_device rd;
      std::ofstream key(dir_ / "munge" / "munge.key", std::ios::binary);
      for (int i = 0; i < 1024; ++i) key.put(static_cast<char>(rd() & 0xff));
    }
    fs::permissions(dir_ / "munge" / "munge.key", fs::perms::owner_read, fs::perm_options::replace);
    const std::string sock = (dir_ / "run" / "munge.sock").string();
    munged_ = std::make_unique<Daemon>(
        std::vector<std::string>{"/usr/sbin/munged", "-F", "--key-file=" + (dir_ / "munge" / "munge.key").string(), "--socket=" + sock,
                                 "--pid-file=" + (dir_ / "run" / "munged.pid").string(),
                                 "--log-file=" + (dir_ / "log" / "munged.log").string(),
                                 "--seed-file=" + (dir_ / "munge" / "munged.seed").string()},
        dir_ / "log" / "munged.out");
    if (!waitFor([&] { return fs::exists(sock); }, 10.0)) {
      error_ = "munged did not start: " + slurp(dir_ / "log" / "munged.out");
      return;
    }
    char host[256] = {};
    ::gethostname(host, sizeof host - 1);
    const std::string h = host;
    const unsigned cpus = std::max(1u, std::thread::hardware_concurrency());
    const int ctld_port = freePort();
    int d_port = freePort();
    while (d_port == ctld_port) d_port = freePort();
    std::ofstream conf(dir_ / "slurm.conf");
    conf << "ClusterName=proprio-test\n"
         << "SlurmctldHost=" << h << "(127.0.0.1)\n"
         << "SlurmUser=root\nSlurmdUser=root\n"
         << "SlurmctldPort=" << ctld_port << "\nSlurmdPort=" << d_port << "\n"
         << "AuthType=auth/munge\nCredType=cred/munge\nAuthInfo=socket=" << sock << "\n"
         << "StateSaveLocation=" << (dir_ / "state").string() << "\nSlurmdSpoolDir=" << (dir_ / "spool").string() << "\n"
         << "SlurmctldPidFile=" << (dir_ / "run" / "slurmctld.pid").string() << "\n"
         << "SlurmdPidFile=" << (dir_ / "run" / "slurmd.pid").string() << "\n"
         << "SlurmctldLogFile=" << (dir_ / "log" / "slurmctld.log").string() << "\n"
         << "SlurmdLogFile=" << (dir_ / "log" / "slurmd.log").string() << "\n"
         << "ProctrackType=proctrack/linuxproc\nTaskPlugin=task/none\nJobAcctGatherType=jobacct_gather/none\n"
         << "AccountingStorageType=accounting_storage/none\nJobCompType=jobcomp/none\nMpiDefault=none\n"
         << "SchedulerType=sched/backfill\nSelectType=select/cons_tres\nSelectTypeParameters=CR_CPU\n"
         << "ReturnToService=2\nMinJobAge=60\n"
         << "NodeName=" << h << " NodeAddr=127.0.0.1 CPUs=" << cpus << " State=UNKNOWN\n"
         << "PartitionName=test Nodes=" << h << " Default=YES MaxTime=INFINITE State=UP\n";
    conf.close();
    const std::string conf_path = (dir_ / "slurm.conf").string();
    ::setenv("SLURM_CONF", conf_path.c_str(), 1);
    ctld_ = std::make_unique<Daemon>(std::vector<std::string>{"/usr/sbin/slurmctld", "-D", "-i", "-f", conf_path},
                                     dir_ / "log" / "slurmctld.out");
    d_ = std::make_unique<Daemon>(std::vector<std::string>{"/usr/sbin/slurmd", "-D", "-f", conf_path}, dir_ / "log" / "slurmd.out");
    const bool idle = waitFor(
        [&] {
          int code = 0;
          const std::string o = proprio::test::runCommand("sinfo -h -o %T", code);
          return code == 0 && o.find("idle") != std::string::npos;
        },
        30.0);
    if (!idle)
      error_ = "the node did not become idle: " + slurp(dir_ / "log" / "slurmctld.log") + slurp(dir_ / "log" / "slurmd.log") +
               slurp(dir_ / "log" / "slurmctld.out") + slurp(dir_ / "log" / "slurmd.out");
  }
  ~SlurmCluster() {
    d_.reset();  // slurmd first, then the controller, then munged: each by its pid
    ctld_.reset();
    munged_.reset();
    ::unsetenv("SLURM_CONF");
  }
  const std::string& error() const { return error_; }

 private:
  template <typename F>
  static bool waitFor(F ready, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
      if (ready()) return true;
      std::this_thread::sleep_for(std::chrono::milliseconds(200));
    }
    return ready();
  }
  fs::path dir_;
  std::unique_ptr<Daemon> munged_, ctld_, d_;
  std::string error_;
};

std::string cli(const std::string& args, int& code) { return proprio::test::runCommand(std::string(PROPRIO_CLI) + " " + args, code); }

/// table.csv: the whole file (it names no paths, only dataset names and hashes).
std::string table(const fs::path& study) { return slurp(study / "table.csv"); }

TEST(SweepSlurm, AJobArrayGivesTheLocalTableListsFailedTasksAndResubmitsOnlyThem) {
  // Under CI (CI=true, where ./proprio.sh installs the packages and runs as root) a missing
  // package or user is a failure, not a skip: the Slurm backend is always tested there.
  const char* ci = std::getenv("CI");
  const bool must_run = ci != nullptr && std::string(ci) == "true";
  for (const char* p : {"/usr/sbin/munged", "/usr/sbin/slurmctld", "/usr/sbin/slurmd", "/usr/bin/sbatch", "/usr/bin/squeue"})
    if (!fs::exists(p)) {
      ASSERT_FALSE(must_run) << p << " is absent under CI: ./proprio.sh installs slurm-wlm and munge (PACKAGES)";
      GTEST_SKIP() << p << " is absent: install the Debian packages slurm-wlm and munge (proprio.sh PACKAGES)";
    }
  if (::geteuid() != 0) {
    ASSERT_FALSE(must_run) << "CI runs as root, this test needs it (SlurmUser=root)";
    GTEST_SKIP() << "the single-node Slurm of this test runs its daemons as root (SlurmUser=root)";
  }

  proprio::test::TempDir tmp;
  // The logs first (before the daemons take the cores): one good log, one with a broken imu.csv.
  int code = -1;
  const fs::path bad = tmp.path() / "bad";
  std::string o = cli("simulate --scenario rigid --duration 3 --seed 5 --out " + bad.string(), code);
  ASSERT_EQ(code, 0) << o;
  {
    std::string t = slurp(bad / "imu.csv");
    const std::size_t pos = t.find('\n', t.find('\n') + 1) + 1;  // line 3
    t.replace(pos, t.find(',', pos) - pos, "x");
    std::ofstream(bad / "imu.csv", std::ios::binary) << t;
  }
  const std::string spec_text = "name: slurm\n"
                                "datasets:\n"
                                "  - {name: rigid, simulate: {scenario: rigid, duration_s: 3, seed: 1}}\n"
                                "  - {name: foam, simulate: {scenario: foam, duration_s: 3, seed: 2}}\n"
                                "  - {name: bad, path: " + bad.string() + "}\n"
                                "estimators: [filter]\n"
                                "grid: {filter.contact.epsilon_fraction: [0.25, 0.5]}\n"
                                "metrics: {z: \"overall.final_drift_m[2]\", xy: overall.xy_drift_m}\n";
  const fs::path spec = tmp.write("study.yaml", spec_text);
  const fs::path local = tmp.path() / "local";
  o = cli("sweep --spec " + spec.string() + " --out " + local.string() + " --jobs 2 --no-figures", code);
  ASSERT_EQ(code, 1) << o;  // the broken log's two runs fail
  ASSERT_NE(o.find("executed 6 (4 ok, 2 failed)"), std::string::npos) << o;

  SlurmCluster cluster(tmp.path() / "slurm");
  ASSERT_TRUE(cluster.error().empty()) << cluster.error();
  const fs::path remote = tmp.path() / "remote";
  const auto t0 = std::chrono::steady_clock::now();
  o = cli("sweep --backend slurm --spec " + spec.string() + " --out " + remote.string() + " --no-figures", code);
  const double secs = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_EQ(code, 1) << o;
  EXPECT_NE(o.find("(6 array tasks)"), std::string::npos) << o;
  EXPECT_NE(o.find("executed 6 (4 ok, 2 failed)"), std::string::npos) << o;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(o, m, std::regex("failed array tasks of job ([0-9]+): ([0-9_ ]+)"))) << o;
  const std::string failed_tasks = m[2].str();
  EXPECT_EQ(std::count(failed_tasks.begin(), failed_tasks.end(), '_'), 2) << o;  // the two runs of the broken log
  EXPECT_EQ(table(remote), table(local));
  std::printf("slurm study of 6 runs (4 ok): %.1f s\n", secs);

  // A second sweep resubmits only the failed runs.
  o = cli("sweep --backend slurm --spec " + spec.string() + " --out " + remote.string() + " --no-figures", code);
  EXPECT_EQ(code, 1) << o;
  EXPECT_NE(o.find("(2 array tasks)"), std::string::npos) << o;
  EXPECT_NE(o.find("4 complete before, executed 2 (0 ok, 2 failed)"), std::string::npos) << o;
  EXPECT_EQ(table(remote), table(local));
}

}  // namespace
