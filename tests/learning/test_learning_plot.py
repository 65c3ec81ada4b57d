"""``platform plot``: one PNG per figure, and ``losses.png`` with a panel for each loss some run logged (the
goal-heading panel only when a run has that loss)."""

import matplotlib.image

from ovnav.learning.plot_cli import draw

COLUMNS = ("update", "env_steps", "train/success", "train/spl", "train/collisions", "lambda", "entropy", "entropy_ema",
           "loss/ppo_actor", "loss/value", "loss/dagger", "loss/seg")


def write_run(run_dir, extra_columns=()):
    run_dir.mkdir()
    columns = COLUMNS + tuple(extra_columns)
    rows = [",".join(columns)] + [",".join(str(0.1 * (i + 1) + j) for j in range(len(columns))) for i in range(3)]
    (run_dir / "metrics.csv").write_text("\n".join(rows) + "\n")
    return run_dir


def losses_width_px(tmp_path, name, runs):
    written = draw(runs, tmp_path / name)
    assert sorted(p.name for p in written) == sorted(
        ["success_rate.png", "spl.png", "collisions.png", "ppo_ratio.png", "entropy.png", "losses.png"])
    return matplotlib.image.imread(written[-1]).shape[1]


def test_losses_figure_has_a_goal_heading_panel_only_when_a_run_logged_it(tmp_path):
    plain = write_run(tmp_path / "plain")
    heading = write_run(tmp_path / "heading", ["loss/goal_heading", "replay/goal_heading_loss"])
    four = losses_width_px(tmp_path, "four", [plain])
    five = losses_width_px(tmp_path, "five", [plain, heading])
    assert four == 4 * 4 * 110 and five == 5 * 4 * 110  # 4 inches a panel at 110 dpi
