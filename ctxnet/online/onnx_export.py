"""CtxNet to ONNX, and an onnxruntime box scorer with the decisions of torch.

:func:`export_onnx` writes the network of a fitted ``CtxNetClassifier`` as an ONNX graph:
input ``z`` (the network's input, i.e. objects after the classifier's own preprocessing,
float32, any batch size) -> encoder -> masked heads -> softmax -> output ``proba`` ``(n,
n_boxes, C)``, exactly 0 outside each box. ``CtxNetClassifier`` standardises inside its
network, so the graph carries the fitted scaling; preprocessing a classifier does outside
its network (a ``preprocess`` method) stays in numpy as the classifier's own code
(:func:`network_inputs`), so the ONNX path cannot drift from the torch one. :class:`OnnxScorer`
runs the graph with onnxruntime (CPU, one thread) behind the controller's scorer
interface: ``Controller(recognizer, features,
scorer=OnnxScorer.from_recognizer(recognizer))`` makes the decisions of the torch
recognizer, with probabilities equal up to float32 rounding inside the network (so a
near-tie, two classes within ~1e-6, may go the other way; so may a batch against a single
window in torch itself).

Needs the ``onnx`` package (export) and ``onnxruntime`` (scoring). The TorchScript-based
exporter is used (``dynamo=False``): unlike torch's new default exporter it needs no
``onnxscript``, and it handles CtxNet's layers; ``torch.onnx`` warns that it is
deprecated, which is silenced.
"""

from __future__ import annotations

import inspect
import io
import warnings

import numpy as np

from ctxnet.online.scorers import BoxProbaScorer

OPSET = 17


def network_inputs(recognizer, X) -> np.ndarray:
    """The network's input for objects ``X``: the classifier's own preprocessing.

    ``recognizer.preprocess(X)`` where it has one, else the float32 objects themselves.
    ``CtxNetClassifier.preprocess`` gives the features it computes from windows itself
    (``features``), or ``X`` as given; it standardises inside its network, so the export
    carries the scaling.
    """
    if hasattr(recognizer, "preprocess"):
        return np.asarray(recognizer.preprocess(X), dtype=np.float32)
    return np.ascontiguousarray(X, dtype=np.float32)


def _proba_module(network):
    import torch
    from torch import nn

    class ProbaNet(nn.Module):
        """The network, then the softmax over each box's masked logits."""

        def __init__(self, network):
            super().__init__()
            self.network = network

        def forward(self, z):
            return torch.softmax(self.network(z), dim=-1)

    return ProbaNet(network).eval()


def export_onnx(recognizer, path=None, opset: int = OPSET) -> bytes:
    """The ONNX model of a fitted ``CtxNetClassifier``'s network (also written to ``path``).

    Raises
    ------
    TypeError
        If the recognizer has no fitted torch network (``network_``, ``input_shape_``).
    """
    import torch

    if not (hasattr(recognizer, "network_") and hasattr(recognizer, "input_shape_")):
        raise TypeError(f"{type(recognizer).__name__} has no fitted torch network to export "
                        "(network_, input_shape_)")
    network = recognizer.network_
    was_training = network.training
    dummy = torch.zeros((1, *recognizer.input_shape_), dtype=torch.float32)
    # torch >= 2.9 defaults to the dynamo exporter (which needs onnxscript); older ones
    # have only the TorchScript one and no such argument.
    switch = "dynamo" in inspect.signature(torch.onnx.export).parameters
    kwargs = {"dynamo": False} if switch else {}
    buffer = io.BytesIO()
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # the exporter's deprecation and tracer notes
            torch.onnx.export(_proba_module(network), (dummy,), buffer, input_names=["z"],
                              output_names=["proba"], opset_version=opset,
                              dynamic_axes={"z": {0: "n"}, "proba": {0: "n"}}, **kwargs)
    finally:
        network.train(was_training)
    model = buffer.getvalue()
    if path is not None:
        with open(path, "wb") as handle:
            handle.write(model)
    return model


class OnnxScorer(BoxProbaScorer):
    """Box scorer running an exported network with onnxruntime.

    Parameters
    ----------
    onnx_model : bytes
        A model from :func:`export_onnx`.
    recognizer : fitted CtxNetClassifier
        Gives the box classes and the preprocessing (:func:`network_inputs`).
    threads : int
        onnxruntime's intra-op threads (1: lowest latency for these small graphs).

    Raises
    ------
    ValueError
        If the graph does not make ``recognizer``'s decisions (the export of another fit):
        checked on a probe batch against the torch network, to 1e-4 in probability.
    """

    def __init__(self, onnx_model: bytes, recognizer, threads: int = 1):
        import onnxruntime as ort

        options = ort.SessionOptions()
        options.intra_op_num_threads = int(threads)
        options.inter_op_num_threads = 1
        self.onnx_model = bytes(onnx_model)
        self.recognizer = recognizer
        self.session = ort.InferenceSession(self.onnx_model, options,
                                            providers=["CPUExecutionProvider"])
        self._input = self.session.get_inputs()[0].name
        self._check_belongs(recognizer)
        super().__init__(self._run, recognizer.bound_.box_classes)

    def _check_belongs(self, recognizer) -> None:
        """Refuse a graph whose probabilities differ from the recognizer's network."""
        import torch

        from ctxnet.models.network import batched_logits

        probe = np.random.default_rng(0).standard_normal(
            (4, *recognizer.input_shape_)).astype(np.float32)
        expected = torch.softmax(batched_logits(recognizer.network_, probe), dim=-1).numpy()
        try:
            got = self.session.run(None, {self._input: probe})[0]
        except Exception as exc:  # onnxruntime's shape errors are of its own classes
            raise ValueError(f"the ONNX model takes no input of this recognizer's shape "
                             f"{tuple(recognizer.input_shape_)} ({type(exc).__name__}); it "
                             "belongs to another fit: export it again") from None
        if got.shape != expected.shape or not np.allclose(got, expected, atol=1e-4):
            gap = (float(np.abs(got - expected).max()) if got.shape == expected.shape
                   else f"shape {got.shape} vs {expected.shape}")
            raise ValueError(f"the ONNX model does not make this recognizer's decisions "
                             f"(probabilities differ by {gap}); it belongs to another fit: "
                             "export it again")

    def _run(self, X) -> np.ndarray:
        return self.session.run(None, {self._input: network_inputs(self.recognizer, X)})[0]

    @classmethod
    def from_recognizer(cls, recognizer, threads: int = 1) -> OnnxScorer:
        """Export ``recognizer``'s network and score with onnxruntime."""
        return cls(export_onnx(recognizer), recognizer, threads)
