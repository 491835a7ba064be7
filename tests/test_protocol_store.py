"""The run record and the cells' input digests: what a resume accepts and refuses."""

from __future__ import annotations

import json
from dataclasses import asdict

import numpy as np
import pytest

import ctxnet
from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures
from ctxnet.jobs import RecognizerFactory
from ctxnet.protocol import ProtocolConfig
from ctxnet.protocol.experiment import run_experiment
from ctxnet.protocol.store import CellStore, guard_run_record, windows_digest
from tests.conftest import CONF

SETTINGS = {"data": {"n_subjects": 2}, "features": {"wavelet": "db6", "n_jobs": None},
            "protocol": {"n_repeats": 5, "reuse": True},
            "networks": {"ctxnet": {"model": {"lr": 0.002},
                                    "trainer": {"max_epochs": 3, "enable_progress_bar": False}}}}


def with_(tree: dict, key: str, value) -> dict:
    """A deep copy of ``tree`` with the dotted ``key`` set (or removed for None)."""
    tree = json.loads(json.dumps(tree))
    *parents, leaf = key.split(".")
    node = tree
    for part in parents:
        node = node[part]
    if value is None:
        node.pop(leaf)
    else:
        node[leaf] = value
    return tree


def test_the_record_holds_the_version_and_drops_settings_that_change_no_number(tmp_path):
    record = guard_run_record(tmp_path / "run.json", SETTINGS, merged=("networks",))
    assert json.loads((tmp_path / "run.json").read_text()) == record
    assert record["ctxnet_version"] == ctxnet.__version__
    assert "n_jobs" not in record["features"] and "reuse" not in record["protocol"]
    assert "enable_progress_bar" not in record["networks"]["ctxnet"]["trainer"]


@pytest.mark.parametrize("key, value", [
    ("features.n_jobs", 2), ("protocol.reuse", False),
    ("networks.ctxnet.trainer.enable_progress_bar", True),
])
def test_thread_counts_and_reuse_do_not_block_a_resume(tmp_path, key, value):
    guard_run_record(tmp_path / "run.json", SETTINGS, merged=("networks",))
    guard_run_record(tmp_path / "run.json", with_(SETTINGS, key, value), merged=("networks",))


def test_a_network_may_be_dropped_and_comes_back_with_its_settings_checked(tmp_path):
    run = tmp_path / "run.json"
    guard_run_record(run, SETTINGS, merged=("networks",))
    guard_run_record(run, with_(SETTINGS, "networks", None), merged=("networks",))
    kept = json.loads(run.read_text())["networks"]
    assert kept["ctxnet"]["model"]["lr"] == 0.002  # dropping it kept its record
    with pytest.raises(ValueError, match=r"networks\.ctxnet\.model\.lr: 0\.002 -> 0\.1"):
        guard_run_record(run, with_(SETTINGS, "networks.ctxnet.model.lr", 0.1),
                         merged=("networks",))
    other = with_(SETTINGS, "networks", {"other": {"model": {"lr": 1}}})
    assert set(guard_run_record(run, other, merged=("networks",))["networks"]) == {
        "ctxnet", "other"}


def test_other_settings_name_key_old_and_new_value(tmp_path):
    run = tmp_path / "run.json"
    guard_run_record(run, SETTINGS)
    before = run.read_bytes()
    with pytest.raises(ValueError, match=r"run\.json: this out_dir holds results of other "
                                         r"settings \(protocol\.n_repeats: 5 -> 6\)"):
        guard_run_record(run, with_(SETTINGS, "protocol.n_repeats", 6))
    assert run.read_bytes() == before


@pytest.mark.parametrize("old_version, shown", [
    ("0.0.9", "ctxnet 0.0.9"), (None, r"an earlier ctxnet \(no version recorded\)")])
def test_a_record_of_other_code_is_refused(tmp_path, old_version, shown):
    run = tmp_path / "run.json"
    record = guard_run_record(run, SETTINGS)
    run.write_text(json.dumps(with_(record, "ctxnet_version", old_version)))
    with pytest.raises(ValueError, match=rf"results of {shown}.*this is ctxnet "
                                         rf"{ctxnet.__version__}"):
        guard_run_record(run, SETTINGS)


@pytest.mark.parametrize("text", ["", "{", "[]"])
def test_an_unreadable_record_is_named(tmp_path, text):
    (tmp_path / "run.json").write_text(text)
    with pytest.raises(ValueError, match=r"run\.json: unreadable run record"):
        guard_run_record(tmp_path / "run.json", SETTINGS)


def test_the_digest_sees_every_byte_shape_and_dtype():
    x = np.arange(12.0).reshape(3, 4)
    y = np.array([0, 1, 2])
    base = windows_digest(x, y)
    assert base == windows_digest(x.copy(), y.copy())
    changed = x.copy()
    changed[1, 2] += 1e-9
    assert len({base, windows_digest(changed, y), windows_digest(x.reshape(4, 3), y),
                windows_digest(x.astype(np.float32), y), windows_digest(x, y[::-1])}) == 5


def test_a_resume_after_the_recordings_changed_is_refused_for_that_subject(tmp_path):
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    protocol = ProtocolConfig(n_folds=2, n_repeats=2, inner_folds=2, seed=0)
    factory = RecognizerFactory()
    common = dict(classifiers=["nb"], methods=["plain"], out_dir=tmp_path, protocol=protocol,
                  make_recognizer=factory, known_classifiers=factory.names, progress=False)
    small = dict(n_subjects=1, n_trials=3, trial_seconds=2)
    run_experiment(SyntheticEMG(**small, seed=0), structure, DWTFeatures(), **common)
    digest = json.loads((tmp_path / "cells" / "A1" / "inputs.json").read_text())["sha256"]
    assert len(digest) == 64
    other_recordings = SyntheticEMG(**small, seed=1)  # same settings, other signals
    with pytest.raises(ValueError, match=r"A1.inputs\.json: the cells of subject A1 were "
                                         r"computed from other input windows"):
        run_experiment(other_recordings, structure, DWTFeatures(), **common)
    # The report (no fitting) checks the digests too.
    store = CellStore(tmp_path, {"protocol": asdict(protocol)}, write=False)
    with pytest.raises(ValueError, match="other input windows"):
        store.check_inputs("A1", "0" * 64, write=False)


def test_an_input_record_beside_no_cell_yields_to_the_new_windows(tmp_path):
    """A run stopped before a subject's first cell leaves its inputs.json alone: a rerun on
    other windows goes on (as run.json yields in a folder without results), and the
    record becomes the new windows'; a report (no writing) neither refuses nor records."""
    store = CellStore(tmp_path, {"protocol": {}})
    store.check_inputs("A1", "a" * 64)
    store.check_inputs("A1", "b" * 64, write=False)
    assert json.loads((tmp_path / "cells" / "A1" / "inputs.json").read_text())["sha256"] == (
        "a" * 64)
    store.check_inputs("A1", "b" * 64)
    assert json.loads((tmp_path / "cells" / "A1" / "inputs.json").read_text())["sha256"] == (
        "b" * 64)
    (tmp_path / "cells" / "A1" / "nb__plain__00.json").write_text("{}")  # now a cell exists
    with pytest.raises(ValueError, match="other input windows"):
        store.check_inputs("A1", "c" * 64)


def test_a_cell_written_before_the_later_columns_reads_as_no_choice(tmp_path):
    row = {"dataset": "d", "subject": "A1", "classifier": "nb", "method": "octx", "fold": 0,
           "sqcov": 0.5, "zo": 0.0, "seed": 0, "binding": "1-2", "fit_seconds": 1.0,
           "n_evaluations": 160}
    (tmp_path / "A1").mkdir()
    (tmp_path / "A1" / "cell.json").write_text(json.dumps(row))
    assert CellStore.read(tmp_path / "A1" / "cell.json") == {**row, "inputs": "",
                                                              "inner_sqcov": None,
                                                              "input_scores": "",
                                                              "input_criterion": ""}


def test_a_record_without_any_cell_yields_to_the_corrected_settings(tmp_path):
    from ctxnet.protocol.store import CellStore

    CellStore(tmp_path, {"features": {"level": 9}})  # a run that failed before its first cell
    store = CellStore(tmp_path, {"features": {"level": 3}})  # corrected: accepted
    cell = store.path("A1", "nb", "octx", 0)
    cell.parent.mkdir(parents=True)
    cell.write_text("{}")
    with pytest.raises(ValueError, match=r"holds results of other settings \(features"):
        CellStore(tmp_path, {"features": {"level": 4}})


@pytest.mark.parametrize("bad", [float("nan"), None, "0.5", 1.5, -0.1, True])
def test_a_cell_without_a_score_in_0_1_is_damaged_and_computed_again(tmp_path, bad):
    """A NaN or null score used to reach the tests, which blamed a missing fold."""
    row = {"dataset": "d", "subject": "A1", "classifier": "nb", "method": "octx", "fold": 0,
           "sqcov": bad, "zo": 0.0, "seed": 0, "binding": "1-2", "fit_seconds": 1.0,
           "n_evaluations": 160}
    store = CellStore(tmp_path, {})
    path = store.path("A1", "nb", "octx", 0)
    path.parent.mkdir(parents=True)
    path.write_text(json.dumps(row))
    with pytest.warns(UserWarning, match=r"nb__octx__00.json: damaged cell, sqcov=.* is not a "
                                         r"score in \[0, 1\]"):
        assert not store.done("A1", "nb", "octx", 0)
    assert not path.exists()


def test_a_run_started_beside_another_cannot_replace_its_record(tmp_path):
    """Two runs of other settings started together into one folder both saw it without
    results, so the second replaced the first's record; both ran and their cells mixed
    (exit 0). While a run holds the folder, the record is compared, not replaced."""
    from ctxnet.protocol.store import OutDirLock

    with OutDirLock(tmp_path) as first:
        store = first.guard(lambda alone: (alone, CellStore(tmp_path, {"k": 5}, alone=alone)))
        assert store[0] is True
        with OutDirLock(tmp_path) as second:
            assert second.guard(lambda alone: alone) is False
            with pytest.raises(ValueError, match=r"other settings \(k: 5 -> 6\)"):
                second.guard(lambda alone: CellStore(tmp_path, {"k": 6}, alone=alone))
            # a sweep's jobs share the settings: they join
            assert second.guard(lambda alone: CellStore(tmp_path, {"k": 5}, alone=alone))
    # alone again, beside no cell: the record yields to the corrected settings, as before
    with OutDirLock(tmp_path) as later:
        later.guard(lambda alone: CellStore(tmp_path, {"k": 6}, alone=alone))
    assert json.loads((tmp_path / "run.json").read_text())["k"] == 6


def test_a_run_in_another_process_holding_the_folder_blocks_other_settings(tmp_path):
    """The second of two runs into one out_dir, started while the first holds it, is
    refused before any cell (the helper process holds the folder as a run does)."""
    import subprocess
    import sys
    import textwrap

    holder = textwrap.dedent(f"""
        import sys, time
        from ctxnet.protocol.store import CellStore, OutDirLock
        with OutDirLock({str(tmp_path)!r}) as lock:
            lock.guard(lambda alone: CellStore({str(tmp_path)!r}, {{"k": 5}}, alone=alone))
            print("holding", flush=True)
            sys.stdin.readline()
    """)
    proc = subprocess.Popen([sys.executable, "-c", holder], stdin=subprocess.PIPE,
                            stdout=subprocess.PIPE, text=True, cwd=ctxnet.__path__[0] + "/..")
    try:
        assert proc.stdout.readline().strip() == "holding"
        from ctxnet.protocol.store import OutDirLock

        with OutDirLock(tmp_path) as lock, pytest.raises(ValueError, match="other settings"):
            lock.guard(lambda alone: CellStore(tmp_path, {"k": 6}, alone=alone))
    finally:
        proc.communicate("\n", timeout=30)
    assert proc.returncode == 0


@pytest.mark.parametrize("errno_", [9, 37])  # EBADF (NFSv4 shared lock), ENOLCK (no locks)
def test_a_filesystem_without_working_locks_warns_and_runs_unguarded(tmp_path, monkeypatch,
                                                                      errno_):
    """flock raising there crashed every evaluate.py and train.py run with a traceback."""
    import ctxnet.protocol.store as store

    def flock(fd, op):
        raise OSError(errno_, "no locks")

    monkeypatch.setattr(store.fcntl, "flock", flock)
    with store.OutDirLock(tmp_path) as lock, pytest.warns(UserWarning, match="no file locks "
                                                                              "here"):
        assert lock.guard(lambda alone: alone) is True
    assert lock._files == []


def test_a_lock_file_another_user_made_is_opened_read_only(tmp_path, monkeypatch):
    """A group folder: the second user could write cells but not open the first user's
    0644 lock files for writing, and the run failed with PermissionError."""
    import ctxnet.protocol.store as store

    opened = []
    real_open = store.os.open

    def os_open(path, flags, *mode):
        if flags & store.os.O_RDWR:
            raise PermissionError(13, "Permission denied", str(path))
        opened.append(flags)
        return real_open(path, store.os.O_RDONLY | store.os.O_CREAT, 0o666)

    monkeypatch.setattr(store.os, "open", os_open)
    with store.OutDirLock(tmp_path) as lock:
        assert lock.guard(lambda alone: alone) is True
    assert opened == [store.os.O_RDONLY, store.os.O_RDONLY]
