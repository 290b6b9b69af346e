#include "tools/imd_client.h"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <chrono>
#include <climits>
#include <cstring>
#include <thread>

namespace osao::imd {

namespace {

using Clock = std::chrono::steady_clock;

const char* name_of(Type t) {
  static const char* const kNames[] = {"DISCONNECT",  "ENERGIES", "FCOORDS", "GO",    "HANDSHAKE",
                                       "KILL",        "MDCOMM",   "PAUSE",   "TRATE", "IOERROR",
                                       "SESSIONINFO", "RESUME",   "TIME",    "BOX",   "VELOCITIES",
                                       "FORCES",      "WAIT"};
  const int k = int(t);
  return k >= 0 && k <= int(Type::wait) ? kNames[k] : "an unknown type";
}

uint32_t swap32(uint32_t v) {
  return __builtin_bswap32(v);
}

// A poll timeout of `ms` milliseconds, in poll's range (an --wait of years is a long wait).
int poll_ms(long long ms) {
  return int(std::clamp<long long>(ms, 0, INT_MAX));
}

// Waits until `fd` is ready for `events`: 1, or 0 when `deadline` passes first, or -1 when
// `stop` is set first (looked at every 100 ms: a signal's flag).
int ready_before(int fd, short events, Clock::time_point deadline, const std::atomic<bool>* stop) {
  pollfd p{fd, events, 0};
  for (;;) {
    if (stop && *stop) return -1;
    const auto left =
        std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
    const int r = poll(&p, 1, poll_ms(std::min<long long>(left, 100)));
    if (r == 1) return 1;
    if ((r < 0 && errno != EINTR) || left <= 0) return 0;
  }
}

// One non-blocking connect to `a`, waited for until `deadline`: the socket, or -1 with errno
// (EINTR when `stop` was set).
int connect_before(const addrinfo* a, Clock::time_point deadline, const std::atomic<bool>* stop) {
  const int fd = socket(a->ai_family, a->ai_socktype | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return -1;
  if (connect(fd, a->ai_addr, a->ai_addrlen) != 0 && errno != EINPROGRESS) {
    const int e = errno;
    close(fd);
    errno = e;
    return -1;
  }
  const int ready = ready_before(fd, POLLOUT, deadline, stop);
  int error = 0;
  socklen_t len = sizeof error;
  if (ready != 1 || getsockopt(fd, SOL_SOCKET, SO_ERROR, &error, &len) != 0 || error != 0) {
    close(fd);
    errno = ready < 0 ? EINTR : error ? error : ETIMEDOUT;
    return -1;
  }
  fcntl(fd, F_SETFL, fcntl(fd, F_GETFL) & ~O_NONBLOCK);  // the reads below wait
  // A read waits as long as the simulation takes, but not for a node that went down without a
  // word (no FIN, no reset): probed after a minute of silence, given up after six more.
  const int on = 1, idle = 60, interval = 10, probes = 6;
  setsockopt(fd, SOL_SOCKET, SO_KEEPALIVE, &on, sizeof on);
  setsockopt(fd, IPPROTO_TCP, TCP_KEEPIDLE, &idle, sizeof idle);
  setsockopt(fd, IPPROTO_TCP, TCP_KEEPINTVL, &interval, sizeof interval);
  setsockopt(fd, IPPROTO_TCP, TCP_KEEPCNT, &probes, sizeof probes);
  return fd;
}

}  // namespace

void Client::parse_address(const std::string& address, std::string& host, int& port) {
  const size_t colon = address.rfind(':');
  const std::string digits = colon == std::string::npos ? "" : address.substr(colon + 1);
  char* end = nullptr;
  const long p = digits.empty() ? 0 : std::strtol(digits.c_str(), &end, 10);
  if (colon == 0 || colon == std::string::npos || digits.empty() || *end || p < 1 || p > 65535)
    throw ImdError("'" + address +
                   "' is not HOST:PORT (e.g. localhost:5678, the port the simulation's IMD "
                   "listens on)");
  host = address.substr(0, colon);
  if (host.size() > 2 && host.front() == '[' && host.back() == ']')  // [::1]:5678
    host = host.substr(1, host.size() - 2);
  port = int(p);
}

Client::Client(const std::string& host, int port, double wait_s, const std::atomic<bool>* stop) {
  const auto deadline = Clock::now() + std::chrono::duration_cast<Clock::duration>(
                                           std::chrono::duration<double>(std::max(wait_s, 0.0)));
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* found = nullptr;
  const std::string service = std::to_string(port);
  if (const int r = getaddrinfo(host.c_str(), service.c_str(), &hints, &found))
    throw ImdError("cannot resolve '" + host + "': " + gai_strerror(r));
  std::string why;
  // A connection under way gets at least 2 s, whatever the wait: one to another host needs a
  // round trip (a dropped SYN is sent again after 1 s), which --wait 0 would never see.
  const auto least = Clock::now() + std::chrono::seconds(2);
  // A simulation that has not reached its IMD set-up yet refuses: try again until the deadline.
  while (fd_ < 0 && !(stop && *stop)) {
    for (const addrinfo* a = found; a && fd_ < 0 && !(stop && *stop); a = a->ai_next) {
      fd_ = connect_before(a, std::max(deadline, least), stop);
      if (fd_ < 0) why = std::strerror(errno);
    }
    if (fd_ >= 0 || Clock::now() >= deadline) break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  freeaddrinfo(found);
  if (fd_ < 0 && stop && *stop)
    throw Stopped("stopped before the IMD server at " + host + ":" + service + " was reached");
  if (fd_ < 0)
    throw ImdError("no IMD server at " + host + ":" + service + " (" + why +
                   "): start the simulation with IMD on that port first, or give it time with "
                   "--wait SECONDS");
  try {
    // The server sends its handshake when it accepts; one in nowait mode accepts at its next
    // step, which may be a while. Every read of the handshake is bounded by the same time: a
    // server that sends part of it must not hold the client for ever.
    const auto until = std::max(deadline, Clock::now() + std::chrono::seconds(10));
    const auto left = std::chrono::duration_cast<std::chrono::microseconds>(until - Clock::now());
    timeval limit{time_t(left.count() / 1000000), suseconds_t(left.count() % 1000000)};
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
    const int ready = ready_before(fd_, POLLIN, until, stop);
    if (ready < 0)
      throw Stopped("stopped while waiting for the handshake of the IMD server at " + host + ":" +
                    service);
    if (ready == 0)
      throw ImdError("the server at " + host + ":" + service +
                     " accepted the connection but sent no IMD handshake");
    uint32_t header[2];
    read_exact(header, sizeof header, "the handshake");
    const uint32_t type = ntohl(header[0]), raw = header[1];
    if (type != uint32_t(Type::handshake))
      throw ImdError("the server's first packet is not an IMD handshake (type " +
                     std::to_string(type) + "): is " + host + ":" + service + " an IMD port?");
    // The version is in the server's byte order, not swapped for the network.
    if (raw == 2 || raw == 3) {
      session_.version = int(raw);
    } else if (swap32(raw) == 2 || swap32(raw) == 3) {
      session_.version = int(swap32(raw));
      swap_ = true;
    } else {
      throw ImdError("the server speaks IMD version " + std::to_string(raw) +
                     " (or another byte order); osao-imd reads versions 2 and 3");
    }
    if (session_.version == 3) {
      Type t;
      int32_t length;
      if (!read_header(t, length) || t != Type::sessioninfo || length != 7)
        throw ImdError("an IMD version 3 server must describe its session after the handshake");
      uint8_t info[7];
      read_exact(info, sizeof info, "the session description");
      session_.time = info[0], session_.energies = info[1], session_.box = info[2];
      session_.coords = info[3], session_.wrapped = info[4], session_.velocities = info[5];
      session_.forces = info[6];
    }
    send_header(Type::go, 0);
    const timeval none{0, 0};  // from now on a read waits as long as the simulation takes
    setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &none, sizeof none);
  } catch (...) {
    disconnect();
    close(fd_);
    fd_ = -1;
    throw;
  }
}

// Always with DISCONNECT: LAMMPS's fix imd reads a client that closes without it over and over
// (the socket stays readable at its end) and never gets past that step.
Client::~Client() {
  if (fd_ < 0) return;
  disconnect();
  close(fd_);
}

void Client::expect_atoms(int32_t count) {
  expected_atoms_ = count;
}

void Client::read_exact(void* data, size_t bytes, const char* what) {
  char* at = static_cast<char*>(data);
  while (bytes) {
    const ssize_t n = recv(fd_, at, bytes, 0);
    if (n > 0) {
      at += n, bytes -= size_t(n);
    } else if (n == 0) {
      throw ImdError(std::string("the IMD stream ended inside ") + what);
    } else if (errno != EINTR) {
      throw ImdError(std::string("reading ") + what +
                     " from the IMD server: " + std::strerror(errno));
    }
  }
}

bool Client::read_header(Type& type, int32_t& length) {
  uint32_t header[2];
  // EOF before a header is the server closing between packets: the end of the stream.
  char* at = reinterpret_cast<char*>(header);
  ssize_t n;
  do n = recv(fd_, at, sizeof header, MSG_PEEK);
  while (n < 0 && errno == EINTR);
  if (n == 0) return false;
  read_exact(header, sizeof header, "a packet header");
  type = Type(int32_t(ntohl(header[0])));
  length = int32_t(ntohl(header[1]));
  return true;
}

void Client::send_header(Type type, int32_t length) {
  const uint32_t header[2] = {htonl(uint32_t(type)), htonl(uint32_t(length))};
  const char* at = reinterpret_cast<const char*>(header);
  size_t left = sizeof header;
  while (left) {
    const ssize_t n = send(fd_, at, left, MSG_NOSIGNAL);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0)
      throw ImdError(std::string("sending ") + name_of(type) +
                     " to the IMD server: " + std::strerror(errno));
    at += n, left -= size_t(n);
  }
}

void Client::check_atoms(int32_t count, const char* what) const {
  if (count < 0 || count > kMaxAtoms)
    throw ImdError(std::string("the IMD server sent ") + what + " of " + std::to_string(count) +
                   " atoms, which no frame holds (a corrupt stream?)");
  const int32_t expected = expected_atoms_;
  if (expected >= 0 && count != expected)
    throw ImdError(std::string("the IMD server sent ") + what + " of " + std::to_string(count) +
                   " atoms, the topology has " + std::to_string(expected) +
                   ": give a topology of the atoms IMD sends (fix imd's group)");
}

void Client::read_floats(std::vector<float>& out, int32_t count, const char* what) {
  check_atoms(count, what);
  // Grown as the bytes arrive: a server that claims many atoms and sends none costs a chunk.
  const size_t total = 3 * size_t(count), chunk = size_t(1) << 18;
  out.clear();
  while (out.size() < total) {
    const size_t at = out.size(), n = std::min(chunk, total - at);
    out.resize(at + n);
    read_exact(out.data() + at, n * sizeof(float), what);
  }
  swap_floats(out);
}

void Client::swap_floats(std::vector<float>& values) const {
  if (!swap_) return;
  for (float& v : values) {
    uint32_t u;
    std::memcpy(&u, &v, 4);
    u = swap32(u);
    std::memcpy(&v, &u, 4);
  }
}

void Client::skip(size_t bytes, const char* what) {
  char buffer[4096];
  while (bytes) {
    const size_t n = std::min(bytes, sizeof buffer);
    read_exact(buffer, n, what);
    bytes -= n;
  }
}

// A packet of a frame, its header read: its payload into `frame`. False for DISCONNECT (the
// server lets the client go; a frame begun is dropped).
bool Client::read_packet(Type type, int32_t length, Frame& frame) {
  switch (type) {
    case Type::energies: {  // the step, then nine energies, which nothing draws
      if (length != 1) throw ImdError("an IMD ENERGIES packet must hold one record");
      uint32_t tstep;
      read_exact(&tstep, 4, "an ENERGIES packet");
      skip(36, "an ENERGIES packet");
      if (!frame.has_time) {  // version 3's TIME has the step, 64 bits wide
        frame.step = int32_t(swap_ ? swap32(tstep) : tstep);
        frame.has_step = true;
      }
      break;
    }
    case Type::time: {
      if (session_.version != 3 || length != 1)
        throw ImdError("an IMD TIME packet belongs to version 3 and holds one record");
      unsigned char raw[24];
      read_exact(raw, sizeof raw, "a TIME packet");
      if (swap_)
        for (int w = 0; w < 3; ++w) std::reverse(raw + 8 * w, raw + 8 * w + 8);
      std::memcpy(&frame.dt, raw, 8);
      std::memcpy(&frame.time, raw + 8, 8);
      std::memcpy(&frame.step, raw + 16, 8);
      frame.has_time = frame.has_step = true;
      break;
    }
    case Type::box: {
      if (session_.version != 3 || length != 1)
        throw ImdError("an IMD BOX packet belongs to version 3 and holds one record");
      std::vector<float> box(9);
      read_exact(box.data(), 9 * sizeof(float), "a BOX packet");
      swap_floats(box);
      std::copy(box.begin(), box.end(), frame.box.begin());
      frame.has_box = true;
      break;
    }
    case Type::fcoords:
      read_floats(frame.coords, length, "coordinates");
      break;
    case Type::velocities:  // not drawn
    case Type::forces:
      check_atoms(length, name_of(type));
      skip(12 * size_t(length), name_of(type));
      break;
    case Type::disconnect:
      return false;
    case Type::ioerror:
      throw ImdError("the IMD server reported an I/O error");
    default:
      throw ImdError(std::string("the IMD server sent ") + name_of(type) + " (type " +
                     std::to_string(int(type)) + ", length " + std::to_string(length) +
                     "), which a server does not send during a run");
  }
  return true;
}

bool Client::frame_comes() {
  pollfd p{fd_, POLLIN, 0};
  for (;;) {
    const bool last_look = between_;
    const int r = poll(&p, 1, last_look ? 0 : 100);
    if (r > 0 || (r < 0 && errno != EINTR)) return true;  // data, the end or an error: read it
    if (r == 0 && last_look) return false;
  }
}

bool Client::next(Frame& frame) {
  frame.has_time = frame.has_step = frame.has_box = false;
  frame.coords.clear();
  if (!frame_comes()) return false;
  const Session& s = session_;
  // Version 3's packets of a frame come in this order; the frame ends with the last announced.
  const Type order[] = {Type::time,    Type::energies,   Type::box,
                        Type::fcoords, Type::velocities, Type::forces};
  const bool announced[] = {s.time, s.energies, s.box, s.coords, s.velocities, s.forces};
  Type last = Type::fcoords;
  if (s.version == 3)
    for (int k = 0; k < 6; ++k)
      if (announced[k]) last = order[k];
  bool started = false;
  for (;;) {
    Type type;
    int32_t length;
    if (!read_header(type, length)) {
      if (started) throw ImdError("the IMD stream ended inside a frame");
      return false;
    }
    if (s.version == 3) {
      const int k = int(std::find(order, order + 6, type) - order);
      if (k < 6 && !announced[k])
        throw ImdError(std::string("the IMD server sent ") + name_of(type) +
                       ", which its session did not announce");
    }
    // Version 2's ENERGIES are no part of a frame (a server sends them beside the coordinates,
    // GROMACS before them): a stream that ends after one ends between frames.
    started |= s.version == 3 || type != Type::energies;
    if (!read_packet(type, length, frame)) return false;
    if (type == last) return true;
  }
}

void Client::set_rate(int rate) {
  send_header(Type::trate, rate);
}

void Client::disconnect() {
  if (fd_ < 0 || left_) return;
  left_ = true;
  try {
    send_header(Type::disconnect, 0);
  } catch (const ImdError&) {
    // The server went first: nothing to tell it.
  }
  // No more from us; the server closes once it has read DISCONNECT, and reading on until then
  // keeps its writes from running into a reset (LAMMPS's writes are not guarded from SIGPIPE).
  shutdown(fd_, SHUT_WR);
}

void Client::stop_reading() {
  if (fd_ >= 0) shutdown(fd_, SHUT_RD);
}

void Client::stop_between_frames() {
  between_ = true;
}

}  // namespace osao::imd
