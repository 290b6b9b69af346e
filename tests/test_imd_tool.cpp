// osao-imd itself, run as a user runs it, against a scripted IMD server: what it leaves behind
// when stopped, what the server sees of it, and the steps and boxes it draws.
#include <fcntl.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cerrno>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "imd_peer.h"
#include "test_util.h"

namespace {

namespace fs = std::filesystem;
using osao::imd::Type;
using namespace osao::imd::test;
using Clock = std::chrono::steady_clock;

double seconds_since(Clock::time_point t0) {
  return std::chrono::duration<double>(Clock::now() - t0).count();
}

// Waits up to `seconds` for `done`.
bool wait_until(const std::function<bool()>& done, double seconds) {
  const auto t0 = Clock::now();
  while (!done()) {
    if (seconds_since(t0) > seconds) return false;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return true;
}

std::string text_of(const fs::path& file) {
  std::ifstream in(file);
  std::stringstream text;
  text << in.rdbuf();
  return text.str();
}

// The steps the manifest lists, in its order.
std::vector<long long> listed_steps(const fs::path& manifest) {
  std::vector<long long> steps;
  std::ifstream in(manifest);
  for (std::string line; std::getline(in, line);)
    if (line.rfind("{\"step\":", 0) == 0) steps.push_back(std::stoll(line.substr(8)));
  return steps;
}

// What a run leaves hidden in its directory: a lock, a temporary movie or frame.
std::vector<std::string> hidden_files(const fs::path& dir) {
  std::vector<std::string> names;
  for (const auto& entry : fs::directory_iterator(dir)) {
    const std::string name = entry.path().filename().string();
    if (name[0] == '.') names.push_back(name);
  }
  return names;
}

// osao-imd started in `dir` with `args`, its standard output and error into dir/imd.log.
class Tool {
 public:
  Tool(const fs::path& dir, std::vector<std::string> args) : log_(dir / "imd.log") {
    args.insert(args.begin(), OSAO_IMD_TOOL);
    std::vector<char*> argv;
    for (std::string& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    const std::string where = dir.string(), log = log_.string();
    pid_ = fork();
    if (pid_ == 0) {  // only what is safe between fork and exec in a process with threads
      const int fd = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0 || dup2(fd, 1) < 0 || dup2(fd, 2) < 0 || chdir(where.c_str()) != 0) _exit(127);
      execv(OSAO_IMD_TOOL, argv.data());
      _exit(127);
    }
  }
  ~Tool() {
    if (pid_ > 0) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
  }
  Tool(const Tool&) = delete;
  Tool& operator=(const Tool&) = delete;

  void signal(int s) const { kill(pid_, s); }
  // The exit status (128 + N when signal N ended it), or -1 when it has not ended within
  // `seconds` (it is killed then).
  int wait(double seconds) {
    int status = 0;
    const bool ended = wait_until([&] { return waitpid(pid_, &status, WNOHANG) == pid_; }, seconds);
    if (!ended) return -1;
    pid_ = -1;
    return WIFEXITED(status) ? WEXITSTATUS(status) : 128 + WTERMSIG(status);
  }
  std::string log() const { return text_of(log_); }

 private:
  pid_t pid_ = -1;
  fs::path log_;
};

// A directory of its own for the test that runs.
fs::path test_dir() {
  return osao::test::fresh_dir(std::string("imd_tool.") +
                               ::testing::UnitTest::GetInstance()->current_test_info()->name());
}

// Eight atoms on the corners of a cube of edge 2 about (0.5, 0.5, 0.5), `shift` along x.
std::vector<float> cube(float shift = 0) {
  std::vector<float> xyz;
  for (int k = 0; k < 8; ++k)
    for (int a = 0; a < 3; ++a) xyz.push_back((k >> a & 1 ? 1.5f : -0.5f) + (a == 0 ? shift : 0));
  return xyz;
}

// A LAMMPS data file of `xyz`'s atoms, all type 1, in a box from -half to half; `padding` lines
// of a section that is not read make it slow to read.
void write_data(const fs::path& file, const std::vector<float>& xyz, double half,
                size_t padding = 0) {
  std::ofstream out(file);
  out << "LAMMPS data file\n\n" << xyz.size() / 3 << " atoms\n1 atom types\n\n";
  for (const char* axis : {"x", "y", "z"})
    out << -half << " " << half << " " << axis << "lo " << axis << "hi\n";
  out << "\nAtoms # atomic\n\n";
  for (size_t i = 0; i < xyz.size() / 3; ++i)
    out << i + 1 << " 1 " << xyz[3 * i] << " " << xyz[3 * i + 1] << " " << xyz[3 * i + 2] << "\n";
  if (padding) out << "\nVelocities\n\n";
  for (size_t i = 0; i < padding; ++i) out << "1 0 0 0\n";
}

void frame(int fd, const std::vector<float>& xyz) {
  header(fd, Type::fcoords, int32_t(xyz.size() / 3));
  floats(fd, xyz);
}

// What the server saw of the client: DISCONNECT, and whether a read or a write met a reset (in
// LAMMPS's unguarded writes, SIGPIPE: the end of the run).
struct Seen {
  std::atomic<bool> disconnect{false}, reset{false};
  std::atomic<bool> release{false};  // the test is done: the server may close
};

bool sent(int fd, const void* data, size_t n, Seen& seen) {
  const char* at = static_cast<const char*>(data);
  while (n) {
    const ssize_t w = send(fd, at, n, MSG_NOSIGNAL);
    if (w <= 0) {
      seen.reset = seen.reset || errno == ECONNRESET || errno == EPIPE;
      return false;
    }
    at += w, n -= size_t(w);
  }
  return true;
}

// The server's side after its frames: the client's DISCONNECT, then the server closes, as
// LAMMPS does at its next step, after `linger` or when the test releases it; a reset meanwhile
// is seen.
void await_leaving(int fd, Seen& seen, std::chrono::milliseconds linger) {
  const int32_t type = received(fd);
  if (type < 0 && errno == ECONNRESET) seen.reset = true;
  seen.disconnect = type == int32_t(Type::disconnect);
  const auto until = Clock::now() + linger;
  while (Clock::now() < until && !seen.release) {
    char byte;
    if (recv(fd, &byte, 1, MSG_DONTWAIT) < 0 && errno == ECONNRESET) {
      seen.reset = true;
      return;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
}

const std::vector<std::string> kPicture = {"output", "f.*.png", "size", "64", "48"};

std::vector<std::string> args_of(int port, std::vector<std::string> more) {
  std::vector<std::string> args = {"127.0.0.1:" + std::to_string(port), "--wait", "10"};
  args.insert(args.end(), more.begin(), more.end());
  args.insert(args.end(), kPicture.begin(), kPicture.end());
  return args;
}

}  // namespace

// A topology that cannot be read ends osao-imd, but not as a reset at the server: the frames
// the simulation sent meanwhile are read, DISCONNECT said, and the stream read to its end.
TEST(ImdTool, ABadTopologyEndsOsaoImdWithoutAResetAtTheServer) {
  const fs::path dir = test_dir();
  std::ofstream(dir / "bad.data") << "LAMMPS data file\n\n2 atoms\n1 atom types\n\n"
                                     "0 1 xlo xhi\n0 1 ylo yhi\n0 1 zlo zhi\n\n"
                                     "Atoms # atomic\n\n1 1 0 0 0\n";  // one atom of two
  Seen seen;
  Peer peer([&](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    // The simulation's frames go on meanwhile: more than the sockets' buffers hold.
    const int32_t atoms = 100000;
    const std::vector<float> xyz(3 * atoms, 1.0f);
    const uint32_t h[2] = {htonl(uint32_t(Type::fcoords)), htonl(uint32_t(atoms))};
    for (int k = 0; k < 20; ++k)
      if (!sent(fd, h, sizeof h, seen) || !sent(fd, xyz.data(), 4 * xyz.size(), seen)) return;
    await_leaving(fd, seen, std::chrono::milliseconds(0));
  });
  Tool tool(dir, args_of(peer.port(), {"--topology", "bad.data"}));
  EXPECT_EQ(tool.wait(60), 1) << tool.log();
  EXPECT_NE(tool.log().find("bad.data"), std::string::npos) << tool.log();
  seen.release = true;
  EXPECT_FALSE(seen.reset) << "the server met a reset";
  EXPECT_TRUE(seen.disconnect);
  EXPECT_EQ(hidden_files(dir), std::vector<std::string>{});
}

// The frames that come while the topology is read (slowly: 2 million lines) are held to its
// atom count too.
TEST(ImdTool, FramesOfAnotherAtomCountThanTheTopologysAreRefused) {
  const fs::path dir = test_dir();
  write_data(dir / "cube.data", cube(), 5, 2000000);
  Seen seen;
  Peer peer([&](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    std::vector<float> nine = cube();
    nine.insert(nine.end(), {0, 0, 0});
    frame(fd, nine);  // at once, while osao-imd reads its topology
    await_leaving(fd, seen, std::chrono::milliseconds(0));
  });
  Tool tool(dir, args_of(peer.port(), {"--topology", "cube.data"}));
  EXPECT_EQ(tool.wait(60), 1) << tool.log();
  EXPECT_NE(tool.log().find("9 atoms, the topology has 8"), std::string::npos) << tool.log();
  EXPECT_FALSE(fs::exists(dir / "f.000000001.png"));
  seen.release = true;
  EXPECT_FALSE(seen.reset);
}

// The server of the stop tests: two frames, then DISCONNECT awaited and the connection held
// for `linger` (a simulation whose next step is that far away).
std::function<void(int)> two_frames_then(Seen& seen, std::chrono::milliseconds linger) {
  return [&seen, linger](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    frame(fd, cube());
    frame(fd, cube(0.5f));
    await_leaving(fd, seen, linger);
  };
}

// What a stopped osao-imd must leave: the movie in place, the frames listed, the closing line,
// and nothing hidden (no lock, no temporary movie or frame).
void expect_finished(const fs::path& dir, const std::string& log) {
  EXPECT_TRUE(fs::exists(dir / "m.mp4")) << log;
  EXPECT_GE(listed_steps(dir / "f.jsonl").size(), 1u) << log;
  EXPECT_NE(log.find(" drawn, "), std::string::npos) << log;
  EXPECT_EQ(hidden_files(dir), std::vector<std::string>{}) << log;
}

const std::vector<std::string> kMovie = {"movie", "m.mp4", "fps", "5"};

// Ctrl-C, and Ctrl-C again a second later while osao-imd waits for a simulation whose next
// step is far away: it stops waiting, and the stream and the movie are finished all the same.
TEST(ImdTool, ASecondInterruptWhileLeavingStillFinishesTheStream) {
  const fs::path dir = test_dir();
  Seen seen;
  Peer peer(two_frames_then(seen, std::chrono::seconds(25)));
  Tool tool(dir, args_of(peer.port(), kMovie));
  ASSERT_TRUE(wait_until([&] { return listed_steps(dir / "f.jsonl").size() >= 1; }, 30))
      << tool.log();
  tool.signal(SIGINT);
  std::this_thread::sleep_for(std::chrono::seconds(1));
  tool.signal(SIGINT);
  const auto t0 = Clock::now();
  EXPECT_EQ(tool.wait(20), 0) << tool.log();
  EXPECT_LT(seconds_since(t0), 10) << "it waited for the simulation's next step";
  const std::string log = tool.log();
  expect_finished(dir, log);
  EXPECT_NE(log.find("waiting for the simulation's next step to leave cleanly (at most 30 s"),
            std::string::npos)
      << log;
  EXPECT_TRUE(seen.disconnect);
  seen.release = true;
  EXPECT_FALSE(seen.reset);
}

// The terminal or the ssh connection gone: SIGHUP is a Ctrl-C.
TEST(ImdTool, AHangupLeavesTheSimulationAndFinishesTheStream) {
  const fs::path dir = test_dir();
  Seen seen;
  Peer peer(two_frames_then(seen, std::chrono::milliseconds(0)));
  Tool tool(dir, args_of(peer.port(), kMovie));
  ASSERT_TRUE(wait_until([&] { return listed_steps(dir / "f.jsonl").size() >= 1; }, 30))
      << tool.log();
  tool.signal(SIGHUP);
  EXPECT_EQ(tool.wait(20), 0) << tool.log();
  expect_finished(dir, tool.log());
  EXPECT_TRUE(seen.disconnect);
  EXPECT_FALSE(seen.reset);
}

// Ctrl-C before the simulation is reached: while it does not listen yet (--wait), and while a
// server that accepted sends no handshake. osao-imd stops at once and takes its files back.
TEST(ImdTool, AnInterruptBeforeTheSimulationIsReachedTakesTheStreamBack) {
  for (bool listening : {false, true}) {
    const fs::path dir = test_dir();
    Seen seen;
    std::unique_ptr<Peer> silent;
    int port = 0;
    if (listening) {
      silent = std::make_unique<Peer>(
          [&](int fd) { await_leaving(fd, seen, std::chrono::seconds(25)); });
      port = silent->port();
    } else {
      port = unused_port();
    }
    std::vector<std::string> args = kMovie;
    args.insert(args.begin(), {"--wait", "60"});
    Tool tool(dir, args_of(port, args));
    // Its set-up done (the output's lock taken), then a little longer: it is connecting.
    ASSERT_TRUE(wait_until([&] { return fs::exists(dir / ".f.jsonl.lock"); }, 30)) << tool.log();
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    tool.signal(SIGINT);
    const auto t0 = Clock::now();
    EXPECT_EQ(tool.wait(20), 128 + SIGINT) << tool.log();
    EXPECT_LT(seconds_since(t0), 5) << tool.log();
    EXPECT_NE(tool.log().find("stopped"), std::string::npos) << tool.log();
    EXPECT_EQ(hidden_files(dir), std::vector<std::string>{}) << "listening: " << listening;
    EXPECT_FALSE(fs::exists(dir / "f.jsonl"));
    EXPECT_FALSE(fs::exists(dir / "m.mp4"));
    seen.release = true;
  }
}

// Version 2 numbers no frame. With ENERGIES before the coordinates (GROMACS, NAMD) a frame's
// step is theirs; without (LAMMPS) frame k is k x --rate, counted on from the highest step the
// stream lists already, so that a second session into the same output keeps the first's frames.
TEST(ImdTool, Version2StepsAreTheEnergiesOrFollowTheStreamsLastStep) {
  const fs::path dir = test_dir();
  auto session = [&](std::vector<int32_t> energies) {
    Peer peer([&](int fd) {
      handshake(fd, 2);
      if (received(fd) != int32_t(Type::go)) return;
      for (int k = 0; k < 2; ++k) {
        if (!energies.empty()) osao::imd::test::energies(fd, energies[k]);
        frame(fd, cube(0.25f * float(k)));
      }
    });
    Tool tool(dir, args_of(peer.port(), {"--rate", "10", "--all"}));
    EXPECT_EQ(tool.wait(60), 0) << tool.log();
    return tool.log();
  };
  session({});
  EXPECT_EQ(listed_steps(dir / "f.jsonl"), (std::vector<long long>{10, 20}));
  const std::string second = session({});
  EXPECT_EQ(listed_steps(dir / "f.jsonl"), (std::vector<long long>{10, 20, 30, 40}));
  EXPECT_NE(second.find("lists steps up to 20 already"), std::string::npos) << second;
  session({5000, 5100});
  EXPECT_EQ(listed_steps(dir / "f.jsonl"), (std::vector<long long>{10, 20, 30, 40, 5000, 5100}));
  // A step that goes back (not this frame's: a server that sends ENERGIES after the coordinates)
  // is not taken: the frame is numbered on.
  session({6000, 5990});
  EXPECT_EQ(listed_steps(dir / "f.jsonl").back(), 6010);
  for (const char* file : {"f.000000030.png", "f.000005100.png"})
    EXPECT_TRUE(fs::exists(dir / file));
}

// The picture osao-imd draws in `dir` of one IMD version 3 frame at step 100: a cubic cell of
// edge `edge` around `xyz`, with `more` options (a topology).
std::vector<char> version3_picture(const fs::path& dir, const std::vector<float>& xyz, float edge,
                                   std::vector<std::string> more) {
  Peer peer([&](int fd) {
    handshake(fd, 3);
    header(fd, Type::sessioninfo, 7);
    const unsigned char info[7] = {1, 0, 1, 1, 1, 0, 0};  // time box coords
    put(fd, info, 7);
    if (received(fd) != int32_t(Type::go)) return;
    header(fd, Type::time, 1);
    const double dt = 0.005, t = 0.5;
    const int64_t step = 100;
    put(fd, &dt, 8), put(fd, &t, 8), put(fd, &step, 8);
    header(fd, Type::box, 1);
    floats(fd, {edge, 0, 0, 0, edge, 0, 0, 0, edge});
    frame(fd, xyz);
  });
  more.insert(more.end(), {"view", "60", "30"});
  Tool tool(dir, args_of(peer.port(), more));
  EXPECT_EQ(tool.wait(60), 0) << tool.log();
  std::ifstream in(dir / "f.000000100.png", std::ios::binary);
  return std::vector<char>(std::istreambuf_iterator<char>(in), {});
}

// Version 3 sends the cell's edges, not where it lies. Without a topology it is centred on the
// atoms (a LAMMPS box from -L/2 to L/2 was drawn from 0 to L); with one, on the topology's box,
// also where the cell has grown since.
TEST(ImdTool, Version3sCellLiesAroundTheAtomsOrWhereTheTopologysBoxIs) {
  std::vector<float> xyz;
  for (int k = 0; k < 8; ++k)
    for (int a = 0; a < 3; ++a) xyz.push_back(k >> a & 1 ? 4.5f : -4.5f);
  xyz.insert(xyz.end(), {1, -2, 0.5f});
  const fs::path dir = test_dir();
  for (const char* sub : {"bare", "topology", "grown", "grown_topology"})
    fs::create_directories(dir / sub);
  write_data(dir / "topology" / "t.data", xyz, 5);
  write_data(dir / "grown" / "t.data", xyz, 5);
  write_data(dir / "grown_topology" / "t.data", xyz, 6);
  const std::vector<char> bare = version3_picture(dir / "bare", xyz, 10, {});
  ASSERT_FALSE(bare.empty());
  EXPECT_TRUE(bare == version3_picture(dir / "topology", xyz, 10, {"--topology", "t.data"}))
      << "the cell around the atoms is not where the topology's box is";
  const std::vector<char> grown =
      version3_picture(dir / "grown", xyz, 12, {"--topology", "t.data"});
  EXPECT_TRUE(grown == version3_picture(dir / "grown_topology", xyz, 12, {"--topology", "t.data"}))
      << "a cell grown from the topology's box is not about its centre";
}
