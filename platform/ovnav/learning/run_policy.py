"""A run's latest training checkpoint as a policy checkpoint, while the run goes on or after it stopped.

``platform train`` writes ``RUN_DIR/policy/`` only when it finishes; ``policy_from_run`` turns the last
``checkpoint.pt`` (every ``--checkpoint-every`` updates) into the same kind of directory, so a run in
progress can be evaluated or driven with (``platform policy from-run RUN_DIR --out DIR``). With
``weight_average`` it writes the run's weight average at that checkpoint instead (a ``--weight-ema`` run),
the network the run writes to ``policy_ema/`` when it finishes.
"""

from pathlib import Path

from ovnav.errors import UserError
from ovnav.learning import checkpoint as ckpt
from ovnav.learning.config import CONFIG_JSON, load_config
from ovnav.learning.weight_ema import WeightEMA


def policy_from_run(run_dir: str | Path, out_dir: str | Path, weight_average: bool = False) -> tuple[Path, dict]:
    """Write ``out_dir`` from ``run_dir``'s config and checkpoint (its weight average with ``weight_average``);
    returns (path, its metadata)."""
    from ovnav.policy.checkpoint import save_checkpoint
    from ovnav.policy.config import config_from_dict
    from ovnav.policy.model import OVSegDT

    run_dir = Path(run_dir)
    train_config, settings = load_config(run_dir / CONFIG_JSON)
    if "policy_config" not in settings:
        raise UserError(f"{run_dir / CONFIG_JSON}: no policy_config; the run was not an OVSegDT 'platform train' run")
    network = OVSegDT(config_from_dict(settings["policy_config"], source=str(run_dir / CONFIG_JSON)))
    payload = ckpt.read_checkpoint(run_dir / ckpt.CHECKPOINT_NAME)
    if weight_average and payload.get("weight_ema") is None:
        raise UserError(f"{run_dir / ckpt.CHECKPOINT_NAME} holds no weight average (the run had no --weight-ema); "
                        "export it without --weight-average")
    try:
        network.load_state_dict(payload["network"])
    except RuntimeError as err:
        raise UserError(f"{run_dir / ckpt.CHECKPOINT_NAME}: weights do not fit the run's policy_config "
                        f"({err})") from err
    if weight_average:
        average = WeightEMA(network, decay=0.0)
        average.load_state_dict(payload["weight_ema"])
        network = average.averaged(network)
    counters = payload["counters"]
    metadata = {"algorithm": train_config.algo, "updates": int(counters["update"]), "run_dir": str(run_dir),
                "exported_from": "checkpoint.pt (platform policy from-run)"}
    if weight_average:
        metadata["weight_ema"] = float(payload["weight_ema"]["decay"])
    data = (f"episodes {settings.get('episodes_used')} ({settings.get('camera')} camera, "
            f"teacher {settings.get('teacher')})")
    path = save_checkpoint(out_dir, network, steps=int(counters["env_steps"]), data=data, **metadata)
    return path, {"steps": int(counters["env_steps"]), **metadata}
