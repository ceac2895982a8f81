"""The wire between the referee and a contestant (docs/harness.md, The referee and the
contestant): every message type, and the one encoding of each direction.

The referee (trusted: it builds the environments, records the rows, computes the
metrics) talks to a contestant worker (untrusted: it imports and calls the policy)
over one pipe. What the referee sends is pickled (the contestant trusts the referee);
what comes back is never unpickled: it is a JSON object of at most `REPLY_MAX_BYTES`,
read with the strict parser, so that a policy cannot run code in the referee through
its reply, nor make it allocate without bound.

Referee -> contestant, one tuple a message:

- ``("load", spec, action_mode_flag)``: import and check the policy; reply `Loaded`.
- ``("reset", ids)``: a new policy instance for each episode id, its ``reset()`` called;
  reply ``{"t": "ok"}``.
- ``("reset_env", ids, scenario_text, action_mode, env_kwargs, seeds)``: privileged
  policies only: as ``reset``, and a copy of each episode's environment for the policy
  to read (the verdict comes from the referee's own); reply ``{"t": "ok"}``.
- ``("act", ids, obs, states, hops)``: `obs` a float32 array per id; `states` None, or
  for a privileged policy each episode's ``get_state()`` (its copy is set to it); `hops`
  each episode's hop count so far (for error messages); reply
  ``{"t": "actions", "a": [float, ...]}``, one setting per id in order.
- ``("close",)``: the contestant exits.

Any reply may instead be ``{"t": "error", "msg": "..."}``: the policy failed (its
message, one line).
"""

from __future__ import annotations

import dataclasses
import json
import math
from typing import Any

#: Largest reply a contestant may send, bytes: a batch of a few thousand settings, or
#: a load reply, fits many times over.
REPLY_MAX_BYTES = 1 << 20

#: Most characters of an error message kept from a contestant.
MESSAGE_MAX_CHARS = 2000


class ProtocolError(Exception):
    """A reply that is not a message of this protocol."""


@dataclasses.dataclass(frozen=True)
class Loaded:
    """What the referee learns of a policy at load: its declared action mode (resolved
    with the flag), the environment arguments it declares, the seeds it lists as
    ``train_seeds``, and whether it asks for the simulator (``needs_env``)."""

    action_mode: str
    env_kwargs: dict[str, Any]
    train_seeds: tuple[int, ...]
    needs_env: bool
    #: Whether each episode gets a policy object of its own (a class, a baseline); a
    #: policy that is one object (a function, an instance) flies its episodes one after
    #: another, so that what it keeps between calls stays one episode's.
    fresh: bool = True


def load_reply(info: Loaded) -> bytes:
    return _dump({"t": "loaded", **dataclasses.asdict(info), "train_seeds": list(info.train_seeds)})


def ok_reply() -> bytes:
    return _dump({"t": "ok"})


def actions_reply(actions: list[float]) -> bytes:
    return _dump({"t": "actions", "a": actions})


def error_reply(message: str) -> bytes:
    return _dump({"t": "error", "msg": message[:MESSAGE_MAX_CHARS]})


def _dump(obj: dict[str, Any]) -> bytes:
    return json.dumps(obj, allow_nan=False).encode()


def _reject(_: str) -> Any:
    raise ValueError("NaN or Infinity")


def decode(data: bytes) -> dict[str, Any]:
    """A contestant's reply as a dict with a known ``t``; ProtocolError for anything else
    (an error reply's message is a one-line string here)."""
    if len(data) > REPLY_MAX_BYTES:
        raise ProtocolError(f"a reply of {len(data)} bytes (at most {REPLY_MAX_BYTES})")
    try:
        msg = json.loads(data.decode("utf-8"), parse_constant=_reject)
    except (UnicodeDecodeError, ValueError, RecursionError) as e:
        raise ProtocolError(f"a reply that is not JSON ({type(e).__name__})") from None
    if not isinstance(msg, dict) or msg.get("t") not in ("loaded", "ok", "actions", "error"):
        raise ProtocolError("a reply of no known type")
    if msg["t"] == "error":
        text = msg.get("msg")
        if not isinstance(text, str):
            raise ProtocolError("an error reply without a message")
        msg["msg"] = " ".join(text.split())[:MESSAGE_MAX_CHARS]
    return msg


def decode_actions(msg: dict[str, Any], count: int) -> list[float]:
    """The `count` settings of an ``actions`` reply, each a finite float."""
    a = msg.get("a")
    if msg.get("t") != "actions" or not isinstance(a, list) or len(a) != count:
        raise ProtocolError(f"an actions reply without {count} settings")
    out = []
    for v in a:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            raise ProtocolError("a setting that is not a finite number")
        out.append(float(v))
    return out


def decode_loaded(msg: dict[str, Any]) -> Loaded:
    """The `Loaded` of a ``loaded`` reply, its fields type-checked."""
    if msg.get("t") != "loaded":
        raise ProtocolError("no load reply")
    mode, kw, seeds, needs, fresh = (
        msg.get(k) for k in ("action_mode", "env_kwargs", "train_seeds", "needs_env", "fresh")
    )
    if (
        not isinstance(mode, str)
        or not isinstance(kw, dict)
        or not isinstance(seeds, list)
        or not isinstance(needs, bool)
        or not isinstance(fresh, bool)
    ):
        raise ProtocolError("a load reply with fields of the wrong type")
    for s in seeds:
        if isinstance(s, bool) or not isinstance(s, int) or s < 0:
            raise ProtocolError("a load reply whose train_seeds are not seeds")
    return Loaded(mode, kw, tuple(seeds), needs, fresh)
