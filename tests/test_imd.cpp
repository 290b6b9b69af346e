// The IMD client against a scripted server on a local port: versions 2 and 3, the other byte
// order, and what a broken or hostile server sends.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cstring>
#include <functional>
#include <string>
#include <thread>
#include <vector>

#include "imd_peer.h"
#include "tools/imd_client.h"

namespace {

using osao::imd::Client;
using osao::imd::Frame;
using osao::imd::ImdError;
using osao::imd::Type;
using namespace osao::imd::test;

// What the client makes of a version 2 stream that `body` sends after the handshake and go.
std::string error_of(std::function<void(int)> body, int version = 2) {
  Peer peer([&](int fd) {
    handshake(fd, version);
    if (version == 3) {
      header(fd, Type::sessioninfo, 7);
      const unsigned char info[7] = {1, 0, 1, 1, 1, 0, 0};  // time, box, coords
      put(fd, info, 7);
    }
    if (received(fd) != int32_t(Type::go)) return;
    body(fd);
  });
  try {
    Client c("127.0.0.1", peer.port(), 5);
    Frame f;
    while (c.next(f)) {
    }
  } catch (const ImdError& e) {
    return e.what();
  }
  return "";
}

TEST(Imd, Version2SaysGoReadsFramesAndLeavesWithDisconnect) {
  std::atomic<int32_t> after_go{-2}, rate{0};
  Peer peer([&](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    header(fd, Type::energies, 1);  // GROMACS and NAMD send energies; LAMMPS does not
    put(fd, std::vector<char>(40).data(), 40);
    header(fd, Type::fcoords, 2);
    floats(fd, {1, 2, 3, 4, 5, 6});
    header(fd, Type::fcoords, 2);
    floats(fd, {7, 8, 9, 10, 11, 12});
    int32_t length = 0;
    received(fd, &length);  // TRATE's length is the rate
    rate = length;
    after_go = received(fd);
  });
  Client c("127.0.0.1", peer.port(), 5);
  EXPECT_EQ(c.session().version, 2);
  Frame f;
  ASSERT_TRUE(c.next(f));
  EXPECT_EQ(f.coords, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  EXPECT_FALSE(f.has_time);
  ASSERT_TRUE(c.next(f));
  EXPECT_EQ(f.coords[5], 12);
  c.set_rate(25);
  c.disconnect();
  EXPECT_FALSE(c.next(f));  // disconnected: the stream ends
  while (after_go == -2) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  EXPECT_EQ(rate, 25);
  EXPECT_EQ(after_go, int32_t(Type::disconnect));  // never KILL: the simulation goes on
}

TEST(Imd, TheServersByteOrderComesFromTheHandshake) {
  Peer peer([&](int fd) {
    handshake(fd, 2, /*swap=*/true);
    if (received(fd) != int32_t(Type::go)) return;
    header(fd, Type::fcoords, 1);
    floats(fd, {1.5f, -2.25f, 1e3f}, /*swap=*/true);
  });
  Client c("127.0.0.1", peer.port(), 5);
  Frame f;
  ASSERT_TRUE(c.next(f));
  EXPECT_EQ(f.coords, (std::vector<float>{1.5f, -2.25f, 1e3f}));
  EXPECT_FALSE(c.next(f));  // the server closed between frames: the end
}

TEST(Imd, Version3GivesStepTimeBoxAndVelocities) {
  Peer peer([&](int fd) {
    handshake(fd, 3);
    header(fd, Type::sessioninfo, 7);
    const unsigned char info[7] = {1, 0, 1, 1, 1, 1, 0};  // time box coords wrapped velocities
    put(fd, info, 7);
    if (received(fd) != int32_t(Type::go)) return;
    for (int64_t step : {100, 200}) {
      header(fd, Type::time, 1);
      const double dt = 0.005, t = 0.005 * double(step);
      put(fd, &dt, 8), put(fd, &t, 8), put(fd, &step, 8);
      header(fd, Type::box, 1);
      floats(fd, {10, 0, 0, 1, 11, 0, 0.5f, 0.25f, 12});
      header(fd, Type::fcoords, 1);
      floats(fd, {1, 2, 3});
      header(fd, Type::velocities, 1);
      floats(fd, {-1, -2, -3});
    }
  });
  Client c("127.0.0.1", peer.port(), 5);
  EXPECT_EQ(c.session().version, 3);
  EXPECT_TRUE(c.session().box);
  EXPECT_FALSE(c.session().forces);
  Frame f;
  ASSERT_TRUE(c.next(f));
  EXPECT_TRUE(f.has_time);
  EXPECT_EQ(f.step, 100);
  EXPECT_DOUBLE_EQ(f.time, 0.5);
  ASSERT_TRUE(f.has_box);
  EXPECT_EQ(f.box[4], 11);
  EXPECT_EQ(f.box[7], 0.25f);
  EXPECT_EQ(f.coords, (std::vector<float>{1, 2, 3}));  // the velocities read past, not drawn
  ASSERT_TRUE(c.next(f));
  EXPECT_EQ(f.step, 200);
  EXPECT_FALSE(c.next(f));
}

TEST(Imd, Version3InTheOtherByteOrder) {
  Peer peer([&](int fd) {
    handshake(fd, 3, /*swap=*/true);
    header(fd, Type::sessioninfo, 7);
    const unsigned char info[7] = {1, 0, 1, 1, 1, 0, 0};  // time box coords
    put(fd, info, 7);
    if (received(fd) != int32_t(Type::go)) return;
    header(fd, Type::time, 1);
    double dt = 0.002, t = 1.5;
    int64_t step = 750;
    for (unsigned char* w :
         {reinterpret_cast<unsigned char*>(&dt), reinterpret_cast<unsigned char*>(&t),
          reinterpret_cast<unsigned char*>(&step)}) {
      std::reverse(w, w + 8);
      put(fd, w, 8);
    }
    header(fd, Type::box, 1);
    floats(fd, {10, 0, 0, 1, 11, 0, 0.5f, 0.25f, 12}, /*swap=*/true);
    header(fd, Type::fcoords, 1);
    floats(fd, {1, 2, 3}, /*swap=*/true);
  });
  Client c("127.0.0.1", peer.port(), 5);
  Frame f;
  ASSERT_TRUE(c.next(f));
  EXPECT_EQ(f.step, 750);
  EXPECT_DOUBLE_EQ(f.time, 1.5);
  EXPECT_DOUBLE_EQ(f.dt, 0.002);
  EXPECT_EQ(f.box[0], 10);
  EXPECT_EQ(f.box[6], 0.5f);
  EXPECT_EQ(f.coords, (std::vector<float>{1, 2, 3}));
}

// Leaving from another thread while a read waits: DISCONNECT goes out, the stream is read on
// until the server closes (so that its writes never meet a reset), and the read ends cleanly.
TEST(Imd, DisconnectFromAnotherThreadEndsAWaitingReadCleanly) {
  std::atomic<int32_t> got{-2};
  std::atomic<bool> sent_after{false};
  Peer peer([&](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    got = received(fd);            // waits for the client's DISCONNECT
    header(fd, Type::fcoords, 1);  // a frame already on its way
    floats(fd, {4, 5, 6});
    sent_after = true;
  });
  Client c("127.0.0.1", peer.port(), 5);
  Frame f;
  bool read = true;
  std::thread waiting([&] { read = c.next(f); });
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  c.disconnect();
  waiting.join();
  EXPECT_EQ(got, int32_t(Type::disconnect));
  EXPECT_TRUE(sent_after);
  // The frame that was on its way was read, then the end of the stream.
  if (read) EXPECT_FALSE(c.next(f));
}

// GROMACS and NAMD send no step in version 2's coordinates, but one in the ENERGIES record sent
// before them: the frame's step, in either byte order. A frame without one has none.
TEST(Imd, Version2StepsComeFromTheEnergiesBeforeTheCoordinates) {
  for (bool swap : {false, true}) {
    Peer peer([&](int fd) {
      handshake(fd, 2, swap);
      if (received(fd) != int32_t(Type::go)) return;
      energies(fd, 1000, swap);
      header(fd, Type::fcoords, 1);
      floats(fd, {1, 2, 3}, swap);
      header(fd, Type::fcoords, 1);  // a frame without energies
      floats(fd, {4, 5, 6}, swap);
      energies(fd, 70000, swap);
      header(fd, Type::fcoords, 1);
      floats(fd, {7, 8, 9}, swap);
    });
    Client c("127.0.0.1", peer.port(), 5);
    Frame f;
    ASSERT_TRUE(c.next(f));
    EXPECT_TRUE(f.has_step);
    EXPECT_EQ(f.step, 1000) << "swapped: " << swap;
    EXPECT_FALSE(f.has_time);
    ASSERT_TRUE(c.next(f));
    EXPECT_FALSE(f.has_step);
    ASSERT_TRUE(c.next(f));
    EXPECT_TRUE(f.has_step);
    EXPECT_EQ(f.step, 70000) << "swapped: " << swap;
    EXPECT_EQ(f.coords, (std::vector<float>{7, 8, 9}));
  }
}

// A version 2 stream may end with the ENERGIES of a step after its last coordinates: that is
// the end of the stream, not one cut inside a frame.
TEST(Imd, Version2EndingWithEnergiesEndsBetweenFrames) {
  Peer peer([&](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    header(fd, Type::fcoords, 1);
    floats(fd, {1, 2, 3});
    header(fd, Type::energies, 1);
    put(fd, std::vector<char>(40).data(), 40);
  });
  Client c("127.0.0.1", peer.port(), 5);
  Frame f;
  ASSERT_TRUE(c.next(f));
  EXPECT_EQ(f.coords, (std::vector<float>{1, 2, 3}));
  try {
    EXPECT_FALSE(c.next(f));
  } catch (const ImdError& e) {
    ADD_FAILURE() << "a normal end taken for a broken stream: " << e.what();
  }
}

// Told to stop between frames while a frame is half sent, the client reads it to its end (the
// server is writing it: a reset would meet that write), then stops, the server still there.
TEST(Imd, StoppingBetweenFramesReadsTheFrameOnItsWayToItsEnd) {
  std::atomic<bool> half{false}, release{false};
  Peer peer([&](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    header(fd, Type::fcoords, 2);
    floats(fd, {1, 2, 3});
    half = true;
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    floats(fd, {4, 5, 6});
    while (!release) std::this_thread::sleep_for(std::chrono::milliseconds(10));
  });
  Client c("127.0.0.1", peer.port(), 5);
  while (!half) std::this_thread::sleep_for(std::chrono::milliseconds(5));
  c.stop_between_frames();
  Frame f;
  EXPECT_TRUE(c.next(f));
  EXPECT_EQ(f.coords, (std::vector<float>{1, 2, 3, 4, 5, 6}));
  const auto t0 = std::chrono::steady_clock::now();
  EXPECT_FALSE(c.next(f));  // nothing more has come: no wait for the server's next step
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0);
  release = true;
}

TEST(Imd, AnotherAtomCountThanTheTopologysIsRefusedBeforeItIsRead) {
  std::string e = error_of([](int fd) {
    header(fd, Type::fcoords, 1000000);  // claims a million atoms, sends nothing
  });
  EXPECT_NE(e.find("ended inside"), std::string::npos) << e;
  Peer peer([&](int fd) {
    handshake(fd, 2);
    if (received(fd) != int32_t(Type::go)) return;
    header(fd, Type::fcoords, 3);
    floats(fd, {0, 0, 0, 1, 1, 1, 2, 2, 2});
  });
  Client c("127.0.0.1", peer.port(), 5);
  c.expect_atoms(2);
  Frame f;
  try {
    c.next(f);
    ADD_FAILURE() << "3 atoms accepted for a topology of 2";
  } catch (const ImdError& err) {
    EXPECT_NE(std::string(err.what()).find("the topology has 2"), std::string::npos) << err.what();
  }
}

TEST(Imd, WhatIsNotIMDIsRefusedWithWhatWasWrong) {
  {
    Peer peer([](int fd) { header(fd, Type::fcoords, 2); });
    EXPECT_THROW(
        {
          try {
            Client c("127.0.0.1", peer.port(), 5);
          } catch (const ImdError& e) {
            EXPECT_NE(std::string(e.what()).find("not an IMD handshake"), std::string::npos);
            throw;
          }
        },
        ImdError);
  }
  {
    Peer peer([](int fd) { handshake(fd, 7); });
    try {
      Client c("127.0.0.1", peer.port(), 5);
      ADD_FAILURE() << "version 7 accepted";
    } catch (const ImdError& e) {
      EXPECT_NE(std::string(e.what()).find("version 7"), std::string::npos) << e.what();
    }
  }
}

TEST(Imd, HostilePacketsAreErrorsNotCrashes) {
  auto has = [](const std::string& error, const char* part) {
    return error.find(part) != std::string::npos;
  };
  std::string e = error_of([](int fd) { header(fd, Type::fcoords, -1); });
  EXPECT_TRUE(has(e, "no frame holds")) << e;
  e = error_of([](int fd) { header(fd, Type::fcoords, 1 << 29); });
  EXPECT_TRUE(has(e, "no frame holds")) << e;
  e = error_of([](int fd) {
    header(fd, Type::fcoords, 1000);
    floats(fd, {1, 2, 3});  // then the server goes
  });
  EXPECT_TRUE(has(e, "ended inside")) << e;
  e = error_of([](int fd) { header(fd, Type(99), 0); });
  EXPECT_TRUE(has(e, "type 99")) << e;
  e = error_of([](int fd) { header(fd, Type::go, 0); });
  EXPECT_TRUE(has(e, "does not send")) << e;
  e = error_of([](int fd) { header(fd, Type::time, 1); }, 2);  // version 3's packet in version 2
  EXPECT_TRUE(has(e, "version 3")) << e;
  e = error_of(
      [](int fd) {
        header(fd, Type::forces, 1);  // not announced by the session
        floats(fd, {0, 0, 0});
      },
      3);
  EXPECT_TRUE(has(e, "did not announce")) << e;
  e = error_of(
      [](int fd) {
        header(fd, Type::time, 1);  // a frame begun, then the end
        put(fd, std::vector<char>(24).data(), 24);
      },
      3);
  EXPECT_TRUE(has(e, "inside a frame")) << e;
}

TEST(Imd, NoServerIsAnErrorAfterTheWaitNotAHang) {
  const int port = unused_port();
  const auto t0 = std::chrono::steady_clock::now();
  try {
    Client c("127.0.0.1", port, 0.5);
    ADD_FAILURE() << "connected to nothing";
  } catch (const ImdError& e) {
    EXPECT_NE(std::string(e.what()).find("no IMD server"), std::string::npos) << e.what();
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  EXPECT_GE(s, 0.4);  // it tried for the time it was given...
  EXPECT_LT(s, 5.0);  // ...and no longer
}

// --wait 0 still lets a connection under way complete: here the server's backlog is full, so
// the first SYN is dropped and the connection is made by the one sent again a second later,
// as one to another host needs a round trip before it is made.
TEST(Imd, WaitZeroStillCompletesAConnectionThatTakesARoundTrip) {
  const int listener = socket(AF_INET, SOCK_STREAM, 0);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  socklen_t len = sizeof a;
  ASSERT_EQ(bind(listener, reinterpret_cast<sockaddr*>(&a), len), 0);
  ASSERT_EQ(listen(listener, 0), 0);  // room for one connection not yet accepted
  ASSERT_EQ(getsockname(listener, reinterpret_cast<sockaddr*>(&a), &len), 0);
  const int filler = socket(AF_INET, SOCK_STREAM, 0);  // takes that room
  ASSERT_EQ(connect(filler, reinterpret_cast<sockaddr*>(&a), len), 0);
  std::thread server([&] {
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    close(accept(listener, nullptr, nullptr));  // the filler: room again
    const int fd = accept(listener, nullptr, nullptr);
    if (fd < 0) return;
    handshake(fd, 2);
    received(fd);  // GO
    received(fd);  // the end
    close(fd);
  });
  try {
    Client c("127.0.0.1", ntohs(a.sin_port), 0);
    EXPECT_EQ(c.session().version, 2);
  } catch (const ImdError& e) {
    ADD_FAILURE() << e.what();
    shutdown(listener, SHUT_RDWR);
  }
  server.join();
  close(filler);
  close(listener);
}

// A read waits for the simulation as long as it takes, but a node that went down silently is
// found out by TCP's keepalive probes.
TEST(Imd, TheConnectionIsKeptAliveAndADeadPeerFoundOut) {
  Peer peer([&](int fd) {
    handshake(fd, 2);
    received(fd);
  });
  Client c("127.0.0.1", peer.port(), 5);
  int on = 0, idle = 0;
  socklen_t n = sizeof on;
  ASSERT_EQ(getsockopt(c.socket(), SOL_SOCKET, SO_KEEPALIVE, &on, &n), 0);
  EXPECT_EQ(on, 1);
  n = sizeof idle;
  ASSERT_EQ(getsockopt(c.socket(), IPPROTO_TCP, TCP_KEEPIDLE, &idle, &n), 0);
  EXPECT_EQ(idle, 60);
}

TEST(Imd, AddressesAreHostColonPort) {
  std::string host;
  int port = 0;
  Client::parse_address("localhost:5678", host, port);
  EXPECT_EQ(host, "localhost");
  EXPECT_EQ(port, 5678);
  Client::parse_address("[::1]:3000", host, port);
  EXPECT_EQ(host, "::1");
  for (const char* bad : {"5678", "localhost:", ":5678", "host:0", "host:70000", "host:12ab"})
    EXPECT_THROW(Client::parse_address(bad, host, port), ImdError) << bad;
}

}  // namespace
