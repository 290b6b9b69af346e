// A scripted IMD server for the tests: it accepts one client on 127.0.0.1 and runs a script on
// its socket, with helpers to send what a server sends and read what the client says.
#pragma once

#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <unistd.h>

#include <cstdint>
#include <cstring>
#include <functional>
#include <stdexcept>
#include <thread>
#include <vector>

#include "tools/imd_client.h"

namespace osao::imd::test {

// A TCP socket bound to a free port of 127.0.0.1 (`port` set), listening for `backlog`
// connections not yet accepted, or not listening with a negative one.
inline int local_socket(int& port, int backlog) {
  const int fd = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  if (fd < 0 || bind(fd, reinterpret_cast<sockaddr*>(&a), len) != 0 ||
      (backlog >= 0 && listen(fd, backlog) != 0) ||
      getsockname(fd, reinterpret_cast<sockaddr*>(&a), &len) != 0)
    throw std::runtime_error("test peer: no local port");
  port = ntohs(a.sin_port);
  return fd;
}

// A port nothing listens on: one that was free a moment ago.
inline int unused_port() {
  int port = 0;
  close(local_socket(port, -1));
  return port;
}

// A server that accepts one client on 127.0.0.1 and runs `script` on its socket.
class Peer {
 public:
  explicit Peer(std::function<void(int)> script) {
    listen_ = local_socket(port_, 1);
    thread_ = std::thread([this, script] {
      const int fd = accept(listen_, nullptr, nullptr);
      if (fd < 0) return;
      // A script's read gives up after a while: a test that goes wrong fails, it does not hang.
      const timeval limit{30, 0};
      setsockopt(fd, SOL_SOCKET, SO_RCVTIMEO, &limit, sizeof limit);
      script(fd);
      close(fd);
    });
  }
  ~Peer() {
    shutdown(listen_, SHUT_RDWR);
    thread_.join();
    close(listen_);
  }
  int port() const { return port_; }

 private:
  int listen_ = -1, port_ = 0;
  std::thread thread_;
};

inline uint32_t swapped(uint32_t v) {
  return __builtin_bswap32(v);
}

inline void put(int fd, const void* data, size_t n) {
  const char* at = static_cast<const char*>(data);
  while (n) {
    const ssize_t w = send(fd, at, n, MSG_NOSIGNAL);
    if (w <= 0) return;
    at += w, n -= size_t(w);
  }
}

inline void header(int fd, Type type, int32_t length) {
  const uint32_t h[2] = {htonl(uint32_t(type)), htonl(uint32_t(length))};
  put(fd, h, sizeof h);
}

// The handshake of `version`, its length in the server's byte order (`swap`: the other one).
inline void handshake(int fd, int version, bool swap = false) {
  const uint32_t h[2] = {htonl(uint32_t(Type::handshake)),
                         swap ? swapped(uint32_t(version)) : uint32_t(version)};
  put(fd, h, sizeof h);
}

inline void floats(int fd, std::vector<float> v, bool swap = false) {
  if (swap)
    for (float& f : v) {
      uint32_t u;
      std::memcpy(&u, &f, 4);
      u = swapped(u);
      std::memcpy(&f, &u, 4);
    }
  put(fd, v.data(), v.size() * sizeof(float));
}

// The header the client sent next: its type, or -1 at the end of the stream.
inline int32_t received(int fd, int32_t* length = nullptr) {
  uint32_t h[2];
  size_t got = 0;
  while (got < sizeof h) {
    const ssize_t r = recv(fd, reinterpret_cast<char*>(h) + got, sizeof h - got, 0);
    if (r <= 0) return -1;
    got += size_t(r);
  }
  if (length) *length = int32_t(ntohl(h[1]));
  return int32_t(ntohl(h[0]));
}

// An ENERGIES record of `step` and nine energies, in the server's byte order (`swap`: the other).
inline void energies(int fd, int32_t step, bool swap = false) {
  header(fd, Type::energies, 1);
  const uint32_t tstep = swap ? swapped(uint32_t(step)) : uint32_t(step);
  put(fd, &tstep, 4);
  floats(fd, std::vector<float>(9, 1.0f), swap);
}

}  // namespace osao::imd::test
