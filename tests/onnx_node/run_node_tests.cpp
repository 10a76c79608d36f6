// Runs ONNX's backend node tests through import + runtime and prints a per-op
// report. Each test runs in a forked child with a time limit, so a crash or a
// hang is reported as such instead of taking the runner down.
//
//   run_node_tests DATA_DIR [--expected-failures FILE] [--filter SUBSTR]
//                  [--timeout SECONDS] [--jobs N] [--threads N] [--verbose]
//
// DATA_DIR is what scripts/gen_onnx_node_tests.py writes (DATA_DIR/node/test_*).
// Exit status 1 if any test of an op we claim (every OpType in graph.h) fails,
// crashes or times out and is not listed in the expected-failures file.
#include <poll.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

#include "graph.h"
#include "node_case.h"

namespace synet {
namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;

struct Args {
  std::string data_dir;
  std::string expected_failures;
  std::string filter;
  double timeout_s = 30;
  int jobs = 2;
  int threads = 2;
  bool verbose = false;
};

struct TestCase {
  std::string name;  // test_conv_with_strides_padding
  std::string dir;
  std::string op;    // ONNX op type the report groups it under
  CaseOutcome outcome;
  double seconds = 0;
};

void usage() {
  std::fprintf(stderr,
               "usage: run_node_tests DATA_DIR [--expected-failures FILE] [--filter SUBSTR]\n"
               "                      [--timeout SECONDS] [--jobs N] [--threads N] [--verbose]\n"
               "DATA_DIR comes from: /usr/bin/python3 scripts/gen_onnx_node_tests.py -o DATA_DIR\n");
}

bool parse_args(int argc, char** argv, Args* a) {
  for (int i = 1; i < argc; ++i) {
    const std::string s = argv[i];
    auto value = [&](const char* flag) -> const char* {
      if (i + 1 >= argc) {
        std::fprintf(stderr, "%s needs a value\n", flag);
        return nullptr;
      }
      return argv[++i];
    };
    const char* v = nullptr;
    if (s == "--expected-failures") {
      if (!(v = value("--expected-failures"))) return false;
      a->expected_failures = v;
    } else if (s == "--filter") {
      if (!(v = value("--filter"))) return false;
      a->filter = v;
    } else if (s == "--timeout") {
      if (!(v = value("--timeout"))) return false;
      a->timeout_s = std::atof(v);
    } else if (s == "--jobs") {
      if (!(v = value("--jobs"))) return false;
      a->jobs = std::max(1, std::atoi(v));
    } else if (s == "--threads") {
      if (!(v = value("--threads"))) return false;
      a->threads = std::max(1, std::atoi(v));
    } else if (s == "--verbose" || s == "-v") {
      a->verbose = true;
    } else if (!s.empty() && s[0] == '-') {
      std::fprintf(stderr, "unknown flag %s\n", s.c_str());
      return false;
    } else if (a->data_dir.empty()) {
      a->data_dir = s;
    } else {
      return false;
    }
  }
  return !a->data_dir.empty() && a->timeout_s > 0;
}

// "test_name  reason..." per line; '#' starts a comment line. A reason is required
// so that every entry says why it is acceptable.
bool load_expected_failures(const std::string& path, std::map<std::string, std::string>* out) {
  if (path.empty()) return true;
  std::ifstream f(path);
  if (!f) {
    std::fprintf(stderr, "cannot open expected-failures file %s\n", path.c_str());
    return false;
  }
  std::string line;
  for (int lineno = 1; std::getline(f, line); ++lineno) {
    const size_t b = line.find_first_not_of(" \t");
    if (b == std::string::npos || line[b] == '#') continue;
    std::istringstream ls(line.substr(b));
    std::string name, reason;
    ls >> name;
    std::getline(ls >> std::ws, reason);
    if (reason.empty()) {
      std::fprintf(stderr, "%s:%d: '%s' has no reason; write 'test_name  why it fails'\n", path.c_str(), lineno,
                   name.c_str());
      return false;
    }
    (*out)[name] = reason;
  }
  return true;
}

std::vector<TestCase> discover(const Args& a) {
  std::vector<TestCase> cases;
  const fs::path node = fs::path(a.data_dir) / "node";
  for (const auto& e : fs::directory_iterator(node)) {
    const std::string name = e.path().filename().string();
    if (!e.is_directory() || name.rfind("test_", 0) != 0) continue;
    if (!a.filter.empty() && name.find(a.filter) == std::string::npos) continue;
    cases.push_back({name, e.path().string(), "", {}, 0});
  }
  std::sort(cases.begin(), cases.end(), [](const TestCase& x, const TestCase& y) { return x.name < y.name; });
  std::map<std::string, std::string> single_op;  // test name -> op, for one-node tests
  std::vector<int> counts(cases.size());
  for (size_t i = 0; i < cases.size(); ++i) {
    cases[i].op = node_case_op_type(cases[i].dir, &counts[i]);
    if (counts[i] == 1) single_op[cases[i].name] = cases[i].op;
  }
  // An expanded test is the op's function body; report it under the op itself.
  const std::string kExpanded = "_expanded";
  for (size_t i = 0; i < cases.size(); ++i) {
    const std::string& n = cases[i].name;
    if (counts[i] > 1 && n.size() > kExpanded.size() && n.ends_with(kExpanded)) {
      auto it = single_op.find(n.substr(0, n.size() - kExpanded.size()));
      if (it != single_op.end()) cases[i].op = it->second;
    }
    if (cases[i].op.empty()) cases[i].op = "(unreadable)";
  }
  return cases;
}

std::set<std::string> claimed_ops() {
  std::set<std::string> ops;
  for (uint16_t i = 1; i < static_cast<uint16_t>(OpType::kCount); ++i) ops.insert(op_type_name(static_cast<OpType>(i)));
  return ops;
}

// ---- child processes ----

struct Running {
  pid_t pid = -1;
  int fd = -1;
  size_t index = 0;
  Clock::time_point start;
  std::string payload;
};

[[noreturn]] void child_main(int fd, const TestCase& tc, const Args& a) {
  // A runaway allocation in a broken kernel should fail this test, not the machine.
  rlimit lim{rlim_t{8} << 30, rlim_t{8} << 30};
  setrlimit(RLIMIT_AS, &lim);
  CaseOptions opt;
  opt.num_threads = a.threads;
  const CaseOutcome o = run_node_case(tc.dir, opt);
  const std::string msg = std::to_string(static_cast<int>(o.result)) + "\n" + o.message;
  for (size_t off = 0; off < msg.size();) {
    const ssize_t w = write(fd, msg.data() + off, msg.size() - off);
    if (w <= 0) break;
    off += static_cast<size_t>(w);
  }
  close(fd);
  _exit(0);
}

bool launch(size_t index, const TestCase& tc, const Args& a, Running* r) {
  int fds[2];
  if (pipe(fds) != 0) return false;
  std::fflush(stdout);
  std::fflush(stderr);
  const pid_t pid = fork();
  if (pid < 0) {
    close(fds[0]);
    close(fds[1]);
    return false;
  }
  if (pid == 0) {
    close(fds[0]);
    child_main(fds[1], tc, a);
  }
  close(fds[1]);
  *r = Running{pid, fds[0], index, Clock::now(), {}};
  return true;
}

CaseOutcome finish(Running& r, bool timed_out, double timeout_s) {
  if (timed_out) kill(r.pid, SIGKILL);
  int status = 0;
  while (waitpid(r.pid, &status, 0) < 0 && errno == EINTR) {
  }
  close(r.fd);
  if (timed_out) return {CaseResult::kTimeout, "no result after " + std::to_string(int(timeout_s)) + " s"};
  const size_t nl = r.payload.find('\n');
  if (nl != std::string::npos && WIFEXITED(status) && WEXITSTATUS(status) == 0) {
    const int code = std::atoi(r.payload.substr(0, nl).c_str());
    if (code >= 0 && code <= static_cast<int>(CaseResult::kTimeout))
      return {static_cast<CaseResult>(code), r.payload.substr(nl + 1)};
  }
  if (WIFSIGNALED(status)) {
    const int sig = WTERMSIG(status);
    return {CaseResult::kCrash, std::string("killed by signal ") + std::to_string(sig) + " (" + strsignal(sig) + ")"};
  }
  return {CaseResult::kCrash, "exited with status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) +
                                  " without a result"};
}

void run_all(std::vector<TestCase>& cases, const Args& a) {
  std::vector<Running> running;
  size_t next = 0, done = 0;
  while (done < cases.size()) {
    while (next < cases.size() && running.size() < static_cast<size_t>(a.jobs)) {
      Running r;
      if (!launch(next, cases[next], a, &r)) {
        cases[next].outcome = {CaseResult::kCrash, std::string("fork failed: ") + std::strerror(errno)};
        ++done;
      } else {
        running.push_back(r);
      }
      ++next;
    }
    if (running.empty()) continue;
    std::vector<pollfd> pfds;
    int wait_ms = 1000;
    const auto now = Clock::now();
    for (const Running& r : running) {
      pfds.push_back({r.fd, POLLIN, 0});
      const double left = a.timeout_s - std::chrono::duration<double>(now - r.start).count();
      wait_ms = std::min(wait_ms, std::max(0, static_cast<int>(left * 1000) + 1));
    }
    poll(pfds.data(), pfds.size(), wait_ms);
    for (size_t k = running.size(); k-- > 0;) {
      Running& r = running[k];
      bool eof = false;
      if (pfds[k].revents & (POLLIN | POLLHUP | POLLERR)) {
        char buf[4096];
        const ssize_t n = read(r.fd, buf, sizeof buf);
        if (n > 0)
          r.payload.append(buf, static_cast<size_t>(n));
        else if (n == 0 || errno != EINTR)
          eof = true;
      }
      const double elapsed = std::chrono::duration<double>(Clock::now() - r.start).count();
      const bool timed_out = !eof && elapsed > a.timeout_s;
      if (eof || timed_out) {
        TestCase& tc = cases[r.index];
        tc.outcome = finish(r, timed_out, a.timeout_s);
        tc.seconds = elapsed;
        ++done;
        if (a.verbose)
          std::printf("%-12s %6.2fs %s %s\n", case_result_name(tc.outcome.result), tc.seconds, tc.name.c_str(),
                      tc.outcome.message.c_str());
        running.erase(running.begin() + static_cast<std::ptrdiff_t>(k));
      }
    }
  }
}

// ---- report ----

struct Counts {
  int n[5] = {0, 0, 0, 0, 0};
  void add(CaseResult r) { ++n[static_cast<int>(r)]; }
  int total() const { return n[0] + n[1] + n[2] + n[3] + n[4]; }
};

void print_row(const std::string& op, const char* mark, const Counts& c) {
  std::printf("%-28s %1s %6d %6d %6d %6d %6d\n", op.c_str(), mark, c.n[0], c.n[1], c.n[2], c.n[3], c.n[4]);
}

int report(const std::vector<TestCase>& cases, const std::map<std::string, std::string>& expected, const Args& a) {
  const std::set<std::string> claimed = claimed_ops();
  std::map<std::string, Counts> per_op;
  Counts total, total_claimed;
  for (const TestCase& tc : cases) {
    per_op[tc.op].add(tc.outcome.result);
    total.add(tc.outcome.result);
    if (claimed.count(tc.op)) total_claimed.add(tc.outcome.result);
  }
  std::printf("\n%-28s %1s %6s %6s %6s %6s %6s\n", "ONNX op", "", "pass", "fail", "unsup", "crash", "tmout");
  for (const auto& [op, c] : per_op) print_row(op, claimed.count(op) ? "*" : "", c);
  std::printf("%s\n", std::string(28 + 3 + 7 * 5, '-').c_str());
  print_row("claimed ops (*)", "", total_claimed);
  print_row("TOTAL", "", total);

  int unexpected = 0;
  std::vector<std::string> stale;
  std::printf("\nProblems in claimed ops:\n");
  for (const TestCase& tc : cases) {
    const CaseResult r = tc.outcome.result;
    const bool bad = r == CaseResult::kFail || r == CaseResult::kCrash || r == CaseResult::kTimeout;
    auto it = expected.find(tc.name);
    if (it != expected.end() && !bad) stale.push_back(tc.name + " (" + case_result_name(r) + ")");
    if (!claimed.count(tc.op)) continue;
    if (bad) {
      const bool known = it != expected.end();
      if (!known) ++unexpected;
      std::printf("  %-7s %-50s %s%s\n", case_result_name(r), tc.name.c_str(),
                  known ? ("[expected: " + it->second + "] ").c_str() : "", tc.outcome.message.c_str());
    } else if (r == CaseResult::kUnsupported && a.verbose) {
      std::printf("  %-7s %-50s %s\n", "unsup", tc.name.c_str(), tc.outcome.message.c_str());
    }
  }
  if (!stale.empty()) {
    std::printf("\nListed in expected failures but did not fail (remove them from the list):\n");
    for (const std::string& s : stale) std::printf("  %s\n", s.c_str());
  }
  std::printf("\n%d unexpected failure(s) in claimed ops\n", unexpected);
  return unexpected ? 1 : 0;
}

int run(int argc, char** argv) {
  Args a;
  if (!parse_args(argc, argv, &a)) {
    usage();
    return 2;
  }
  if (!fs::is_directory(fs::path(a.data_dir) / "node")) {
    std::fprintf(stderr, "%s/node not found; generate the data with:\n  /usr/bin/python3 scripts/gen_onnx_node_tests.py -o %s\n",
                 a.data_dir.c_str(), a.data_dir.c_str());
    return 2;
  }
  std::map<std::string, std::string> expected;
  if (!load_expected_failures(a.expected_failures, &expected)) return 2;
  std::vector<TestCase> cases = discover(a);
  if (cases.empty()) {
    std::fprintf(stderr, "no tests matched\n");
    return 2;
  }
  const auto t0 = Clock::now();
  run_all(cases, a);
  std::printf("%zu node tests in %.1f s (%d jobs)\n", cases.size(),
              std::chrono::duration<double>(Clock::now() - t0).count(), a.jobs);
  return report(cases, expected, a);
}

}  // namespace
}  // namespace synet

int main(int argc, char** argv) { return synet::run(argc, argv); }
