"""The scanner emulator's transports: TCP (loopback by default) and a pseudo-terminal that
pyserial opens like a serial port, plus fault injection for tests.

Like a real host port it speaks one dialect (CoLa-B by default) and stays silent to frames
of the other one. A connection subscribed to LFErec (`sEN LFErec 1`, see device.py) gets
`sSN LFErec` telegrams from a second thread: at once when a result may have changed and
every `event_interval_s` (a real device reports at its evaluation rate). Answers and events
share one writer lock per connection, and an event record is built and written under it,
so frames never interleave and a record written after an answer reflects the state the
answer left. Events are skipped, not queued, while the peer does not read (a full socket
or pty buffer), as a serial line would lose them. `start_schedule` changes results at
given times (`fieldc emulate --infringe`, infringe.py).

Faults are one-shot and count the frames received since the start, across connections:
drop the connection instead of answering frame N+1, corrupt the answer to frame N, delay
the answer to frame N, answer in the wrong dialect, refuse writes of some variables with
sFA 0x0A.

    with Emulator(EmulatedScanner(MODELS["LMS151"])) as emu:
        host, port = emu.start_tcp()          # socket://127.0.0.1:<port>
        path = emu.start_pty()                # /dev/pts/N
"""

from __future__ import annotations

import fcntl
import os
import select
import socket
import socketserver
import struct
import termios
import threading
import time
import tty
from collections.abc import Callable
from dataclasses import dataclass

from fieldc.sick.cola import FrameError, FrameSplitter, Telegram, parse_payload
from fieldc.sick.device import EmulatedScanner, Session
from fieldc.sick.lferec import RESULT_NAMES

POLL_S = 0.1  # how often the serving threads look at the stop flag
EVENT_INTERVAL_S = 0.2  # a subscribed connection gets an LFErec record at least this often
PTY_BACKLOG = 2048  # unread bytes on a pty beyond which events are skipped (nobody reads)


@dataclass(frozen=True)
class Faults:
    drop_after: int | None = None  # close the connection on frame drop_after + 1
    corrupt_answer: int | None = None  # flip the checksum of the answer to frame N
    delay_answer: tuple[int, float] | None = None  # (frame N, seconds) before its answer
    wrong_dialect: bool = False  # answer every request in the other dialect


def parse_faults(specs: tuple[str, ...] | list[str]) -> tuple[Faults, frozenset[str]]:
    """Faults from specs like 'drop-after=5', 'corrupt=3', 'delay=4:2.5', 'wrong-dialect',
    'deny-write=field002'. Returns the Faults and the set of write-denied variables."""
    kw: dict = {}
    deny: set[str] = set()
    for spec in specs:
        key, _, value = spec.partition("=")
        try:
            if key == "drop-after":
                kw["drop_after"] = int(value)
            elif key == "corrupt":
                kw["corrupt_answer"] = int(value)
            elif key == "delay":
                n, _, s = value.partition(":")
                kw["delay_answer"] = (int(n), float(s))
            elif key == "wrong-dialect" and not value:
                kw["wrong_dialect"] = True
            elif key == "deny-write" and value:
                deny.add(value)
            else:
                raise ValueError
        except ValueError:
            raise ValueError(
                f"bad fault {spec!r}: expected drop-after=N, corrupt=N, delay=N:SECONDS, "
                "wrong-dialect or deny-write=fieldNNN"
            ) from None
    return Faults(**kw), frozenset(deny)


class Emulator:
    """Serves an EmulatedScanner over TCP and/or a pty until stop()."""

    def __init__(
        self,
        scanner: EmulatedScanner,
        dialect: str = "b",
        faults: Faults = Faults(),
        log: Callable[[str], None] | None = None,
        event_interval_s: float = EVENT_INTERVAL_S,
    ):
        self.scanner = scanner
        self.dialect = dialect
        self.faults = faults
        self.log = log or (lambda _msg: None)
        self.event_interval_s = event_interval_s
        self.frames_received = 0
        self.events_sent = 0  # sSN telegrams written by the event threads, all connections
        self._sent = threading.Condition()
        self._spent: set[str] = set()
        self._count_lock = threading.Lock()
        self._stop = threading.Event()
        self._threads: list[threading.Thread] = []
        self._tcp: socketserver.ThreadingTCPServer | None = None
        self._pty_fds: tuple[int, int] | None = None

    # --- lifecycle -----------------------------------------------------------------------

    def start_tcp(self, host: str = "127.0.0.1", port: int = 0) -> tuple[str, int]:
        emulator = self

        class Handler(socketserver.BaseRequestHandler):
            def handle(self) -> None:
                emulator._serve_socket(self.request, self.client_address)

        class Server(socketserver.ThreadingTCPServer):
            allow_reuse_address = True
            daemon_threads = False  # server_close() joins the handlers (they poll _stop)

        self._tcp = Server((host, port), Handler)
        thread = threading.Thread(
            target=self._tcp.serve_forever, kwargs={"poll_interval": POLL_S}, daemon=True
        )
        thread.start()
        self._threads.append(thread)
        bound = self._tcp.server_address
        return str(bound[0]), int(bound[1])

    def start_pty(self) -> str:
        master, slave = os.openpty()
        tty.setraw(slave)
        self._pty_fds = (master, slave)
        thread = threading.Thread(target=self._serve_pty, args=(master, slave), daemon=True)
        thread.start()
        self._threads.append(thread)
        return os.ttyname(slave)

    def start_schedule(self, steps: list[tuple[float, str, int]]) -> None:
        """Set the results of `steps` (seconds from now, variable, result; in time order,
        see infringe.schedule) from a thread, each at its time, until stop()."""
        if not steps:
            return
        t0 = time.monotonic()

        def run() -> None:
            for at_s, variable, result in steps:
                if self._stop.wait(max(0.0, t0 + at_s - time.monotonic())):
                    return
                self.scanner.set_result(variable, result)
                self.log(f"{variable}: result {result} ({RESULT_NAMES.get(result, 'unknown')})")

        thread = threading.Thread(target=run, name="fieldc-emulate-schedule", daemon=True)
        thread.start()
        self._threads.append(thread)

    def stop(self) -> None:
        self._stop.set()
        if self._tcp is not None:
            self._tcp.shutdown()
            self._tcp.server_close()  # joins the handler threads
            self._tcp = None
        for thread in self._threads:
            thread.join(timeout=5)
        if self._pty_fds is not None:
            for fd in self._pty_fds:
                os.close(fd)
            self._pty_fds = None

    def __enter__(self) -> Emulator:
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def interrupt(self) -> None:
        """Make wait() return (safe from a signal handler); stop() still has to run."""
        self._stop.set()

    def wait(self) -> None:
        """Block until stop() (Ctrl-C in the foreground command)."""
        while not self._stop.wait(0.5):
            pass

    def wait_events_sent(self, count: int, timeout_s: float) -> bool:
        """Block until the event threads have written `count` sSN telegrams in all (tests:
        the bytes are on their way when it returns True)."""
        with self._sent:
            return self._sent.wait_for(lambda: self.events_sent >= count, timeout_s)

    # --- serving ---------------------------------------------------------------------------

    def _serve_socket(self, conn: socket.socket, peer: tuple) -> None:
        """One TCP connection; `peer` is the address accept() returned (a connection reset
        at once has no peer name any more: getpeername() would raise)."""
        self.log(f"connection from {peer[0]}")
        try:
            conn.settimeout(POLL_S)
            conn.setsockopt(socket.IPPROTO_TCP, socket.TCP_NODELAY, 1)  # answers are small
        except OSError:
            conn.close()  # reset before the first byte: nothing to answer
            return

        def read() -> bytes | None:
            try:
                return conn.recv(65536) or None
            except TimeoutError:
                return b""
            except OSError:
                return None

        def writable() -> bool:
            return bool(select.select([], [conn], [], 0)[1])

        try:
            self._serve(read, conn.sendall, writable, can_drop=True)
        finally:
            conn.close()

    def _serve_pty(self, master: int, slave: int) -> None:
        def read() -> bytes | None:
            ready, _, _ = select.select([master], [], [], POLL_S)
            if not ready:
                return b""
            try:
                return os.read(master, 65536)
            except OSError:
                return None

        def writable() -> bool:
            # a pty has no peer to lose: a backlog on our side of it means nobody reads
            try:
                unread = struct.unpack("i", fcntl.ioctl(slave, termios.FIONREAD, b"\0" * 4))[0]
            except OSError:
                return False
            return unread < PTY_BACKLOG and bool(select.select([], [master], [], 0)[1])

        def write(data: bytes) -> None:
            while data:  # never blocks for good: nobody may be reading the other end
                if self._stop.is_set():
                    return
                if select.select([], [master], [], POLL_S)[1]:
                    data = data[os.write(master, data) :]

        # a pty cannot hang up: after a dropped "connection" a fresh session starts
        while (
            not self._stop.is_set()
            and self._serve(read, write, writable, can_drop=False) == "dropped"
        ):
            pass

    def _one_shot(self, name: str, frame_no: int, at: int | None) -> bool:
        if at is None or name in self._spent or frame_no != at:
            return False
        self._spent.add(name)
        return True

    def _serve(self, read: Callable, write: Callable, writable: Callable, can_drop: bool) -> str:
        """Answer frames until the peer closes ("closed"), a drop fault ("dropped") or
        stop() ("stopped"); events go out from a second thread meanwhile."""
        session = Session()
        f = self.faults
        out = self.dialect if not f.wrong_dialect else ("a" if self.dialect == "b" else "b")
        send_lock = threading.Lock()  # the one writer lock of this connection
        done = threading.Event()
        events = threading.Thread(
            target=self._send_events,
            args=(session, out, send_lock, write, writable, done),
            daemon=True,
        )
        events.start()
        try:
            return self._answer(read, write, session, out, send_lock, can_drop)
        finally:
            done.set()
            events.join()

    def _answer(
        self,
        read: Callable,
        write: Callable,
        session: Session,
        out: str,
        send_lock: threading.Lock,
        can_drop: bool,
    ) -> str:
        splitter = FrameSplitter(self.dialect)
        f = self.faults
        while not self._stop.is_set():
            data = read()
            if data is None:
                return "closed"
            splitter.feed(data)
            while True:
                try:
                    payload = splitter.take()
                except FrameError:
                    continue  # not a frame of our dialect: a device stays silent
                if payload is None:
                    break
                try:
                    request = parse_payload(payload, self.dialect)
                except FrameError:
                    continue
                with self._count_lock:
                    self.frames_received += 1
                    n = self.frames_received
                drop_at = None if f.drop_after is None else f.drop_after + 1
                if self._one_shot("drop", n, drop_at):
                    self.log(f"fault: dropping the connection at frame {n} ({request.label})")
                    if not can_drop:
                        time.sleep(POLL_S)
                    return "dropped"
                with send_lock:
                    answers = self.scanner.handle(request, session, out)
                    data_out = b"".join(a.frame() for a in answers)
                    if self._one_shot("corrupt", n, f.corrupt_answer):
                        data_out = _corrupt(data_out, answers[0], out)
                    delay = f.delay_answer
                    if delay is not None and self._one_shot("delay", n, delay[0]):
                        if self._stop.wait(delay[1]):
                            return "stopped"
                    try:
                        write(data_out)
                    except OSError:
                        return "closed"
        return "stopped"

    def _send_events(
        self,
        session: Session,
        dialect: str,
        send_lock: threading.Lock,
        write: Callable,
        writable: Callable,
        done: threading.Event,
    ) -> None:
        """The event thread of one connection: the subscribed records whenever the
        scanner's generation moves and every event_interval_s, until `done`."""
        seen = self.scanner.generation
        due = time.monotonic() + self.event_interval_s
        while not (done.is_set() or self._stop.is_set()):
            wait = min(POLL_S, max(0.0, due - time.monotonic()))
            generation = self.scanner.wait_change(seen, wait)
            if generation == seen and time.monotonic() < due:
                continue
            seen, due = generation, time.monotonic() + self.event_interval_s
            with send_lock:  # built and written in one go: nothing overtakes the record
                if done.is_set() or not session.events or not writable():
                    continue
                telegrams = self.scanner.events(session, dialect)
                try:
                    write(b"".join(t.frame() for t in telegrams))
                except OSError:
                    return  # the answering thread sees the closed connection too
            with self._sent:
                self.events_sent += len(telegrams)
                self._sent.notify_all()


def _corrupt(data: bytes, first: Telegram, dialect: str) -> bytes:
    """The frames with the first one's checksum (CoLa-B) or first payload byte (CoLa-A) broken."""
    if dialect == "b":
        end = 8 + len(first.payload())
        return data[:end] + bytes([data[end] ^ 0xFF]) + data[end + 1 :]
    return data[:1] + b"\x02" + data[2:]
