"""Data + feature summary of a dataset: ``python -m ctxnet.jobs.summary [data=...]``.

For each selected subject: windows per class, the feature-matrix shape and the feature
throughput. It is the quickest check that a dataset is read as intended.
"""

from __future__ import annotations

import time

import hydra
from hydra.utils import instantiate
from omegaconf import DictConfig

from ctxnet.jobs.errors import entry_point, report_user_errors


def summarise(source, extractor) -> list[dict]:
    """One row per subject: counts per class, feature shape, windows per second.

    The extractor runs once on a few windows before the timing, so that one-off costs (the
    kernels' first compilation) are not charged to the first subject's throughput."""
    windows = source.windows()
    extractor.fit(windows.X[:2]).transform(windows.X[:2])
    rows = []
    for subject in windows.subjects:
        part = windows.for_subject(subject)
        start = time.perf_counter()
        features = extractor.fit(part.X).transform(part.X)
        seconds = time.perf_counter() - start
        rows.append({
            "subject": subject,
            "counts": part.counts(),
            "window_shape": tuple(part.X.shape[1:]),
            "feature_shape": tuple(features.shape),
            "windows_per_s": len(part) / max(seconds, 1e-9),
        })
    return rows


def format_summary(name: str, fs: float, class_names: list[str], rows: list[dict]) -> str:
    """Markdown table of :func:`summarise` rows."""
    header = ["subject", *class_names, "windows x samples x channels", "features", "windows/s"]
    lines = [f"dataset {name} ({fs:g} Hz)", "", "| " + " | ".join(header) + " |",
             "|" + "---|" * len(header)]
    for row in rows:
        n = sum(row["counts"].values())
        cells = [row["subject"], *(str(row["counts"][c]) for c in class_names),
                 " x ".join(map(str, (n, *row["window_shape"]))),
                 " x ".join(map(str, row["feature_shape"])), f"{row['windows_per_s']:,.0f}"]
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


@hydra.main(version_base="1.3", config_path="pkg://ctxnet.conf", config_name="summary")
@report_user_errors
def hydra_main(cfg: DictConfig) -> None:
    source = instantiate(cfg.data)
    extractor = instantiate(cfg.features)
    rows = summarise(source, extractor)
    print(format_summary(source.name, source.fs, list(rows[0]["counts"]), rows))


main = entry_point(hydra_main, "summary")  # the console script (pyproject) and python -m

if __name__ == "__main__":
    main()
