"""The pipe between the harness and a tuner process: framed messages over a socket pair.

A message is a JSON header and a list of binary parts. The two directions are not alike:

* harness -> tuner: the parts are pickles (the tuner process trusts the harness). Objects that
  many messages share (a task's :class:`~ffgym.record.Reference` and the nominal model) are sent
  once and referenced by key afterwards (:class:`Sender`, :class:`Receiver`), so a measurement's
  reference *is* the view's reference in the tuner process as it is in the harness; read-only
  arrays arrive read-only.
* tuner -> harness: the parts are ``.npy`` arrays read with ``allow_pickle=False`` and the
  header is JSON: the harness never unpickles anything a tuner wrote (a pickle can run code).

The harness reads with a deadline and a liveness check (:func:`recv`), so a tuner process that
hangs, sends half a message or dies is noticed.
"""

from __future__ import annotations

import io
import json
import pickle
import socket
import struct
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import fields, is_dataclass
from typing import Any

import numpy as np

from ffgym.nominal import NominalModel
from ffgym.record import Reference
from ffgym.tuning import Tuner

#: the largest message either side accepts (a long task's signals are tens of MB)
MAX_MESSAGE = 1 << 31
_LEN = struct.Struct(">Q")
_POLL_S = 0.2  # how often a waiting harness checks that the tuner process is alive


class Timeout(Exception):
    """The other side did not answer before the deadline."""


class Closed(Exception):
    """The other side closed the pipe or died."""


class Malformed(Exception):
    """A message that is not what the protocol says."""


#: the fields of a FeedforwardSignals, in the order they cross the pipe
SIGNALS = ("q_c", "v_ff", "tau_ff")


def declared_keys() -> tuple[str, ...]:
    """The tuner's declared class attributes (the contract's: name, parametrization,
    needs_parametrization, train_runs, ...): the plain-data attributes of :class:`Tuner`."""
    return tuple(
        k
        for k, v in vars(Tuner).items()
        if not k.startswith("_") and (v is None or isinstance(v, (str, bool, int, tuple)))
    )


# --------------------------------------------------------------------------- framing


def send(sock: socket.socket, header: dict[str, Any], parts: Sequence[bytes] = ()) -> None:
    head = json.dumps(header).encode()
    chunks = [_LEN.pack(len(head)), head]
    for p in parts:
        chunks += [_LEN.pack(len(p)), p]
    body = b"".join(chunks)
    sock.sendall(_LEN.pack(len(body)) + body)


def _recv_exact(
    sock: socket.socket, n: int, deadline: float | None, alive: Callable[[], bool] | None
) -> bytes:
    buf = bytearray(n)
    view = memoryview(buf)
    got = 0
    while got < n:
        if deadline is not None:
            left = deadline - time.monotonic()
            if left <= 0:
                raise Timeout
            sock.settimeout(min(left, _POLL_S))
        else:
            sock.settimeout(None if alive is None else _POLL_S)
        try:
            k = sock.recv_into(view[got:], n - got)
        except TimeoutError:
            if alive is not None and not alive():
                raise Closed from None
            continue
        except OSError:
            raise Closed from None
        if k == 0:
            raise Closed
        got += k
    return bytes(buf)


def recv(
    sock: socket.socket,
    deadline: float | None = None,
    alive: Callable[[], bool] | None = None,
) -> tuple[dict[str, Any], list[bytes]]:
    """One message: (header, parts). ``deadline`` (``time.monotonic()``): :class:`Timeout`
    after it; ``alive``: polled while waiting, :class:`Closed` once it says False."""
    (n,) = _LEN.unpack(_recv_exact(sock, _LEN.size, deadline, alive))
    if n > MAX_MESSAGE:
        raise Malformed(f"a message of {n} bytes (more than {MAX_MESSAGE})")
    body = _recv_exact(sock, n, deadline, alive)
    parts: list[bytes] = []
    pos = 0
    while pos < n:
        if pos + _LEN.size > n:
            raise Malformed("a truncated part")
        (k,) = _LEN.unpack_from(body, pos)
        pos += _LEN.size
        if pos + k > n:
            raise Malformed("a truncated part")
        parts.append(body[pos : pos + k])
        pos += k
    if not parts:
        raise Malformed("no header")
    try:
        header = json.loads(parts[0])
    except (UnicodeDecodeError, json.JSONDecodeError):
        raise Malformed("a header that is not JSON") from None
    if not isinstance(header, dict):
        raise Malformed("a header that is not a JSON object")
    return header, parts[1:]


# ------------------------------------------------------------- arrays (tuner -> harness)


def array_bytes(a: np.ndarray) -> bytes:
    buf = io.BytesIO()
    np.lib.format.write_array(buf, np.asarray(a), allow_pickle=False)
    return buf.getvalue()


def bytes_array(b: bytes) -> np.ndarray:
    """An array of a ``.npy`` part; never unpickles (object arrays are refused)."""
    try:
        return np.lib.format.read_array(io.BytesIO(b), allow_pickle=False)
    except (ValueError, OSError, EOFError) as e:
        raise Malformed(f"a part that is not an array ({e})") from None


# ------------------------------------------------------------ pickles (harness -> tuner)

SHARED = (Reference, NominalModel)


def _readonly(a: np.ndarray) -> np.ndarray:
    a.setflags(write=False)
    return a


def _shared_in(obj: Any, depth: int = 3) -> Iterator[Any]:
    """The shared objects among ``obj``'s fields (dataclasses, plain objects, dicts)."""
    if isinstance(obj, SHARED):
        yield obj
        return
    if depth == 0:
        return
    if isinstance(obj, dict):
        values: list[Any] = list(obj.values())
    elif isinstance(obj, (list, tuple)):
        values = list(obj)
    elif is_dataclass(obj) and not isinstance(obj, type):
        values = [getattr(obj, f.name) for f in fields(obj)]
    elif type(obj).__module__.startswith("ffgym.") and hasattr(obj, "__dict__"):
        values = list(vars(obj).values())
    else:
        return
    for v in values:
        yield from _shared_in(v, depth - 1)


class _Pickler(pickle.Pickler):
    def __init__(self, f: io.BytesIO, table: dict[int, str]) -> None:
        super().__init__(f, protocol=pickle.HIGHEST_PROTOCOL)
        self.table = table

    def persistent_id(self, obj: Any) -> str | None:
        return self.table.get(id(obj)) if isinstance(obj, SHARED) else None

    def reducer_override(self, obj: Any) -> Any:
        if isinstance(obj, np.ndarray) and not obj.flags.writeable:
            return _readonly, (obj.copy(),)
        return NotImplemented


class Sender:
    """Pickles for the tuner process, each shared object sent once (then by key)."""

    def __init__(self) -> None:
        self._table: dict[int, str] = {}
        self._keep: list[Any] = []  # the ids of the table stay valid

    def _dumps(self, obj: Any) -> bytes:
        f = io.BytesIO()
        _Pickler(f, self._table).dump(obj)
        return f.getvalue()

    def parts(self, obj: Any) -> list[bytes]:
        """[definitions of the shared objects not sent before, the pickle of ``obj``]."""
        new = {}
        for o in _shared_in(obj):
            if id(o) not in self._table and id(o) not in new:
                new[id(o)] = o
        defs = {f"s{len(self._keep) + i}": o for i, o in enumerate(new.values())}
        blob = self._dumps(defs)
        for key, o in defs.items():
            self._table[id(o)] = key
            self._keep.append(o)
        return [blob, self._dumps(obj)]


class _Unpickler(pickle.Unpickler):
    def __init__(self, f: io.BytesIO, table: dict[str, Any]) -> None:
        super().__init__(f)
        self.table = table

    def persistent_load(self, pid: Any) -> Any:
        return self.table[pid]


class Receiver:
    """The tuner process's side of :class:`Sender`."""

    def __init__(self) -> None:
        self._table: dict[str, Any] = {}

    def load(self, parts: list[bytes]) -> Any:
        defs, blob = parts
        self._table.update(_Unpickler(io.BytesIO(defs), self._table).load())
        return _Unpickler(io.BytesIO(blob), self._table).load()
