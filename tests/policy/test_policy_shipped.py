"""The shipped policy (``policies/ovsegdt``): it loads without unpickling, is the cpu-small network
with the bump, goal-depth, free-space and quadrant-image inputs, the 200-step window, the arrival STOP and the depth
explorer that its card describes, and is what ``platform run`` and ``platform eval`` use when no --policy is given."""

import dataclasses
import json

from ovnav.cli import main
from ovnav.paths import DEFAULT_POLICY, POLICIES_DIR, resolve_policy_path
from ovnav.policy.checkpoint import load_checkpoint
from ovnav.policy.config import preset

SHIPPED = POLICIES_DIR / DEFAULT_POLICY


def test_shipped_policy_loads_and_has_a_filled_card():
    checkpoint = load_checkpoint(SHIPPED)
    assert checkpoint.config == dataclasses.replace(preset("cpu-small"), bump_input=True, goal_depth_input=True,
                                                    free_space_input=True, image_regions=True, context=200,
                                                    arrival_stop_m=1.0, explore_until_seen=True)
    history = checkpoint.metadata["stop_logit_offsets"]
    assert [(entry["offset"], entry.get("arrival_stop_m"), entry.get("explore_until_seen")) for entry in history] == [
        (2.5, None, None), (0.0, 1.0, None), (0.0, 1.0, True)]
    assert checkpoint.metadata["steps"] > 0 and checkpoint.metadata["algorithm"].startswith("ealm")
    card = (SHIPPED / "MODEL_CARD.md").read_text(encoding="utf-8")
    assert "val_unseen" in card and "<" not in card.replace("<=", "").replace("<-", "")  # every field filled
    assert resolve_policy_path(DEFAULT_POLICY) == SHIPPED


def test_the_previous_weights_ship_as_ovsegdt_stage7_for_runs_without_depth():
    checkpoint = load_checkpoint(resolve_policy_path("ovsegdt-stage7"))
    assert checkpoint.config == dataclasses.replace(preset("cpu-small"), bump_input=True)
    assert not checkpoint.config.goal_depth_input and checkpoint.metadata["steps"] == 485_600
    card = (POLICIES_DIR / "ovsegdt-stage7" / "MODEL_CARD.md").read_text(encoding="utf-8")
    assert "no depth image" in card and "../ovsegdt/MODEL_CARD.md" in card


def test_the_previous_default_ships_as_ovsegdt_stage17_the_same_network_before_stages_28_35():
    checkpoint = load_checkpoint(resolve_policy_path("ovsegdt-stage17"))
    shipped = load_checkpoint(SHIPPED)
    assert checkpoint.config == dataclasses.replace(shipped.config, arrival_stop_m=None, free_space_input=False,
                                                    explore_until_seen=False)
    assert checkpoint.metadata["steps"] == 760_000 and shipped.metadata["steps"] == 846_400
    assert [stage["stage"] for stage in shipped.metadata["stages"]][-4:] == [17, 28, 29, 35]
    assert "expert-scan-inner" in shipped.metadata["data"] and "expert-scan-inner" not in checkpoint.metadata["data"]
    card = (POLICIES_DIR / "ovsegdt-stage17" / "MODEL_CARD.md").read_text(encoding="utf-8")
    assert "the default until session 23" in card and "../ovsegdt/MODEL_CARD.md" in card
    assert resolve_policy_path(DEFAULT_POLICY) != resolve_policy_path("ovsegdt-stage17")


def test_platform_run_drives_with_the_shipped_policy_by_default(tmp_path, capsys):
    assert main(["run", "--backend", "sim", "--scene", "studio", "--goal", "bed", "--max-steps", "12",
                 "--topdown", str(tmp_path / "top.png"), "--quiet", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["policy"] == DEFAULT_POLICY
    assert sum(summary["action_counts"].values()) >= 1
