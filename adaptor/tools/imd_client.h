// The client side of IMD (Interactive Molecular Dynamics), the live stream of VMD that GROMACS
// (`gmx mdrun -imdport`), NAMD and LAMMPS (`fix imd`) serve: version 2 (coordinates, energies)
// and version 3 where the peer offers it (a session description, then per frame time and step,
// box, coordinates, velocities, forces). A header is two 32-bit big-endian integers, type and
// length; the handshake's length is the version in the server's own byte order, which is how a
// client learns the byte order of every payload after it. Nothing is trusted: a length beyond
// what a frame can hold, a packet that does not belong, or a stream that ends inside a packet
// is an ImdError that says which.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

namespace osao::imd {

enum class Type : int32_t {
  disconnect = 0,
  energies = 1,
  fcoords = 2,
  go = 3,
  handshake = 4,
  kill = 5,
  mdcomm = 6,
  pause = 7,
  trate = 8,
  ioerror = 9,
  sessioninfo = 10,  // version 3 from here on
  resume = 11,
  time = 12,
  box = 13,
  velocities = 14,
  forces = 15,
  wait = 16,
};

struct ImdError : std::runtime_error {
  using std::runtime_error::runtime_error;
};
// The stop flag was set while the client connected or waited for the handshake.
struct Stopped : ImdError {
  using ImdError::ImdError;
};

// What a version 3 server sends with each frame (its session description); version 2 sends
// coordinates, and energies where the server has them.
struct Session {
  int version = 2;
  bool time = false, energies = false, box = false, coords = true, wrapped = true;
  bool velocities = false, forces = false;
};

// One frame as received. Coordinates in the server's units (Angstrom for the codes above; NAMD
// and GROMACS send Angstrom too), by atom in the server's order (LAMMPS: sorted atom IDs).
struct Frame {
  bool has_time = false;
  double dt = 0, time = 0;
  // The step: version 3's TIME, else the ENERGIES record that came before the coordinates
  // (GROMACS and NAMD send one with the step in it; LAMMPS's version 2 sends none).
  bool has_step = false;
  int64_t step = 0;
  bool has_box = false;
  std::array<float, 9> box{};  // the cell's three edge vectors, a then b then c
  std::vector<float> coords;   // velocities and forces are read past: nothing draws them
};

// The most atoms a frame may claim: beyond it a length is taken for a corrupt packet (12 bytes
// an atom: 3 GB of coordinates).
constexpr int32_t kMaxAtoms = 1 << 28;

class Client {
 public:
  // Connects to HOST:PORT, waiting up to `wait_s` for a server that does not listen yet, does
  // the handshake and says go. ImdError when no server answers in time or the handshake is not
  // IMD; Stopped as soon as `stop` (a signal handler's flag, if given) is set meanwhile.
  Client(const std::string& host, int port, double wait_s, const std::atomic<bool>* stop = nullptr);
  ~Client();
  Client(const Client&) = delete;
  Client& operator=(const Client&) = delete;

  const Session& session() const { return session_; }
  int socket() const { return fd_; }  // for a signal handler's last DISCONNECT
  // The next frame into `frame` (its buffers reused). False when the server closed the stream
  // between frames (the simulation ended or let the client go); ImdError when it broke off
  // inside one or sent what IMD does not allow. Waits as long as the simulation takes.
  bool next(Frame& frame);
  // Asks the server to send every `rate` steps (IMD_TRATE).
  void set_rate(int rate);
  // Tells the server that this client leaves (IMD_DISCONNECT; the simulation goes on) and sends
  // nothing more. Reading goes on until the server closes (next() returns false), which keeps
  // the server's writes of a frame from meeting a reset; stop_reading ends it at once, for a
  // server that does not close. Any thread.
  void disconnect();
  void stop_reading();
  // next() returns false at the next frame of which nothing has come yet; one begun is read to
  // its end, so that a server that is writing it never meets a reset. Any thread.
  void stop_between_frames();
  // Coordinates of any other atom count are refused before they are read (a topology's count,
  // known once it is read while the frames come). Any thread.
  void expect_atoms(int32_t count);

  // "HOST:PORT" into its parts; ImdError for anything else.
  static void parse_address(const std::string& address, std::string& host, int& port);

 private:
  void read_exact(void* data, size_t bytes, const char* what);  // ImdError at EOF or error
  bool read_header(Type& type, int32_t& length);                // false at EOF before it
  bool frame_comes();  // waits for a frame's first byte; false after stop_between_frames
  void send_header(Type type, int32_t length);
  bool read_packet(Type type, int32_t length, Frame& frame);
  void check_atoms(int32_t count, const char* what) const;
  void read_floats(std::vector<float>& out, int32_t count, const char* what);
  void swap_floats(std::vector<float>& values) const;
  void skip(size_t bytes, const char* what);

  int fd_ = -1;
  bool swap_ = false;                        // the server's byte order is not ours
  std::atomic<bool> left_{false};            // disconnect() was called
  std::atomic<bool> between_{false};         // stop_between_frames() was called
  std::atomic<int32_t> expected_atoms_{-1};  // expect_atoms (from another thread); -1: any
  Session session_;
};

}  // namespace osao::imd
