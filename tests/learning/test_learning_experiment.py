"""The experiment's statistics and observation ablation (the training/eval loop is exercised by hand)."""

import numpy as np
from scipy.stats import ttest_ind

from ovnav.learning.experiment_cli import AblatedObservation, t_tests, write_table


def _seed(sr, spl, col):
    return {"val_unseen": {"sr": sr, "spl": spl, "collisions": col, "episodes": 10}}


def test_one_sided_t_tests_follow_the_pair_direction(tmp_path):
    per_seed = {"ealm": [_seed(0.6, 0.3, 5), _seed(0.62, 0.31, 6), _seed(0.64, 0.33, 4)],
                "dagrl": [_seed(0.40, 0.2, 20), _seed(0.42, 0.21, 22), _seed(0.41, 0.19, 21)]}
    rows = {(r["pair"], r["metric"]): r for r in t_tests(per_seed, ["ealm>dagrl", "dagrl>ealm"], ["val_unseen"])}
    expected = ttest_ind([0.6, 0.62, 0.64], [0.40, 0.42, 0.41], alternative="greater").pvalue
    assert rows[("ealm>dagrl", "sr")]["p_value"] == expected and rows[("ealm>dagrl", "sr")]["significant_0.05"]
    assert rows[("ealm>dagrl", "collisions")]["alternative"] == "less"
    assert rows[("ealm>dagrl", "collisions")]["p_value"] < 0.01
    assert rows[("dagrl>ealm", "sr")]["p_value"] > 0.99
    write_table({"splits": ["val_unseen"], "per_seed": per_seed, "t_tests": list(rows.values()),
                 "ablation": {"mask+text": [per_seed["ealm"][0]["val_unseen"]]}, "ablation_split": "val_unseen"},
                tmp_path / "table.md")
    text = (tmp_path / "table.md").read_text()
    assert "| ealm | val_unseen | 0.620 +- 0.020 |" in text and "ealm>dagrl" in text and "mask+text" in text


class _Recorder:
    def reset(self):
        pass

    def act(self, obs, env):
        self.seen = obs
        return 0


def test_ablation_zeroes_the_other_goal_input():
    obs = {"goal_embedding": np.ones(4, np.float32), "goal_mask": np.ones((3, 3), np.uint8)}
    for mode, zeroed, kept in (("mask", "goal_embedding", "goal_mask"), ("text", "goal_mask", "goal_embedding")):
        rec = _Recorder()
        AblatedObservation(rec, mode).act(obs, None)
        assert not rec.seen[zeroed].any() and rec.seen[kept].all()
    rec = _Recorder()
    AblatedObservation(rec, "mask+text").act(obs, None)
    assert rec.seen is obs
