"""An IMD client that only reads: the handshake, go, then every frame read and thrown away.
The baseline of bench/imd_overhead.sh. Usage: imd_null_client.py HOST:PORT"""
import socket
import struct
import sys
import time

host, port = sys.argv[1].rsplit(":", 1)
deadline = time.time() + 120
while True:
    try:
        s = socket.create_connection((host, int(port)))
        break
    except ConnectionRefusedError:
        if time.time() > deadline:
            raise
        time.sleep(0.1)


def read_exact(n):
    data = bytearray()
    while len(data) < n:
        chunk = s.recv(n - len(data))
        if not chunk:
            return None
        data += chunk
    return bytes(data)


kind, _ = struct.unpack("!ii", read_exact(8))
assert kind == 4, "not an IMD handshake"
s.sendall(struct.pack("!ii", 3, 0))  # go
frames = 0
while True:
    header = read_exact(8)
    if header is None:
        break
    kind, length = struct.unpack("!ii", header)
    if kind == 2:  # coordinates
        read_exact(12 * length)
        frames += 1
    elif kind == 1:  # energies
        read_exact(40)
print(f"null client: {frames} frames read")
