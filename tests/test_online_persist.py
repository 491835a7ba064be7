"""Saving and loading controllers; CtxNet in the controller, exported to ONNX."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from ctxnet.online import Controller, ControllerFileError
from ctxnet.recognizers import ContextRecognizer
from tests.test_online_fixtures import (
    FS,
    build_stream,
    contraction,
    enter,
    keys,
    make_controller,
    rest,
    run,
    structure,
    synthetic,
)

STREAM = [("rest", 1200), (3, 1800), ("rest", 1200), (1, 700), ("rest", 1200), (4, 1800),
          ("rest", 1200), (0, 1800), ("rest", 1200)]


def test_saved_and_loaded_controller_behaves_identically(tmp_path):
    controller = make_controller("svl", reject_below=0.3, combine="vote", fold_linear=True,
                                 detector={"timeout_s": 1.2, "on_ratio": 2.5})
    stream, _ = build_stream(STREAM)
    folder = controller.save(tmp_path / "ctl")
    doc = json.loads((folder / "controller.json").read_text())
    assert doc["binding"] == list(controller.recognizer.binding_)
    assert doc["thresholds"] == list(controller.thresholds)
    assert doc["detector"]["timeout_s"] == 1.2 and doc["settings"]["combine"] == "vote"
    expected = run(controller, stream)
    loaded = Controller.load(folder)
    assert loaded.state == [0] and loaded.thresholds == controller.thresholds
    assert type(loaded.scorer) is type(controller.scorer)
    assert keys(run(loaded, stream)) == keys(expected)
    loaded.reset()  # and again, after a reset
    assert keys(run(loaded, stream, chunk=333)) == keys(expected)


def test_loading_bad_folders_names_the_file(tmp_path):
    folder = make_controller("nb").save(tmp_path / "ctl")
    with pytest.raises(ControllerFileError, match="nowhere.*controller.json: missing"):
        Controller.load(tmp_path / "nowhere")
    doc = json.loads((folder / "controller.json").read_text())
    for broken, message in ((dict(doc, version=99), "format version 99"),
                            (dict(doc, format="other"), "not a ctxnet-controller file")):
        bad = tmp_path / message.split()[-1]
        shutil.copytree(folder, bad)
        (bad / "controller.json").write_text(json.dumps(broken))
        with pytest.raises(ControllerFileError, match=f"{bad}.*{message}"):
            Controller.load(bad)
    (folder / "controller.json").write_text(json.dumps(doc)[:40])
    with pytest.raises(ControllerFileError, match="controller.json: not a readable"):
        Controller.load(folder)
    (folder / "controller.json").write_text(json.dumps(doc))
    (folder / "model.joblib").write_bytes(b"\x80\x04 certainly not a pickle")
    with pytest.raises(ControllerFileError, match="model.joblib: unreadable or corrupt"):
        Controller.load(folder)


@pytest.mark.parametrize("path, value, message", [
    (("calibration", "scale"), [-1.0] * 8, r"calibration.scale=\(-1.0, .*must be finite"),
    (("calibration", "scale"), ["nan"] * 8, r"calibration.scale=\(nan, .*must be finite"),
    (("calibration", "mean"), 0.0, r"calibration.mean=0.0: must be finite and > 0"),
    (("calibration", "n_samples"), "many", r"calibration: a value is not a number"),
    (("detector", "on_ratio"), 1.0, r"detector thresholds need 0 < off_ratio < on_ratio"),
    (("settings", "temperature"), -1.0, r"temperature must be > 0"),
])
def test_tampered_controller_values_are_refused_naming_file_and_key(tmp_path, path, value,
                                                                   message):
    folder = make_controller("nb").save(tmp_path / "ctl")
    original = (folder / "controller.json").read_text()
    doc = json.loads(original)
    doc[path[0]][path[1]] = value
    (folder / "controller.json").write_text(json.dumps(doc))
    with pytest.raises(ControllerFileError, match=rf"{folder / 'controller.json'}: {message}"):
        Controller.load(folder)
    doc = json.loads(original)
    del doc["calibration"]["mean"]
    (folder / "controller.json").write_text(json.dumps(doc))
    with pytest.raises(ControllerFileError, match="calibration has no key 'mean'"):
        Controller.load(folder)


def test_files_of_different_controllers_are_not_mixed(tmp_path):
    _, _, windows, features, X = synthetic()
    other = ContextRecognizer(structure(), "nb", binding="random", random_state=7).fit(X, windows.y)
    a = make_controller("nb").save(tmp_path / "a")
    b = Controller(other, features, fs=FS).calibrate(np.ones((600, 8))).save(tmp_path / "b")
    assert json.loads((a / "controller.json").read_text())["binding"] != list(other.binding_)
    shutil.copy(b / "model.joblib", a / "model.joblib")
    with pytest.raises(ControllerFileError, match="belong to different controllers"):
        Controller.load(a)


# -- CtxNet --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def ctxnet():
    pytest.importorskip("torch")
    from ctxnet.models import CtxNetClassifier

    _, _, windows, _, X = synthetic()
    return CtxNetClassifier(structure(), "mlp", encoder_params={"hidden": (64, 64)},
                            max_epochs=8, patience=None, random_state=0).fit(X, windows.y)


def ctxnet_controller(recognizer, **params):
    base = make_controller("nb")  # the same rest calibration
    return Controller(recognizer, synthetic()[3], fs=FS, calibration=base.calibration, **params)


def test_ctxnet_single_window_decisions_equal_its_box_predictions(ctxnet):
    controller = ctxnet_controller(ctxnet)
    _, _, windows, _, X = synthetic()
    predictions = ctxnet.box_predictions(X[::4])
    for box in range(len(structure().boxes)):
        enter(ctxnet, box)
        got = [controller.decide_segment(w, apply=False).predicted_class for w in windows.X[::4]]
        np.testing.assert_array_equal(got, predictions[box])


def test_onnx_decisions_equal_torch(ctxnet, tmp_path):
    pytest.importorskip("onnx", reason="the ONNX exporter needs the onnx package")
    pytest.importorskip("onnxruntime")
    from ctxnet.online.onnx_export import OnnxScorer, export_onnx

    scorer = OnnxScorer(export_onnx(ctxnet, tmp_path / "ctxnet.onnx"), ctxnet)
    assert (tmp_path / "ctxnet.onnx").stat().st_size > 0
    X = synthetic()[4]
    torch_p, onnx_p = ctxnet.box_proba(X), scorer.proba(X)
    np.testing.assert_allclose(onnx_p, torch_p, atol=1e-5)
    np.testing.assert_array_equal(onnx_p.argmax(axis=-1), torch_p.argmax(axis=-1))
    stream, _ = build_stream(STREAM)
    torch_events = run(ctxnet_controller(ctxnet), stream)
    onnx_controller = ctxnet_controller(ctxnet, scorer=scorer)
    onnx_events = run(onnx_controller, stream)
    assert len(torch_events) > 10
    assert keys(onnx_events, confidence=False) == keys(torch_events, confidence=False)
    np.testing.assert_allclose([e.confidence or 0 for e in onnx_events],
                               [e.confidence or 0 for e in torch_events], atol=1e-5)
    # Saved with its ONNX model, reloaded: the same behaviour.
    folder = onnx_controller.save(tmp_path / "ctl")
    assert json.loads((folder / "controller.json").read_text())["scorer"] == "onnx"
    loaded = Controller.load(folder)
    assert type(loaded.scorer) is OnnxScorer
    assert keys(run(loaded, stream)) == keys(onnx_events)
    # model.onnx of another fit: refused by its hash, and (a folder saved before the hash)
    # by the probe batch, which loaded it and decided from the other network's weights
    from ctxnet.models import CtxNetClassifier

    _, _, windows, _, X = synthetic()
    other = CtxNetClassifier(structure(), "mlp", encoder_params={"hidden": (8,)}, max_epochs=1,
                             patience=None, random_state=5).fit(X, windows.y)
    (folder / "model.onnx").write_bytes(export_onnx(other))
    with pytest.raises(ControllerFileError, match=r"model.onnx: not the network saved with "
                                                  r".*controller.json \(its SHA-256 differs\)"):
        Controller.load(folder)
    doc = json.loads((folder / "controller.json").read_text())
    del doc["onnx_sha256"]
    (folder / "controller.json").write_text(json.dumps(doc))
    with pytest.raises(ControllerFileError, match=r"model.onnx: cannot be loaded .*does not "
                                                  r"make this recognizer's decisions"):
        Controller.load(folder)


@pytest.mark.parametrize("hybrid", [False, True])
def test_onnx_of_a_ctxnet_computing_its_own_features_equals_torch(hybrid):
    """The exported graph takes the features (and the hybrid's window columns) that CtxNet
    computes from the windows itself; the scorer hands it those, not the windows."""
    pytest.importorskip("onnx", reason="the ONNX exporter needs the onnx package")
    pytest.importorskip("onnxruntime")
    from sklearn.pipeline import FeatureUnion

    from ctxnet.features import RawWindow, TimeDomainFeatures
    from ctxnet.models import CtxNetClassifier
    from ctxnet.online.onnx_export import OnnxScorer

    windows = synthetic()[2]
    features, params = TimeDomainFeatures(), {"encoder_params": {"hidden": [16]}}
    if hybrid:
        features = FeatureUnion([("td", features), ("raw", RawWindow())])
        params = {"encoder": "hybrid", "encoder_params": {
            "features": {"hidden": [16]}, "window": {"channels": [4, 8], "out_dim": 8}}}
    clf = CtxNetClassifier(structure(), features=features, max_epochs=2, patience=None,
                           random_state=0, **params).fit(windows.X, windows.y)
    scorer = OnnxScorer.from_recognizer(clf)
    X = windows.X[::5]
    np.testing.assert_allclose(scorer.proba(X), clf.box_proba(X), atol=1e-5)


def test_rest_veto_works_for_ctxnet_as_for_scikit_learn(ctxnet):
    from tests.test_online_rejection import veto

    stream = np.concatenate([rest(1500, seed=1), contraction(2, 1200), rest(1500, seed=2),
                             rest(1500, seed=3) * 2.5, rest(1500, seed=4), contraction(4, 1200),
                             rest(1500, seed=5)])
    sensitive = {"on_ratio": 1.3, "off_ratio": 1.1, "timeout_s": 1.0}
    for recognizer in (ctxnet, make_controller("nb").recognizer):
        controller = Controller(recognizer, synthetic()[3], fs=FS, veto=veto(),
                                detector=sensitive).calibrate(rest(3000, seed=99))
        events = run(controller, stream)
        starts = [e.start for e in events if e.kind == "decision"]
        assert len(starts) == 2 and 1500 <= starts[0] < 2700 and 7200 <= starts[1] < 8400
        vetoed = [e for e in events if e.kind == "vetoed"]
        assert vetoed and all(4200 <= e.start < 5700 for e in vetoed)  # the loud rest


def test_a_sampling_rate_the_model_was_not_fitted_at_is_refused(tmp_path):
    with pytest.raises(ValueError, match=r"fitted on windows of 500 samples, but window_ms=500 "
                                         r"at fs=2000 Hz gives 1000: is fs"):
        Controller(make_controller("nb").recognizer, synthetic()[3], fs=2000.0)
    folder = make_controller("nb").save(tmp_path / "ctl")
    doc = json.loads((folder / "controller.json").read_text())
    doc["settings"]["fs"] = 2000.0
    (folder / "controller.json").write_text(json.dumps(doc))
    with pytest.raises(ControllerFileError, match=r"controller.json: the model was fitted on "
                                                  r"windows of 500 samples"):
        Controller.load(folder)


def test_a_reversed_or_fortran_ordered_float32_input_gives_the_same_decisions(ctxnet):
    """float32 objects were handed to torch as they were: a reversed array raised
    (negative strides) and a Fortran-ordered one rounded differently."""
    _, _, _, _, X = synthetic()
    X = np.asarray(X[:40], dtype=np.float32)
    expected = ctxnet.box_proba(X)
    np.testing.assert_array_equal(ctxnet.box_proba(X[::-1])[::-1], expected)
    np.testing.assert_array_equal(ctxnet.box_proba(np.asfortranarray(X)), expected)
    np.testing.assert_array_equal(ctxnet.predict(X[::-1])[::-1], ctxnet.predict(X))
