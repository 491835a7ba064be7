"""The compiled kernels' own pieces: the minimum-norm AR fallback and the no-cache fallback."""

from __future__ import annotations

import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from ctxnet.features import _kernels

FEATURES_DIR = Path(__file__).resolve().parents[1] / "ctxnet" / "features"


def random_psd(rng, q, rank):
    """A symmetric PSD matrix of the given rank, kept eigenvalues in [1e-2, 1e2]."""
    Q, _ = np.linalg.qr(rng.standard_normal((q, q)))
    lam = np.zeros(q)
    lam[:rank] = 10.0 ** rng.uniform(-2, 2, rank)
    A = (Q * lam) @ Q.T
    return (A + A.T) / 2


@pytest.mark.parametrize("q", [2, 4, 7])
def test_jacobi_eigh_diagonalises(q):
    rng = np.random.default_rng(q)
    for rank in range(1, q + 1):
        A = random_psd(rng, q, rank)
        D = A.copy()
        V = _kernels._jacobi_eigh(D)
        np.testing.assert_allclose(V.T @ V, np.eye(q), atol=1e-14)
        np.testing.assert_allclose(V @ np.diag(np.diag(D)) @ V.T, A, atol=1e-13)
        np.testing.assert_allclose(np.sort(np.diag(D)), np.linalg.eigvalsh(A), atol=1e-13)


@pytest.mark.parametrize("q", [2, 4, 7])
def test_min_norm_is_numpy_pinv(q):
    """The fallback for collinear lags equals np.linalg.pinv(G, 1e-12, hermitian=True) @ g."""
    rng = np.random.default_rng(10 + q)
    for rank in range(1, q + 1):
        G = random_psd(rng, q, rank)
        g = rng.standard_normal(q)
        # _min_norm takes G as (m, s, U) and g as (s_0, U_0k): pack them.
        U = G.copy()
        U[0, 1:] = g[1:]
        s = G[0].copy()
        s[0] = g[0]
        beta = np.empty(q)
        _kernels._min_norm(U, s, G[0, 0], beta)
        expected = np.linalg.pinv(G, rcond=_kernels.PINV_RCOND, hermitian=True) @ g
        np.testing.assert_allclose(beta, expected, rtol=1e-9, atol=1e-12)


def test_runs_without_a_writable_cache(tmp_path):
    """A read-only install with no writable user cache compiles without caching, silently."""
    package = tmp_path / "ro_features"
    shutil.copytree(FEATURES_DIR, package, ignore=shutil.ignore_patterns("__pycache__"))
    (package / "__pycache__").write_text("")  # a file: no cache directory can be made here
    env = {k: v for k, v in os.environ.items() if not k.startswith("NUMBA_")}
    env["XDG_CACHE_HOME"] = os.devnull + "/cache"  # nor in the user's cache
    env["PYTHONDONTWRITEBYTECODE"] = "1"
    script = textwrap.dedent(
        """
        import warnings
        warnings.simplefilter("error")
        import numpy as np
        from ro_features import TimeDomainFeatures, _kernels
        assert type(_kernels.td_features._cache).__name__ == "NullCache"
        X = np.random.default_rng(0).standard_normal((2, 50, 3))
        out = TimeDomainFeatures().fit_transform(X).reshape(2, 3, 4)
        np.testing.assert_allclose(out[..., 0], np.abs(X).mean(axis=1), rtol=1e-12)
        print("ok")
        """
    )
    done = subprocess.run(
        [sys.executable, "-c", script],
        cwd=tmp_path,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "ok" and not done.stderr
