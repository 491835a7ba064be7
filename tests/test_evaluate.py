"""evaluate.py end to end with shrunken configs: outputs, rerun, resume, errors."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pandas as pd
import pytest

from ctxnet.boxes import BoxStructure
from ctxnet.data import SyntheticEMG
from ctxnet.features import DWTFeatures
from ctxnet.jobs import RecognizerFactory, sklearn_recognizer
from ctxnet.protocol import ProtocolConfig
from ctxnet.protocol.experiment import run_experiment
from ctxnet.protocol.store import COLUMNS, RESULT_COLUMNS
from tests.conftest import CONF, REPO

SMALL = ["data.n_subjects=2", "data.n_trials=3", "data.trial_seconds=4", "classifiers=[nb,svl]",
         "protocol.n_folds=3", "protocol.n_repeats=5"]

FACTORY = RecognizerFactory()  # the scikit-learn recognizers


def evaluate(*overrides, check=True):
    proc = subprocess.run([sys.executable, "evaluate.py", *overrides], cwd=REPO,
                          capture_output=True, text=True, timeout=300)
    if check and proc.returncode != 0:
        raise AssertionError(proc.stderr[-3000:])
    return proc


def numbers(frame: pd.DataFrame) -> pd.DataFrame:
    return frame.drop(columns=["fit_seconds"]).reset_index(drop=True)


@pytest.fixture(scope="module")
def first_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("evaluate") / "run"
    evaluate(*SMALL, f"out_dir={out}")
    return out


def test_outputs_written(first_run):
    for name in ("results.csv", "tables.md", "tables.tex", "ranks.png", "scores.png",
                 "structure.png"):
        assert (first_run / name).stat().st_size > 0
    assert not list(first_run.glob("*.log"))  # Hydra's job log would stay empty: not made
    results = pd.read_csv(first_run / "results.csv")
    assert list(results.columns) == RESULT_COLUMNS and set(COLUMNS) < set(RESULT_COLUMNS)
    assert (results.cv == "windows").all()
    assert len(results) == 2 * 2 * 3 * 3
    assert set(results.method) == {"plain", "rctx", "octx"}
    assert results[["sqcov", "zo"]].apply(lambda c: c.between(0, 1).all()).all()
    assert (results.zo <= results.sqcov + 1e-12).all()
    # Plain is scored on RCtx's binding; OCtx searched all 160 bindings.
    plain, rctx = (results[results.method == m].binding.tolist() for m in ("plain", "rctx"))
    assert plain == rctx
    assert (results[results.method == "octx"].n_evaluations == 160).all()
    # OCtx's inner-validation estimate beside the outer fold's; none without a search.
    assert results[results.method == "octx"].inner_sqcov.between(0, 1).all()
    assert results[results.method != "octx"].inner_sqcov.isna().all()
    md = (first_run / "tables.md").read_text()
    assert "Average ranks over 2 subject(s)" in md and "± " in md
    assert md.count("window CV, 3 stratified folds") == 3  # each subject's table, the ranks
    assert "\\begin{tabular}" in (first_run / "tables.tex").read_text()


def test_rerun_skips_finished_cells_and_gives_identical_results(first_run):
    before = pd.read_csv(first_run / "results.csv")
    stamp = {p: p.stat().st_mtime_ns for p in (first_run / "cells").rglob("*.json")}
    evaluate(*SMALL, f"out_dir={first_run}")
    assert {p: p.stat().st_mtime_ns for p in (first_run / "cells").rglob("*.json")} == stamp
    pd.testing.assert_frame_equal(pd.read_csv(first_run / "results.csv"), before)


def test_fresh_run_and_resume_give_identical_results(first_run, tmp_path):
    expected = numbers(pd.read_csv(first_run / "results.csv"))
    out = tmp_path / "again"
    evaluate(*SMALL, f"out_dir={out}")
    pd.testing.assert_frame_equal(numbers(pd.read_csv(out / "results.csv")), expected)
    for cell in sorted((out / "cells").rglob("*__*.json"))[::3]:
        cell.unlink()
    evaluate(*SMALL, f"out_dir={out}")
    pd.testing.assert_frame_equal(numbers(pd.read_csv(out / "results.csv")), expected)


def test_interrupted_run_keeps_finished_cells(tmp_path):
    source = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=4)
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    kwargs = dict(classifiers=["nb"], methods=["plain", "rctx"],
                  protocol=ProtocolConfig(n_folds=3, n_repeats=5), progress=False,
                  known_classifiers=FACTORY.names)

    def failing(classifier, method, structure, cfg, binding):
        if failing.calls == 4:  # the third fold's first cell
            raise KeyboardInterrupt
        failing.calls += 1
        return sklearn_recognizer(classifier, method, structure, cfg, binding)

    failing.calls = 0
    with pytest.raises(KeyboardInterrupt):
        run_experiment(source, structure, DWTFeatures(), out_dir=tmp_path / "cut",
                       make_recognizer=failing, **kwargs)
    cells = sorted((tmp_path / "cut" / "cells").rglob("*__*.json"))
    assert len(cells) == 4 and not list((tmp_path / "cut" / "cells").rglob("*.tmp"))
    resumed = run_experiment(source, structure, DWTFeatures(), out_dir=tmp_path / "cut",
                             make_recognizer=FACTORY, **kwargs)
    clean = run_experiment(source, structure, DWTFeatures(), out_dir=tmp_path / "clean",
                           make_recognizer=FACTORY, **kwargs)
    pd.testing.assert_frame_equal(numbers(resumed), numbers(clean))


def test_n_jobs_does_not_change_results(tmp_path):
    source = SyntheticEMG(n_subjects=2, n_trials=3, trial_seconds=4)  # one pool for both
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    kwargs = dict(classifiers=["nn"], methods=["rctx", "octx"], progress=False,
                  protocol=ProtocolConfig(n_folds=3, n_repeats=5), make_recognizer=FACTORY,
                  known_classifiers=FACTORY.names)
    one = run_experiment(source, structure, DWTFeatures(), out_dir=tmp_path / "1", n_jobs=1,
                         **kwargs)
    two = run_experiment(source, structure, DWTFeatures(), out_dir=tmp_path / "2", n_jobs=2,
                         **kwargs)
    pd.testing.assert_frame_equal(numbers(one), numbers(two))
    assert np.isfinite(one.sqcov).all()


@pytest.mark.parametrize("overrides, message", [
    (["structure=signalset2"], "data and structure disagree"),
    (["classifiers=[svm]"], "unknown classifier 'svm'"),
    (["methods=[best]"], "unknown method 'best'"),
    (["protocol.n_folds=30"], "fewer windows than the 30 folds"),
    (["classifiers=nb"], "classifiers='nb' must be a list of names, e.g. classifiers=[nb]"),
    (["methods=[]"], "methods=[] selects nothing: name at least one"),
    (["classifiers=[ctxnet]", "model@networks.ctxnet=ctxnet_inputs", "methods=[plain,octx]"],
     "networks.ctxnet.features: candidate feature sets ['dwt_td', 'td'] are chosen by OCtx"),
    # Refused by a constructor that hydra.utils.instantiate calls: Hydra wraps the error in
    # an InstantiationException (a multi-line "Error in call to target", status 1).
    (["protocol.n_repeats=0"], "error: protocol.n_repeats=0: must be an integer, at least 1"),
    (["data.step_ms=0"], "error: data.step_ms=0: must be > 0 milliseconds"),
])
def test_clear_errors(tmp_path, overrides, message, capsys, monkeypatch):
    """The job as ``evaluate.py`` runs it, in this process (the entry point itself: the
    first case, and test_full_traceback_on_request)."""
    from hydra import compose, initialize_config_dir

    from ctxnet.jobs.errors import report_user_errors
    from ctxnet.jobs.evaluate import run_evaluation

    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    arguments = [*SMALL, *overrides, f"out_dir={tmp_path / 'out'}"]
    if overrides == ["structure=signalset2"]:
        proc = evaluate(*arguments, check=False)
        code, stderr = proc.returncode, proc.stderr
    else:
        with initialize_config_dir(config_dir=str(CONF), version_base="1.3"):
            cfg = compose("evaluate", arguments)
        with pytest.raises(SystemExit) as stop:
            report_user_errors(run_evaluation)(cfg)
        code, stderr = stop.value.code, capsys.readouterr().err
    assert code == 2  # a user's mistake: one line, no traceback
    assert "error: " in stderr and message in stderr
    assert "Traceback" not in stderr
    assert not (tmp_path / "out" / "results.csv").exists()


def test_other_settings_refuse_to_resume(first_run):
    proc = evaluate(*SMALL, "protocol.n_repeats=6", f"out_dir={first_run}", check=False)
    assert proc.returncode != 0 and "holds results of other settings" in proc.stderr
    assert "protocol.n_repeats: 5 -> 6" in proc.stderr  # names what differs


def test_ctxnet_joins_the_baselines_in_one_results_file(tmp_path):
    # evaluate.py classifiers=[...,ctxnet]: same folds, sequences, tables and rank plot.
    small = [o for o in SMALL if not o.startswith(("classifiers=", "data.n_subjects"))]
    out = tmp_path / "with_ctxnet"
    evaluate(*small, "data.n_subjects=1", "classifiers=[nb,ctxnet]", "trainer.max_epochs=3",
             "networks.ctxnet.patience=null", f"out_dir={out}")
    results = pd.read_csv(out / "results.csv")
    assert set(results.classifier) == {"nb", "ctxnet"} and len(results) == 2 * 3 * 3
    by = results.set_index(["classifier", "method", "fold"])
    # RCtx draws the same binding for both recognizers in a fold; OCtx searches all 160.
    for fold in range(3):
        assert (by.loc[("nb", "rctx", fold), "binding"]
                == by.loc[("ctxnet", "rctx", fold), "binding"])
    assert (results[results.method == "octx"].n_evaluations == 160).all()
    assert "| CtxNet |" in (out / "tables.md").read_text()
    # Dropping ctxnet from the classifiers (and changing thread counts) resumes: no cell is
    # recomputed, and the results still cover every cell found in out_dir.
    stamp = {p: p.stat().st_mtime_ns for p in (out / "cells").rglob("*.json")}
    evaluate(*small, "data.n_subjects=1", "classifiers=[nb]", "features.n_jobs=2",
             "protocol.reuse=false", f"out_dir={out}")
    assert {p: p.stat().st_mtime_ns for p in (out / "cells").rglob("*.json")} == stamp
    assert set(pd.read_csv(out / "results.csv").classifier) == {"nb", "ctxnet"}


def test_a_sharded_multirun_and_the_report_give_the_single_run_tables(first_run, tmp_path):
    """Jobs over disjoint subjects into one out_dir, then report_only: the same tables."""
    out = tmp_path / "sharded"
    evaluate("-m", *SMALL, "subjects=[A1],[A2]", "hydra/launcher=joblib",
             "hydra.launcher.n_jobs=2", f"hydra.sweep.dir={tmp_path / 'sweep'}", f"out_dir={out}")
    assert sorted(p.name for p in (out / "cells").iterdir()) == ["A1", "A2"]
    assert len(list(out.glob("run.json"))) == 1
    (out / "tables.md").unlink()
    evaluate(*SMALL, "report_only=true", f"out_dir={out}")
    for name in ("tables.md", "tables.tex"):
        assert (out / name).read_bytes() == (first_run / name).read_bytes(), name
    pd.testing.assert_frame_equal(numbers(pd.read_csv(out / "results.csv")),
                                  numbers(pd.read_csv(first_run / "results.csv")))
    # A missing cell is named; the tables cover the cells that exist.
    next((out / "cells" / "A2").glob("nb__octx__*.json")).unlink()
    proc = evaluate(*SMALL, "report_only=true", f"out_dir={out}")
    assert "1 planned cell(s) missing" in proc.stdout and "A2: 1 missing (nb/octx/" in proc.stdout
    assert len(pd.read_csv(out / "results.csv")) == len(pd.read_csv(first_run / "results.csv")) - 1
    # A report of some subjects covers those only.
    evaluate(*SMALL, "report_only=true", "subjects=[A1]", f"out_dir={out}")
    assert set(pd.read_csv(out / "results.csv").subject) == {"A1"}
    assert "Average ranks over 1 subject(s)" in (out / "tables.md").read_text()


def test_report_only_needs_a_run(tmp_path):
    proc = evaluate(*SMALL, "report_only=true", f"out_dir={tmp_path / 'none'}", check=False)
    assert proc.returncode != 0 and "no run.json" in proc.stderr


@pytest.mark.parametrize("stats, message", [
    ({"alpha": 2}, r"alpha=2: the significance level must be in \(0, 1\)"),
    ({"alpha": 0}, r"alpha=0: the significance level"),
    ({"correction": "foo"}, r"correction='foo': not a multiple-testing correction; choose from "
                            r"holm, hommel"),
])
def test_statistics_settings_are_checked_before_any_cell(tmp_path, stats, message):
    class Unread(SyntheticEMG):
        def windows(self):  # the check must come first
            raise AssertionError("the data was read before the settings were checked")

    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    with pytest.raises(ValueError, match=message):
        run_experiment(Unread(n_subjects=1), structure, DWTFeatures(), classifiers=["nb"],
                       methods=["octx"], out_dir=tmp_path / "out", protocol=ProtocolConfig(),
                       make_recognizer=FACTORY, known_classifiers=FACTORY.names, **stats)
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("settings, message", [
    ({"n_repeats": 0}, r"protocol.n_repeats=0: must be an integer, at least 1 draw"),
    ({"n_folds": 1}, r"protocol.n_folds=1: must be an integer, at least 2"),
    ({"inner_folds": 1}, r"protocol.inner_folds=1: must be an integer, at least 2"),
    ({"n_folds": 2.5}, r"protocol.n_folds=2.5: must be an integer"),
    ({"selection_ratio": 0.0}, r"protocol.selection_ratio=0.0: must be in \(0, 1\]"),
    # The evolutionary search's settings: a misspelt key used to fail at the first OCtx
    # cell, after its inner fits, with a bare TypeError.
    ({"search_params": {"popsize": 10}}, r"^protocol.search_params.popsize is not a "
                                          r"parameter of the evolutionary search; choose from "
                                          r"population, generations"),
    ({"search_params": {"population": 0}}, r"^protocol.search_params: EA parameter "
                                            r"'population' must be a positive integer"),
])
def test_protocol_settings_that_cannot_work_are_refused(settings, message):
    with pytest.raises(ValueError, match=message):
        ProtocolConfig(**settings)


def test_result_files_get_the_users_umask(first_run, tmp_path):
    import os
    import stat

    from ctxnet.data import atomic_write, current_umask

    mask = current_umask()
    for name in ("results.csv", "tables.md", "tables.tex", "run.json"):
        assert stat.S_IMODE((first_run / name).stat().st_mode) == 0o666 & ~mask
    before = os.umask(0o027)
    try:
        atomic_write(tmp_path / "x.csv", "a,b\n")
    finally:
        os.umask(before)
    assert stat.S_IMODE((tmp_path / "x.csv").stat().st_mode) == 0o640


@pytest.mark.parametrize("damage", ["", "{}", '{"subject": "A1"', '{"subject": "A1"}', "[1]"])
def test_a_damaged_cell_is_named_and_computed_again(tmp_path, damage):
    source = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=4)
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    kwargs = dict(classifiers=["nb"], methods=["rctx"], progress=False,
                  protocol=ProtocolConfig(n_folds=3, n_repeats=5), make_recognizer=FACTORY,
                  known_classifiers=FACTORY.names)
    clean = run_experiment(source, structure, DWTFeatures(), out_dir=tmp_path / "run", **kwargs)
    cell = sorted((tmp_path / "run" / "cells").rglob("*__*.json"))[1]
    cell.write_text(damage)
    with pytest.warns(UserWarning, match=rf"{cell}: damaged cell"):
        again = run_experiment(source, structure, DWTFeatures(), out_dir=tmp_path / "run",
                               **kwargs)
    pd.testing.assert_frame_equal(numbers(again), numbers(clean))
    assert np.isfinite(again.sqcov).all() and json.loads(cell.read_text())["fold"] == 1


def test_full_traceback_on_request(tmp_path):
    import os

    proc = subprocess.run([sys.executable, "evaluate.py", *SMALL, "methods=[best]",
                           f"out_dir={tmp_path}"], cwd=REPO, capture_output=True, text=True,
                          timeout=300, env={**os.environ, "HYDRA_FULL_ERROR": "1"})
    assert proc.returncode == 1 and "Traceback" in proc.stderr
    assert "unknown method 'best'" in proc.stderr


def test_one_method_draws_scores_but_no_ranks(tmp_path, capsys):
    source = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=4)
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    run_experiment(source, structure, DWTFeatures(), classifiers=["nb"], methods=["rctx"],
                   out_dir=tmp_path, protocol=ProtocolConfig(n_folds=3, n_repeats=5),
                   make_recognizer=FACTORY, known_classifiers=FACTORY.names, progress=False)
    assert (tmp_path / "scores.png").stat().st_size > 10_000
    assert not (tmp_path / "ranks.png").exists()
    assert "ranks.png not drawn: one method (rctx)" in capsys.readouterr().out


@pytest.mark.parametrize("data", ["folder", "signalset3", "authors_csv"])
def test_a_dataset_without_a_root_says_where_the_data_comes_from(tmp_path, data, monkeypatch):
    monkeypatch.delenv("CTXNET_SIGNALSET3", raising=False)
    monkeypatch.delenv("CTXNET_AUTHORS_CSV", raising=False)
    proc = evaluate(f"data={data}", f"out_dir={tmp_path}", check=False)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert f"error: dataset '{data}' needs data.root" in proc.stderr
    assert "MissingMandatoryValue" not in proc.stderr


def test_user_errors_become_one_line_and_status_2(capsys, monkeypatch):
    from ctxnet.jobs.errors import report_user_errors

    @report_user_errors
    def job(error):
        raise error

    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    with pytest.raises(SystemExit) as exit_info:
        job(PermissionError(13, "Permission denied", "/ro/out/run.json"))
    assert exit_info.value.code == 2
    assert "error: [Errno 13] Permission denied: '/ro/out/run.json'" in capsys.readouterr().err
    with pytest.raises(KeyError):  # a bug keeps its traceback
        job(KeyError("classifier"))
    monkeypatch.setenv("HYDRA_FULL_ERROR", "1")
    with pytest.raises(ValueError, match="bad"):
        job(ValueError("bad"))


def test_resumed_cells_start_the_bar_and_stay_out_of_its_rate(tmp_path, monkeypatch):
    import ctxnet.protocol.experiment as experiment

    source = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=4)
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    kwargs = dict(classifiers=["nb"], methods=["rctx"], out_dir=tmp_path, progress=False,
                  protocol=ProtocolConfig(n_folds=3, n_repeats=5), make_recognizer=FACTORY,
                  known_classifiers=FACTORY.names)
    run_experiment(source, structure, DWTFeatures(), **kwargs)
    seen = {}

    class Bar:
        def __init__(self, **options):
            seen.update(options)

        def update(self, k=1):
            raise AssertionError("nothing is left to compute")

        def set_postfix(self, **options):
            pass

        def close(self):
            pass

    monkeypatch.setattr(experiment, "tqdm", Bar)
    run_experiment(source, structure, DWTFeatures(), **kwargs)
    assert seen["initial"] == seen["total"] == 3  # resumed: counted, not timed


def test_no_silent_phase_the_run_and_the_feature_step_are_said(tmp_path, monkeypatch, capsys):
    import ctxnet.protocol.experiment as experiment

    events = []

    class Bar:
        def __init__(self, **options):
            events.append(("bar", options["total"]))

        def update(self, k=1):
            events.append(("update", k))

        def set_postfix(self, **options):
            events.append(("postfix", options))

        def set_postfix_str(self, text):
            events.append(("postfix", text))

        def close(self):
            pass

    monkeypatch.setattr(experiment, "tqdm", Bar)
    source = SyntheticEMG(n_subjects=1, n_trials=3, trial_seconds=2)
    structure = BoxStructure.from_yaml(CONF / "structure" / "signalset3.yaml")
    run_experiment(source, structure, DWTFeatures(), classifiers=["nb"], methods=["plain"],
                   out_dir=tmp_path, protocol=ProtocolConfig(n_folds=2, n_repeats=2),
                   make_recognizer=FACTORY, known_classifiers=FACTORY.names)
    first = capsys.readouterr().out.splitlines()[0]
    assert first.startswith("synthetic: 1 subject(s), ") and "2 cells (1 classifier(s)" in first
    assert str(tmp_path) in first
    # Before the first cell the bar says the features are being computed.
    assert events[:2] == [("bar", 2), ("postfix", "subject=A1, computing features")]
    assert events.index(("postfix", {"subject": "A1"})) < events.index(("update", 1))


def test_network_settings_without_a_network_are_said_to_change_nothing():
    from ctxnet.jobs.evaluate import unused_network_overrides

    overrides = ["classifiers=[nb]", "encoder=cnn1d", "trainer.max_epochs=1",
                 "networks.ctxnet.lr=5", "+model@networks.ctxnet=ctxnet_td", "protocol.n_folds=3"]
    assert unused_network_overrides(overrides) == [
        "encoder", "trainer.max_epochs", "networks.ctxnet.lr", "model@networks.ctxnet"]


def test_dense_windows_from_overlapping_windows_are_refused_before_any_data_is_read():
    from omegaconf import OmegaConf

    from ctxnet.jobs.evaluate import check_dense_windows

    overlapping = OmegaConf.create({"step_ms": 250, "window_ms": 500})
    with pytest.raises(ValueError, match=r"data.step_ms=250 is below data.window_ms=500, so "
                                         r"the windows overlap, and networks.ctxnet.dense_step"):
        check_dense_windows(overlapping, {"ctxnet": {"dense_step": 100}})
    check_dense_windows(overlapping, {"ctxnet": {"dense_step": None}})
    check_dense_windows(OmegaConf.create({"step_ms": None, "window_ms": 500}),
                        {"ctxnet": {"dense_step": 100}})


def test_overlapping_windows_under_window_cv_are_warned_of():
    """A test window of overlapping windows shares samples with training windows: said
    before any data is read (train.py too), and not under repetition-wise validation."""
    import warnings

    from omegaconf import OmegaConf

    from ctxnet.jobs.evaluate import warn_overlapping_windows

    data = OmegaConf.create({"step_ms": 250, "window_ms": 500})
    with pytest.warns(UserWarning, match=r"data.step_ms=250 is below data.window_ms=500: the "
                                         r"windows overlap, so under protocol.cv=windows"):
        warn_overlapping_windows(data, "windows")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        warn_overlapping_windows(data, "repetitions")
        warn_overlapping_windows(OmegaConf.create({"step_ms": None, "window_ms": 500}), "windows")
