"""The entry points' command-line checks: what Hydra would report at length or too late
(an out_dir that cannot be made, an unknown group option, an unparsable override), the job
settings checked before any work, and Ctrl-C, each in one line."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import REPO
from tests.test_evaluate import SMALL


@pytest.mark.parametrize("script", ["evaluate.py", "train.py"])
def test_an_out_dir_that_cannot_be_made_is_one_line_before_hydra_starts(tmp_path, script):
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    proc = subprocess.run([sys.executable, script, f"out_dir={blocker / 'out'}"], cwd=REPO,
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert proc.stderr.strip() == (f"error: out_dir={blocker / 'out'}: {blocker} is a file, "
                                   "not a folder; choose another out_dir")


def test_a_read_only_out_dir_is_named(tmp_path, monkeypatch, capsys):
    from ctxnet.jobs import errors

    monkeypatch.setattr(errors.os, "access", lambda path, mode: False)  # root writes anyway
    with pytest.raises(SystemExit) as exit_:
        errors.check_out_dir([f"out_dir={tmp_path / 'new' / 'run'}", "seed=1"])
    assert exit_.value.code == 2
    assert capsys.readouterr().err.strip().endswith(f"{tmp_path} is not writable; choose "
                                                    "another out_dir")
    errors.check_out_dir(["out_dir=${hydra:runtime.cwd}/x"])  # interpolations: Hydra's


@pytest.mark.parametrize("argv, expected", [
    (["data=nope"], "error: data=nope: no such option in conf/data/; choose from authors_csv, "),
    (["model@networks.ctxnet=ctxnet,nope"], "error: model@networks.ctxnet=nope: no such option "
                                            "in conf/model/; choose from ctxnet, "),
    (["out_dir=/tmp/ünï"], "error: override 'out_dir=/tmp/ünï' cannot be read "
                           "(LexerNoViableAltException"),
])
def test_command_line_mistakes_hydra_reports_at_length_are_one_line(argv, expected, capsys):
    """Hydra printed some 30 lines for an unknown group option, and a lexer caret for an
    unquoted non-ASCII value, before any of the task's code ran."""
    from importlib.resources import files
    from pathlib import Path

    from ctxnet.jobs import errors

    with pytest.raises(SystemExit) as exit_:
        errors.check_groups(errors.parsed_overrides(argv), Path(str(files("ctxnet.conf"))))
    err = capsys.readouterr().err.strip()
    assert exit_.value.code == 2 and err.startswith(expected) and len(err.splitlines()) == 1
    if "ünï" in expected:
        assert err.endswith("""quote the value: "out_dir='...'\"""")
    # the shipped options and sweeps of them pass
    errors.check_groups(errors.parsed_overrides(["data=signalset3", "model=ctxnet,svl",
                                                 "hydra/launcher=joblib", "~pretrain"]),
                        Path(str(files("ctxnet.conf"))))


def test_a_quoted_or_swept_out_dir_is_checked_as_hydra_reads_it(tmp_path, capsys):
    from ctxnet.jobs import errors

    blocker = tmp_path / "afile"
    blocker.write_text("")
    for argv in ([f"out_dir='{blocker}'"], [f"out_dir={tmp_path / 'ok'},{blocker / 'x'}"]):
        with pytest.raises(SystemExit):  # a bare FileExistsError / NotADirectoryError before
            errors.check_out_dir(argv)
        assert f"{blocker} is a file, not a folder" in capsys.readouterr().err


def test_ctrl_c_ends_an_entry_point_with_one_line(monkeypatch, capsys):
    from ctxnet.jobs import errors

    def interrupted():
        raise KeyboardInterrupt

    monkeypatch.setattr(sys, "argv", ["evaluate.py"])
    monkeypatch.delenv("HYDRA_FULL_ERROR", raising=False)
    with pytest.raises(SystemExit) as exit_:
        errors.entry_point(interrupted, "evaluate")()
    assert exit_.value.code == 130
    assert capsys.readouterr().err.strip().startswith("interrupted: every file already written "
                                                      "is whole")


@pytest.mark.parametrize("override, message", [
    ("classifiers=[nb,nb]", r"classifiers=\['nb', 'nb'\]: nb named twice; name each once"),
    ("report_only=no", r"report_only='no': must be true or false"),
    ("n_jobs=abc", r"n_jobs='abc': give a number of workers"),
    ("n_jobs=0", r"n_jobs=0: give a number of workers"),
])
def test_job_settings_are_checked_before_any_work(override, message, tmp_path):
    """Duplicates fitted every cell twice; report_only=no was read as true; a bad n_jobs
    failed in joblib after the features and the run record were written."""
    from hydra import compose, initialize_config_module

    from ctxnet.jobs.evaluate import run_evaluation

    with initialize_config_module("ctxnet.conf", version_base="1.3"):
        cfg = compose("evaluate", overrides=[*SMALL, override, f"out_dir={tmp_path / 'o'}"])
    with pytest.raises(ValueError, match=message):
        run_evaluation(cfg)
    assert not (tmp_path / "o").exists()


@pytest.mark.parametrize("override", ["model@networks.ctxnet=svl",
                                      "networks.ctxnet._target_=collections.OrderedDict"])
def test_a_network_option_that_names_another_class_is_refused(override, tmp_path):
    """The _target_ was dropped: a CtxNetClassifier was built whatever it named, and a
    scikit-learn option under networks ended in a bare TypeError."""
    from hydra import compose, initialize_config_module

    from ctxnet.jobs.evaluate import run_evaluation

    with initialize_config_module("ctxnet.conf", version_base="1.3"):
        cfg = compose("evaluate", overrides=[*SMALL, "classifiers=[ctxnet]", override,
                                             f"out_dir={tmp_path / 'o'}"])
    with pytest.raises(ValueError, match=r"networks.ctxnet._target_=\S+: a network option "
                                         r"builds ctxnet.models.CtxNetClassifier"):
        run_evaluation(cfg)


def test_options_of_the_users_own_config_folders_and_flag_values_pass(capsys):
    """--config-dir / hydra.searchpath options were refused as unknown (the user's own
    structure or dataset), and a flag's value holding "=" was read as an override."""
    from importlib.resources import files
    from pathlib import Path

    from ctxnet.jobs import errors

    conf = Path(str(files("ctxnet.conf")))
    for argv in (["--config-dir", "/tmp/myconf", "structure=mine"],
                 ["--config-dir=/tmp/myconf", "structure=mine"],
                 ["hydra.searchpath=[file:///tmp/myconf]", "data=mydata"],
                 ["-cd", "/tmp/a=b", "data=synthetic"], ["--cfg", "job", "data=synthetic"]):
        errors.check_groups(errors.parsed_overrides(argv), conf, argv)
    assert [o.key_or_group for o in errors.parsed_overrides(["-cd", "/tmp/a=b", "seed=1"])] == [
        "seed"]
    assert capsys.readouterr().err == ""


@pytest.mark.parametrize("config, override, message", [
    ("evaluate", "protocol.n_folds=ten", "Value 'ten' of type 'str' could not be converted"),
    ("evaluate", "protocol.n_folds=2.5", "could not be converted to Integer"),
    ("evaluate", "nonexistent_key=1", "Key 'nonexistent_key' is not in struct"),
    ("evaluate", "model.val_split=auto",
     "evaluate.py has no model key; a network's settings are networks.<name>.<key>, "
     "e.g. networks.ctxnet.val_split=auto"),
    ("train", "model.nope=1", "Key 'nope' is not in struct"),
])
def test_overrides_that_do_not_compose_end_in_one_line(config, override, message, capsys):
    # Hydra itself printed five lines and exited with status 1 (docs/errors.md).
    from ctxnet.conf import __file__ as conf_init
    from ctxnet.jobs import errors

    conf = Path(conf_init).parent
    overrides = errors.parsed_overrides([override])
    with pytest.raises(SystemExit) as exit_:
        errors.check_composes(overrides, conf, config, [override])
    assert exit_.value.code == errors.EXIT_USER_ERROR
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and err.startswith("error: ") and message in err


def test_composition_check_leaves_sweeps_help_and_valid_overrides_alone(capsys):
    from ctxnet.conf import __file__ as conf_init
    from ctxnet.jobs import errors

    conf = Path(conf_init).parent
    for argv in (["data=synthetic", "protocol.n_folds=3", "hydra.run.dir=/tmp/x"],
                 ["-m", "protocol.n_folds=ten"],           # each job composes its own
                 ["protocol.n_folds=3,ten"],               # a sweep
                 ["--help", "protocol.n_folds=ten"],
                 ["-cn", "other", "protocol.n_folds=ten"],
                 # the user's own dataset option: refused as "Could not find 'data/mydata'"
                 ["hydra.searchpath=[file:///tmp/myconf]", "data=mydata"],
                 ["--config-dir", "/tmp/myconf", "data=mydata"]):
        errors.check_composes(errors.parsed_overrides(argv), conf, "evaluate", argv)
    assert capsys.readouterr().err == ""
    with pytest.raises(SystemExit):  # and the check does compose: the same value refused alone
        errors.check_composes(errors.parsed_overrides(["protocol.n_folds=ten"]), conf,
                              "evaluate", ["protocol.n_folds=ten"])
