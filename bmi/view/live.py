"""An evaluation MCAP file streamed live to the Foxglove app (foxglove-sdk's WebSocket
server): ``bmi view live FILE.mcap``, then open ``ws://127.0.0.1:8765`` in Foxglove.

Every message of the file is logged again on a channel with the file's own topic, schema
and encoding, at the file's log times, paced at ``speed`` times real time.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from pathlib import Path

from foxglove import Channel, Context, Schema, start_server
from mcap.exceptions import McapError
from mcap.reader import make_reader

from bmi.errors import BmiError


def replay_mcap(path: Path, context: Context, speed: float = 1.0,
                sleep: Callable[[float], None] = time.sleep) -> int:
    """Log every message of ``path`` into ``context`` in log-time order, ``speed`` times
    real time (0: as fast as possible). Returns the number of messages sent."""
    if not path.is_file():
        raise BmiError(f"{path}: MCAP file not found")
    channels: dict[int, Channel] = {}
    sent, first, started = 0, None, time.monotonic()
    try:
        with open(path, "rb") as stream:
            for schema, channel, message in make_reader(stream).iter_messages(
                    log_time_order=True):
                if channel.id not in channels:
                    channels[channel.id] = Channel(
                        channel.topic, schema=Schema(name=schema.name, encoding=schema.encoding,
                                                     data=schema.data),
                        message_encoding=channel.message_encoding, context=context)
                first = message.log_time if first is None else first
                if speed > 0:
                    due = (message.log_time - first) / 1e9 / speed
                    ahead = due - (time.monotonic() - started)
                    if ahead > 0:
                        sleep(ahead)
                channels[channel.id].log(message.data, log_time=message.log_time)
                sent += 1
    except (McapError, ValueError, OSError) as exc:
        raise BmiError(f"{path}: not a readable MCAP file ({exc})") from None
    return sent


def serve(path: Path, port: int, speed: float, loop: bool) -> None:
    """Stream ``path`` to Foxglove on ``ws://127.0.0.1:port`` (once, or over and over)."""
    context = Context()
    server = start_server(name=f"bmi: {path.name}", port=port, context=context)
    print(f"streaming {path} at {speed}x: in Foxglove, Open connection > "
          f"ws://127.0.0.1:{server.port} (Ctrl-C stops)", flush=True)
    try:
        while True:
            replay_mcap(path, context, speed)
            if not loop:
                break
    except KeyboardInterrupt:
        pass
    finally:
        server.stop()
