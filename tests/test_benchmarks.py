"""The benchmark scripts report a user's mistake as the entry points do: one line, status 2."""

from __future__ import annotations

import subprocess
import sys

import pytest

from tests.conftest import REPO


def ctxnet_benchmark(monkeypatch, capsys, *argv):
    """``python -m benchmarks.ctxnet *argv`` in this process (as its ``__main__`` runs it,
    without a fresh interpreter's imports): (exit status, stdout, stderr)."""
    from benchmarks.ctxnet import main
    from ctxnet.jobs.errors import report_user_errors

    monkeypatch.setattr(sys, "argv", ["ctxnet.py", *argv])
    with pytest.raises(SystemExit) as stop:
        report_user_errors(main)()
    out, err = capsys.readouterr()
    return stop.value.code, out, err


def test_a_missing_dataset_is_one_line_and_status_2(monkeypatch, capsys):
    proc = subprocess.run([sys.executable, "-m", "benchmarks.protocol", "--root",
                           "/nonexistent/ci"], cwd=REPO, capture_output=True, text=True,
                          timeout=120)
    status, _, err = ctxnet_benchmark(monkeypatch, capsys, "--settings", "ci-windows", "--data",
                                      "/nonexistent", "--skip-timing", "--cache",
                                      "/tmp/ctxnet-no-cache")
    for code, stderr in ((proc.returncode, proc.stderr), (status, err)):
        assert code == 2, stderr[-2000:]
        assert "Traceback" not in stderr
        assert stderr.startswith("error: dataset 'contraction_intensity': data.root ")


def test_ctxnet_benchmark_subjects_replace_the_settings_list_and_unknown_ones_are_named(
        monkeypatch, capsys):
    """``--subjects A22`` on the synthetic setting (A1, A9) names the unknown subject; it was
    once filtered against A1, A9 and failed with pandas' "No objects to concatenate"."""
    status, _, err = ctxnet_benchmark(monkeypatch, capsys, "--settings", "synthetic",
                                      "--subjects", "A22", "--skip-timing", "--cache",
                                      "/tmp/ctxnet-no-cache")
    assert status == 2, err[-2000:]
    assert err.startswith("error: dataset 'synthetic': unknown subject 'A22'")
    assert "'A2'" in err  # a development subject outside the setting's A1, A9 is offered


def test_the_timed_training_of_candidate_inputs_is_one_network_on_the_first_candidate():
    from benchmarks.ctxnet import timed_params
    from ctxnet.features import DWTFeatures, TimeDomainFeatures

    first, second = DWTFeatures(), TimeDomainFeatures()
    params = {"features": {"dwt": first, "td": second}, "input_folds": 2, "lr": 0.01,
              "input_criterion": "nll", "ensemble_inputs": True}
    assert timed_params(params) == {"features": first, "input_folds": None, "lr": 0.01,
                                    "input_criterion": "sqcov", "ensemble_inputs": False}
    assert timed_params({"features": second, "lr": 0.01}) == {"features": second, "lr": 0.01}


@pytest.mark.parametrize(("override", "named"), [
    ("networks.ctxnet.no_such_key=1", "no_such_key"),
    ("networks.ctxnet.lr=[", "networks.ctxnet.lr=["),
])
def test_a_bad_override_is_named_before_any_work(override, named, tmp_path, monkeypatch,
                                                capsys):
    """A key that does not exist or does not parse: one message naming it, status 2, before
    the timing and the first setting start (it once surfaced as a traceback mid-run)."""
    status, out, err = ctxnet_benchmark(monkeypatch, capsys, "--settings",
                                        "synthetic,ci-windows", "--override", override,
                                        "--cache", str(tmp_path / "cache"))
    assert status == 2, err[-2000:]
    assert "Traceback" not in err
    assert err.startswith("error: ") and named in err.splitlines()[0]
    assert "load average at start" not in out  # nothing started
    assert not (tmp_path / "cache").exists()


@pytest.mark.parametrize(("override", "message"), [
    ("classifiers=[svl]", "--override classifiers=[svl]: the benchmark does not read "
                          "classifiers (the baselines are --classifiers); drop it"),
    ("methods=[plain]", "does not read methods (every cell is OCtx)"),
    ("+alpha=0.01", "does not read alpha (it runs no significance test)"),
    ("out_dir=/tmp/x", "does not read out_dir (the cells go to --cache)"),
])
def test_an_override_the_benchmark_never_reads_is_refused_before_any_work(
        override, message, tmp_path, monkeypatch, capsys):
    """It would change nothing, silently: one line naming it, status 2, nothing started."""
    status, out, err = ctxnet_benchmark(monkeypatch, capsys, "--settings", "synthetic",
                                        "--override", override, "--cache", str(tmp_path / "c"))
    assert status == 2 and message in err.splitlines()[-1], err[-2000:]
    assert "load average at start" not in out and not (tmp_path / "c").exists()


def test_a_features_override_is_noted_as_not_reaching_the_baselines():
    from benchmarks.ctxnet import check_overrides

    notes = check_overrides(["model@networks.ctxnet=ctxnet_auto", "features=td",
                             "features.threshold=0.1", "networks.ctxnet.mixup=0.2"])
    assert len(notes) == 2 and all("does not change the baselines' feature sets" in n
                                   for n in notes)


def test_the_ctxnet_benchmark_runs_every_subject_in_one_pool_and_resumes_from_its_cache(
        tmp_path):
    """A shrunken run (synthetic A1, A9, one fold, one epoch): a cache file per (model,
    subject) with the subject's fold, the per-subject lines, and a second run that reads
    every cell from the cache and prints the same table."""
    command = [sys.executable, "-m", "benchmarks.ctxnet", "--settings", "synthetic", "--folds",
               "1", "--classifiers", "nb", "--feature-sets", "td", "--model", "ctxnet",
               "--override", "trainer.max_epochs=1", "--override", "encoder.hidden=[8]",
               "--n-jobs", "2", "--skip-timing", "--cache", str(tmp_path)]
    runs = [subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300)
            for _ in range(2)]
    for proc in runs:
        assert proc.returncode == 0, proc.stderr[-2000:]
    files = sorted(p.name for p in (tmp_path / "synthetic").glob("*.csv"))
    assert len(files) == 4 and {f.split("_")[-1] for f in files} == {"A1.csv", "A9.csv"}
    assert "synthetic A1: CtxNet SqCov" in runs[0].stdout
    assert "CtxNet SqCov" not in runs[1].stdout  # nothing left to fit
    table = [line for line in runs[0].stdout.splitlines() if line.startswith("| synthetic")]
    assert len(table) == 1 and table[0].split("|")[2].strip() == "2 (2)"
    again = [line for line in runs[1].stdout.splitlines() if line.startswith("| synthetic")]
    assert again[0].split("|")[3] == table[0].split("|")[3]  # the same CtxNet SqCov / ZO


def test_the_ctxnet_benchmark_ranks_the_baselines_alone(tmp_path):
    """--baselines-only (a new feature set, say): only scikit-learn cells, no CtxNet file."""
    command = [sys.executable, "-m", "benchmarks.ctxnet", "--settings", "synthetic", "--folds",
               "1", "--classifiers", "nb", "--feature-sets", "td,tdpsd", "--baselines-only",
               "--n-jobs", "2", "--cache", str(tmp_path)]
    proc = subprocess.run(command, cwd=REPO, capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    files = sorted(p.name for p in (tmp_path / "synthetic").glob("*.csv"))
    assert files == [f"sklearn_{f}_nb_1_{s}.csv" for f in ("td", "tdpsd") for s in ("A1", "A9")]
    assert "(a) one MLP training" not in proc.stdout and "CtxNet SqCov" not in proc.stdout
    line = next(x for x in proc.stdout.splitlines() if x.startswith("synthetic: best baseline"))
    assert line.split()[3] == "NB" and line.split()[5].rstrip(",") in {"td", "tdpsd"}


def test_cells_of_another_protocol_seed_or_data_go_to_their_own_cache_folder():
    from benchmarks.ctxnet import compose_setting, setting_folder

    default = compose_setting("synthetic", [])
    assert setting_folder("synthetic", default, REPO.parent / "shared/data") == "synthetic"
    assert setting_folder("synthetic", compose_setting("synthetic", ["subjects=[A1]"]),
                          REPO.parent / "shared/data") == "synthetic"  # per-subject files
    folders = {setting_folder("synthetic", compose_setting("synthetic", [o]),
                              REPO.parent / "shared/data")
               for o in ("seed=7", "protocol.n_repeats=2", "data.noise=0.5")}
    assert len(folders) == 3 and all(f.startswith("synthetic@") for f in folders)


def test_a_network_reading_the_benchmarks_features_is_cached_by_their_set():
    """--model ctxnet (features: null) reads the first --feature-sets: another set is
    another cache file (its cells were reused, silently, for td after dwt). A network that
    computes its own features reads the windows: one tag for every set, as before."""
    from benchmarks.ctxnet import compose_setting, ctxnet_cache_tag
    from ctxnet.jobs import network_params

    def tags(model):
        cfg = compose_setting("synthetic", [f"model@networks.ctxnet={model}"])
        params = network_params(cfg.networks.ctxnet, cfg.encoder, cfg.trainer)
        return {ctxnet_cache_tag(cfg, params, None, name) for name in ("dwt", "td")}

    assert len(tags("ctxnet")) == 2
    assert len(tags("ctxnet_auto")) == 1


def test_a_network_key_at_its_default_does_not_change_the_cache_tag():
    """Only the keys that differ from conf/model/ctxnet.yaml count, so a key added there
    later (at the estimator's default) keeps every cache; another value is another tag."""
    from omegaconf import OmegaConf, open_dict

    from benchmarks.ctxnet import compose_setting, ctxnet_cache_tag
    from ctxnet.jobs import network_params

    def tag(overrides, drop=None):
        cfg = compose_setting("synthetic", ["model@networks.ctxnet=ctxnet_auto", *overrides])
        if drop is not None:  # as if the key did not exist yet
            with open_dict(cfg):
                OmegaConf.to_container(cfg)  # resolvable before the key goes
                del cfg.networks.ctxnet[drop]
        params = network_params(cfg.networks.ctxnet, cfg.encoder, cfg.trainer)
        return ctxnet_cache_tag(cfg, params, None, "dwt")

    base = tag([])
    assert tag([], drop="input_criterion") == base == tag(["networks.ctxnet.patience=25"])
    assert tag(["networks.ctxnet.patience=30"]) != base
    assert tag([], drop="dense_step") != base  # ctxnet_auto's own value: it counts


def test_the_ctxnet_benchmark_refuses_zero_folds(monkeypatch, capsys):
    status, _, err = ctxnet_benchmark(monkeypatch, capsys, "--settings", "synthetic",
                                      "--folds", "0", "--skip-timing")
    assert status == 2 and "--folds 0: give a number of outer folds >= 1" in err


@pytest.mark.parametrize("module, argv, message", [
    ("benchmarks.protocol", ["--ref-folds", "0"], "--ref-folds 0: give 1-10 of the 10 outer"),
    ("benchmarks.protocol", ["--ref-folds", "12"], "--ref-folds 12: give 1-10"),
    ("benchmarks.optimisers", ["--robustness", "-1"], "--robustness -1: give a number of "
                                                      "weight matrices >= 0")])
def test_the_other_benchmarks_refuse_a_bad_count_before_their_runs(module, argv, message,
                                                                   monkeypatch, capsys):
    """They used to run their expensive part first, then fail on the count."""
    import importlib

    main = importlib.import_module(module).main
    monkeypatch.setattr(sys, "argv", [module, *argv])
    with pytest.raises(SystemExit) as stop:
        main(argv) if module.endswith("optimisers") else main()
    assert stop.value.code == 2 and message in capsys.readouterr().err


def test_the_baseline_covers_every_feature_set_the_project_offers():
    # The goal's baseline is the best pair over every set offered; before session 30 the
    # default list was written out and lacked td_pattern.
    from hydra import initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    from benchmarks.ctxnet import offered_feature_sets

    with initialize_config_module("ctxnet.conf", version_base="1.3"):
        hydra_view = GlobalHydra.instance().config_loader().get_group_options("features")
    assert offered_feature_sets() == sorted(hydra_view)
    assert {"dwt", "td", "dwt_td", "tdpsd", "td_tdpsd", "td_pattern"} <= set(hydra_view)

