"""LibEMG streamers as the controller's input, and features identical on numpy 1.26 and 2.x.

The streaming test needs LibEMG (``make test-libemg`` runs this file in its own virtual
environment with numpy 1.26, which LibEMG pins); the adapter's own logic and the feature
digest are tested in every environment.
"""

from __future__ import annotations

import hashlib
import multiprocessing
import time
import warnings

import numpy as np
import pytest

from ctxnet.data import ContractionIntensity
from ctxnet.features import DWTFeatures, TimeDomainFeatures
from ctxnet.online import Controller
from ctxnet.online.libemg_source import LibEMGSource, SamplesLost
from tests.test_online_fixtures import keys

# sha256 of the float64 bytes of DWT and TD features of a fixed batch, computed on numpy 2.x;
# the numpy 1.26 environment of `make test-libemg` must give the very same bytes.
FEATURE_DIGEST = "ccb8e5a85c34ccf1a7a27618ae48622fdb5134e375dd230ba9b3f794b44e60ee"


class FakeHandler:
    """A LibEMG-like handler: a newest-first buffer and a running count."""

    def __init__(self, n_channels=3, size=10):
        self.buffer = np.zeros((size, n_channels))
        self.count = 0

    def write(self, rows):
        self.write_buffer(rows)
        self.count += rows.shape[0]

    def write_buffer(self, rows):
        """The streamer's first write alone (LibEMG's streamers then update the counter)."""
        self.buffer = np.vstack([rows[::-1], self.buffer])[: self.buffer.shape[0]]

    def get_data(self, N=0, filter=True):
        assert filter is False  # the controller filters itself
        return {"emg": self.buffer.copy()}, {"emg": np.array([[self.count]], dtype=np.int32)}


def test_source_passes_new_rows_oldest_first_and_warns_when_behind():
    handler = FakeHandler()
    source = LibEMGSource(handler)
    handler.write(np.arange(12.0).reshape(4, 3))
    assert source.poll().shape == (0, 3)  # a live source starts with what comes next
    rows = np.arange(100.0, 121.0).reshape(7, 3)
    handler.write(rows[:3])
    handler.write(rows[3:])
    assert np.array_equal(source.poll(), rows)
    assert source.poll().shape == (0, 3)
    big = np.arange(300.0, 336.0).reshape(12, 3)  # 12 rows into a buffer of 10
    handler.write(big)
    with pytest.warns(SamplesLost, match="2 samples lost"):
        got = source.poll()
    assert np.array_equal(got, big[2:]) and source.samples_lost == 2
    start = LibEMGSource(handler, from_start=True)  # 23 written, the buffer holds the last 10
    with pytest.warns(SamplesLost, match="13 samples lost"):
        assert np.array_equal(start.poll(), handler.buffer[::-1])
    with pytest.raises(KeyError, match="no modality 'imu'"):
        LibEMGSource(handler, "imu").poll()


def test_source_lines_the_buffer_up_when_buffer_and_counter_disagree():
    """A poll between the streamer's two writes sees the buffer and its counter out of step."""
    rng = np.random.default_rng(3)
    handler = FakeHandler(size=50)
    source = LibEMGSource(handler)
    source.poll()
    blocks = [rng.normal(size=(5, 3)) for _ in range(4)]
    handler.write(blocks[0])
    handler.write_buffer(blocks[1])  # the buffer holds block 1, the counter does not yet
    got = [source.poll()]
    handler.count += 5
    got.append(source.poll())  # counted now, already passed on
    handler.count += 5  # the counter counts block 2 before the buffer holds it
    got.append(source.poll())
    handler.write_buffer(blocks[2])
    handler.write(blocks[3])
    got.append(source.poll())
    assert [g.shape[0] for g in got] == [10, 0, 0, 10]
    assert np.array_equal(np.concatenate(got), np.concatenate(blocks))
    assert source.samples_read == 20 and source.samples_lost == 0


class TearingHandler(FakeHandler):
    """LibEMG's order inside ``get_data`` (buffer, then counter) with the streamer's next
    block written in between, on a zero-filled buffer: the counter always one block ahead."""

    def __init__(self, blocks, **kwargs):
        super().__init__(**kwargs)
        self.blocks = list(blocks)

    def get_data(self, N=0, filter=True):
        buffer = self.buffer.copy()
        if self.blocks:
            self.write(self.blocks.pop(0))
        return {"emg": buffer}, {"emg": np.array([[self.count]], dtype=np.int32)}


def test_a_block_written_inside_get_data_is_neither_lost_nor_doubled():
    rng = np.random.default_rng(5)
    blocks = [rng.normal(size=(4, 3)) for _ in range(8)]
    handler = TearingHandler(blocks, size=40)
    source = LibEMGSource(handler, from_start=True)
    got = np.concatenate([source.poll() for _ in range(12)])
    assert np.array_equal(got, np.concatenate(blocks))  # no zeros of the empty buffer


def test_a_flat_buffer_trusts_the_counter():
    handler = FakeHandler(size=50)  # zeros line up at every shift: the counter decides
    source = LibEMGSource(handler)
    source.poll()
    handler.write(np.zeros((7, 3)))
    assert source.poll().shape == (7, 3)


def test_features_are_bit_identical_across_numpy_versions():
    rng = np.random.default_rng(20261218)
    windows = rng.normal(0.0, 1.0, (16, 500, 8)).cumsum(axis=1) * 1e-3
    dwt = DWTFeatures().fit(windows).transform(windows)
    td = TimeDomainFeatures().fit(windows).transform(windows)
    digest = hashlib.sha256(np.ascontiguousarray(np.hstack([dwt, td]), "<f8").tobytes())
    assert digest.hexdigest() == FEATURE_DIGEST, f"numpy {np.__version__}"


# -- the real LibEMG, a child process streaming into its shared memory ---------------------
BUFFER = 4000  # shorter than the stream: the adapter must keep up
BLOCK = 20  # samples per write, at the recording's sampling rate


def write_stream(signal, items, fs, done, start=None):
    """Child: LibEMG-style shared memory, written block by block in real time, newest first."""
    from libemg.shared_memory_manager import SharedMemoryManager

    smm = SharedMemoryManager()
    for item in items:
        smm.create_variable(*item)
    if start is not None:
        start.wait(60)
    tick = time.monotonic()
    for k, lo in enumerate(range(0, signal.shape[0], BLOCK)):
        block = signal[lo:lo + BLOCK]
        smm.modify_variable("emg", lambda x, b=block: np.vstack((np.flip(b, 0), x))[:x.shape[0]])
        smm.modify_variable("emg_count", lambda x, n=block.shape[0]: x + n)
        time.sleep(max(0.0, tick + (k + 1) * BLOCK / fs - time.monotonic()))
    done.wait(30)
    smm.cleanup()


def real_stream(root):
    rest, _, _ = ContractionIntensity(root=root, subjects=["S1"], classes=[1],
                                      forces=["Medium"]).recordings()
    recs, labels, names = ContractionIntensity(root=root, subjects=["S1"],
                                               classes=[2, 3, 4, 5, 6, 7]).recordings()
    calibration = rest[0].signal
    wanted = next(r for r in recs if r.trial == "1" and r.force == "Hard").signal
    stream = np.concatenate([rest[1].signal[:2000], wanted[:2500], rest[1].signal[2000:3000]])
    return recs, labels, names, calibration, stream


def fitted_controller(root, calibration, folder):
    """A controller of S1 (nb, DWT features; repetition 1 held out), saved to ``folder``."""
    from ctxnet.data import window_recordings
    from ctxnet.recognizers import ContextRecognizer
    from tests.test_online_fixtures import structure

    recs, labels, names, _, _ = real_stream(root)
    train = [(r, y) for r, y in zip(recs, labels, strict=True) if r.trial != "1"]
    windows = window_recordings([r for r, _ in train], [y for _, y in train], names, 500, None)
    features = DWTFeatures().fit(windows.X)
    recognizer = ContextRecognizer(structure(), "nb", binding="random", random_state=0)
    recognizer.fit(features.transform(windows.X), windows.y)
    return Controller(recognizer, features, fs=1000.0).calibrate(calibration).save(folder / "ctl")


def test_libemg_shared_memory_feeds_the_controller_without_loss(contraction_root, tmp_path):
    pytest.importorskip("libemg", reason="LibEMG is an extra: make test-libemg installs it")
    from libemg.data_handler import OnlineDataHandler

    _, _, _, calibration, stream = real_stream(contraction_root)
    fitted_controller(contraction_root, calibration, tmp_path)

    context = multiprocessing.get_context("spawn")
    lock, done, go = context.Lock(), context.Event(), context.Event()
    items = [["emg", (BUFFER, stream.shape[1]), np.double, lock],
             ["emg_count", (1, 1), np.int32, lock]]
    child = context.Process(target=write_stream, args=(stream, items, 1000.0, done, go))
    child.start()
    try:
        handler = OnlineDataHandler(items)
        source = LibEMGSource(handler, from_start=True)
        live = Controller.load(tmp_path / "ctl")
        # the first poll has no earlier buffer to line up with: it must come before the
        # stream starts; every later poll lines up by content, however the writes interleave
        chunks, events = [source.poll()], []
        go.set()
        deadline = time.monotonic() + 60
        with warnings.catch_warnings():
            warnings.simplefilter("error", SamplesLost)  # no sample may be lost
            while source.samples_read < stream.shape[0] and time.monotonic() < deadline:
                rows = source.poll()
                chunks.append(rows)
                events += live.process(rows) if rows.shape[0] else []
                time.sleep(0.01)
    finally:
        done.set()
        child.join(30)
    received = np.concatenate(chunks)
    assert received.shape == stream.shape and np.array_equal(received, stream)
    direct = Controller.load(tmp_path / "ctl").process(stream)
    assert any(e.kind == "decision" for e in direct)
    assert keys(events) == keys(direct)


def test_live_command_sends_the_controllers_events_over_udp(contraction_root, tmp_path):
    pytest.importorskip("libemg", reason="LibEMG is an extra: make test-libemg installs it")
    import json
    import socket
    import subprocess
    import sys

    from tests.conftest import REPO

    _, _, _, calibration, stream = real_stream(contraction_root)
    ctl_dir = fitted_controller(contraction_root, calibration, tmp_path)
    listener = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    listener.bind(("127.0.0.1", 0))
    listener.settimeout(1.0)
    port = listener.getsockname()[1]
    context = multiprocessing.get_context("spawn")
    lock, done, go = context.Lock(), context.Event(), context.Event()
    size = stream.shape[0] + 100  # the live command may attach late: keep every sample
    items = [["emg", (size, stream.shape[1]), np.double, lock],
             ["emg_count", (1, 1), np.int32, lock]]
    child = context.Process(target=write_stream, args=(stream, items, 1000.0, done, go))
    child.start()
    live = subprocess.Popen(
        [sys.executable, "-m", "ctxnet.online.live", "--controller", str(ctl_dir),
         "--shared-memory", f"emg:{size}x{stream.shape[1]}", "--from-start", "--udp", str(port),
         "--duration-s", "10", "--kinds", "all"], cwd=REPO, stdout=subprocess.PIPE,
        stderr=subprocess.PIPE, text=True)
    for line in iter(live.stderr.readline, ""):  # its first poll done: start the stream
        if "attached to 'emg'" in line:
            break
    go.set()
    received = []
    try:
        while live.poll() is None:
            try:
                received.append(json.loads(listener.recv(65536)))
            except TimeoutError:
                pass
        out, err = live.communicate(timeout=30)
    finally:
        done.set()
        child.join(30)
    assert live.returncode == 0, err[-2000:]
    printed = [json.loads(line) for line in out.splitlines() if line.startswith("{")]
    direct = [e.to_dict() for e in Controller.load(ctl_dir).process(stream)]
    fields = ("kind", "sample", "start", "stop", "state", "box", "predicted_class", "movement")
    assert any(e["kind"] == "decision" for e in direct)
    for got in (received, printed):
        assert [tuple(e[f] for f in fields) for e in got] == [tuple(e[f] for f in fields)
                                                            for e in direct]


def test_live_command_names_a_bad_controller_folder(tmp_path):
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "ctxnet.online.live", "--controller",
                           str(tmp_path / "none"), "--streamer", "myo_streamer"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert f"{tmp_path / 'none' / 'controller.json'}: missing" in proc.stderr


def test_live_command_refuses_an_unknown_event_kind(tmp_path):
    """A misspelt --kinds used to filter out every event: nothing printed, nothing sent."""
    import subprocess
    import sys

    proc = subprocess.run([sys.executable, "-m", "ctxnet.online.live", "--controller",
                           str(tmp_path / "none"), "--streamer", "myo_streamer",
                           "--kinds", "decisions,box_opened"],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "--kinds: unknown event kind(s) ['decisions']; choose from onset" in proc.stderr
