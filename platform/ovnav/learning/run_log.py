"""Per-update training logs: ``metrics.csv`` and TensorBoard event files in the run directory.

The CSV has one row per update with a fixed column set (written in the header of the first row);
resuming drops rows newer than the checkpoint so the file always matches the run's history.
"""

import csv
import math
from collections import deque
from pathlib import Path

METRICS_CSV = "metrics.csv"
TENSORBOARD_DIR = "tb"


class EpisodeWindow:
    """Success, SPL and collisions of the last ``size`` finished episodes (Table B window: 50)."""

    def __init__(self, size: int):
        self.episodes: deque = deque(maxlen=size)
        self.total = 0

    def add(self, success: float, spl: float, collisions: float) -> None:
        self.episodes.append((float(success), float(spl), float(collisions)))
        self.total += 1

    def summary(self) -> dict[str, float]:
        if not self.episodes:
            nan = float("nan")
            return {"train/success": nan, "train/spl": nan, "train/collisions": nan, "train/episodes": 0}
        n = len(self.episodes)
        sums = [sum(e[i] for e in self.episodes) for i in range(3)]
        return {"train/success": sums[0] / n, "train/spl": sums[1] / n, "train/collisions": sums[2] / n,
                "train/episodes": self.total}

    def state_dict(self) -> dict:
        return {"episodes": [list(e) for e in self.episodes], "total": self.total}

    def load_state_dict(self, state: dict) -> None:
        self.episodes.clear()
        self.episodes.extend(tuple(e) for e in state["episodes"])
        self.total = int(state["total"])


class RunLogger:
    """Appends one row per update to CSV and TensorBoard (rank 0 only)."""

    def __init__(self, run_dir: Path, resumed_at: tuple[int, int] | None = None):
        """``resumed_at`` = (update, env_steps) of the checkpoint a resumed run continues from."""
        from torch.utils.tensorboard import SummaryWriter

        self.csv_path = Path(run_dir) / METRICS_CSV
        self.columns: list[str] | None = None
        if resumed_at is not None and self.csv_path.exists():
            self._truncate_after(resumed_at[0])
        elif self.csv_path.exists():
            self.csv_path.unlink()
        purge = None if resumed_at is None else resumed_at[1] + 1
        self.writer = SummaryWriter(str(Path(run_dir) / TENSORBOARD_DIR), purge_step=purge)

    def _truncate_after(self, update: int) -> None:
        with open(self.csv_path, newline="", encoding="utf-8") as f:
            rows = list(csv.DictReader(f))
        if not rows:
            return
        self.columns = list(rows[0].keys())
        kept = [r for r in rows if int(r["update"]) <= update]
        tmp = self.csv_path.with_suffix(".tmp")
        with open(tmp, "w", newline="", encoding="utf-8") as f:
            w = csv.DictWriter(f, fieldnames=self.columns)
            w.writeheader()
            w.writerows(kept)
        tmp.replace(self.csv_path)

    def log(self, update: int, env_steps: int, values: dict[str, float]) -> None:
        row = {"update": update, "env_steps": env_steps, **values}
        if self.columns is None:
            self.columns = list(row.keys())
            with open(self.csv_path, "w", newline="", encoding="utf-8") as f:
                csv.DictWriter(f, fieldnames=self.columns).writeheader()
        with open(self.csv_path, "a", newline="", encoding="utf-8") as f:
            csv.DictWriter(f, fieldnames=self.columns, extrasaction="ignore").writerow(
                {k: row.get(k, "") for k in self.columns})
        for key, value in values.items():
            if isinstance(value, (int, float)) and not math.isnan(float(value)):
                self.writer.add_scalar(key, value, global_step=env_steps)
        self.writer.flush()

    def close(self) -> None:
        self.writer.close()


def read_metrics(run_dir: Path) -> dict[str, list[float]]:
    """``metrics.csv`` of a run as columns of floats (NaN for empty cells)."""
    path = Path(run_dir) / METRICS_CSV
    with open(path, newline="", encoding="utf-8") as f:
        rows = list(csv.DictReader(f))
    columns: dict[str, list[float]] = {k: [] for k in (rows[0].keys() if rows else [])}
    for r in rows:
        for k, v in r.items():
            columns[k].append(float(v) if v not in ("", None) else float("nan"))
    return columns
