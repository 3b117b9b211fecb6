"""A hostile feed on a loopback port for `jmpp live tcp://…`: for the first half of the time,
random bytes with truncated Beast frames between them; then the connection drops and, once
jmpp has reconnected, AVR-looking text that never ends its line, with invalid UTF-8 in it.
Usage: flood.py PORT SECONDS. Prints what it sent."""
import os, random, socket, sys, time

port, seconds = int(sys.argv[1]), float(sys.argv[2])
rng = random.Random(1)
server = socket.socket()
server.setsockopt(socket.SOL_SOCKET, socket.SO_REUSEADDR, 1)
server.bind(("127.0.0.1", port))
server.listen(1)
sent = {"random_bytes": 0, "truncated_frames": 0, "text_bytes": 0}
for phase in ("binary", "text"):
    conn, _ = server.accept()
    until = time.time() + seconds / 2
    try:
        while time.time() < until:
            if phase == "binary":
                chunk = bytearray(os.urandom(60000))
                for _ in range(50):
                    i = rng.randrange(len(chunk) - 8)
                    chunk[i:i + 8] = b"\x1a3" + os.urandom(6)
                    sent["truncated_frames"] += 1
                sent["random_bytes"] += len(chunk)
            else:
                chunk = (b"*8D40621D58C382D690C8AC2863A7" * 2000) + b"\xff\xfe"
                sent["text_bytes"] += len(chunk)
            conn.sendall(bytes(chunk))
    except (BrokenPipeError, ConnectionResetError):
        pass
    conn.close()
print(sent)
