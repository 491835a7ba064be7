"""Run a saved controller live on a LibEMG streamer: ``python -m ctxnet.online.live``.

::

    python -m ctxnet.online.live --controller outputs/my_controller --streamer myo_streamer
    python -m ctxnet.online.live --controller DIR --streamer delsys_streamer \\
        --streamer-args '{"num_channels": 8}' --udp 12346

The streamer is started through LibEMG (``libemg.streamers.<name>(**args)``, which returns
the streamer process and its shared-memory items); ``--shared-memory emg:1000x8`` instead
attaches to the memory of a streamer another program already runs. The controller
(:meth:`ctxnet.online.Controller.load`) is fed every new sample (:mod:`.libemg_source`)
and each event is printed as one JSON line and, with ``--udp PORT``, sent as JSON over UDP
to 127.0.0.1 (as LibEMG's own online classifier sends its decisions), for a virtual hand
or a prosthesis bridge. Once its first poll is done it says so on stderr (``... attached
to 'emg' ...; streaming``): every sample written after that line is processed. Needs
``pip install ctxnet[libemg]``.
"""

from __future__ import annotations

import argparse
import itertools
import json
import socket
import sys

from ctxnet.online.controller import Controller
from ctxnet.online.events import KINDS
from ctxnet.online.libemg_source import LibEMGSource, feed
from ctxnet.online.serialize import ControllerFileError

UDP_HOST = "127.0.0.1"


def parse_shared_memory(text: str):
    """``tag:rowsxcols`` -> LibEMG shared-memory items (the data and its counter)."""
    import multiprocessing

    import numpy as np

    try:
        tag, shape = text.split(":")
        rows, cols = (int(v) for v in shape.lower().split("x"))
    except ValueError:
        raise SystemExit(f"--shared-memory {text!r}: expected TAG:ROWSxCOLS, e.g. "
                         "emg:1000x8") from None
    lock = multiprocessing.Lock()  # another program's lock cannot be shared: reads may tear
    return [[tag, (rows, cols), np.double, lock], [f"{tag}_count", (1, 1), np.int32, lock]]


def open_handler(args):
    """The LibEMG OnlineDataHandler (and the streamer process, if started here)."""
    try:
        from libemg import streamers
        from libemg.data_handler import OnlineDataHandler
    except ImportError:
        raise SystemExit("ctxnet.online.live needs LibEMG: pip install 'ctxnet[libemg]'"
                         ) from None
    process = None
    if args.shared_memory:
        items = parse_shared_memory(args.shared_memory)
    else:
        start = getattr(streamers, args.streamer, None)
        if start is None:
            names = sorted(n for n in dir(streamers) if n.endswith("_streamer"))
            raise SystemExit(f"--streamer {args.streamer!r}: LibEMG has no such streamer; "
                             f"choose from {names}")
        process, items = start(**json.loads(args.streamer_args))
    return OnlineDataHandler(items), process


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", required=True, help="folder written by Controller.save")
    source = parser.add_mutually_exclusive_group(required=True)
    source.add_argument("--streamer", help="a libemg.streamers function, e.g. myo_streamer")
    source.add_argument("--shared-memory", help="attach to TAG:ROWSxCOLS, e.g. emg:1000x8")
    parser.add_argument("--streamer-args", default="{}", help="JSON keyword arguments")
    parser.add_argument("--modality", default="emg")
    parser.add_argument("--poll-ms", type=float, default=10.0)
    parser.add_argument("--duration-s", type=float, default=None, help="default: until Ctrl-C")
    parser.add_argument("--from-start", action="store_true",
                        help="also process the samples already in the buffer")
    parser.add_argument("--udp", type=int, default=None, help="also send events to this port")
    parser.add_argument("--kinds", default="decision,box_opened,box_closed,rejected,vetoed",
                        help="event kinds to report (comma-separated; 'all' for every kind)")
    args = parser.parse_args(argv)
    kinds = None if args.kinds == "all" else set(args.kinds.split(","))
    if kinds is not None and kinds - set(KINDS):
        # A misspelt kind would filter out every event: nothing sent, and no error.
        parser.error(f"--kinds: unknown event kind(s) {sorted(kinds - set(KINDS))}; choose "
                     f"from {', '.join(KINDS)} or 'all'")
    try:
        json.loads(args.streamer_args)
    except json.JSONDecodeError as exc:
        parser.error(f"--streamer-args {args.streamer_args!r} is not JSON ({exc})")
    try:
        controller = Controller.load(args.controller)
    except ControllerFileError as exc:
        parser.exit(2, f"{parser.prog}: error: {exc}\n")
    handler, process = open_handler(args)
    udp = socket.socket(socket.AF_INET, socket.SOCK_DGRAM) if args.udp else None
    try:
        src = LibEMGSource(handler, args.modality, from_start=args.from_start)
        # The first poll fixes where the stream starts (every later poll lines up with it);
        # the line on stderr tells a caller that samples written from now on are all taken.
        first = src.poll()
        print(f"{parser.prog}: attached to {args.modality!r} ({src.samples_read} sample(s) "
              "taken from the buffer); streaming", file=sys.stderr, flush=True)
        events = itertools.chain(controller.process(first) if first.shape[0] else (),
                                 feed(controller, src, interval_s=args.poll_ms / 1000.0,
                                      duration_s=args.duration_s))
        for event in events:
            if kinds is None or event.kind in kinds:
                line = json.dumps(event.to_dict())
                print(line, flush=True)
                if udp is not None:
                    udp.sendto(line.encode(), (UDP_HOST, args.udp))
    except KeyboardInterrupt:
        pass
    finally:
        if process is not None and hasattr(process, "signal"):
            process.signal.set()  # LibEMG streamers stop on their signal event
    return 0


if __name__ == "__main__":
    sys.exit(main())
