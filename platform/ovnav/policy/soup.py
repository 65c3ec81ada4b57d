"""Weight averaging of policy checkpoints (a "model soup").

    platform policy average RUN_A/policy RUN_B/policy [--weights 1 2] --out DIR

Checkpoints fine-tuned from one another stay in one basin of the loss, and the greedy success rate of
neighbouring checkpoints of one recipe moves a lot from one to the next; the mean of their weights is
a single network (same size, same speed) that does not depend on where each run stopped. On the
shipped policy's stages 11-14 it did not beat the shipped weights (0.400 on dev_unseen, as they do;
the model card). Every checkpoint must have the same network config; each weight of the result is
the weighted mean of that weight over the checkpoints.
"""

from pathlib import Path

from ovnav.errors import UserError
from ovnav.policy.checkpoint import load_checkpoint
from ovnav.policy.model import OVSegDT


def average_checkpoints(paths: list[str | Path], weights: list[float] | None = None) -> tuple[OVSegDT, dict]:
    """The weighted mean of the checkpoints at ``paths`` (weights default to equal; normalised to sum 1).

    Returns the network (eval mode) and metadata naming its sources.
    """
    if len(paths) < 2:
        raise UserError(f"average needs at least two checkpoints (got {len(paths)})")
    weights = [1.0] * len(paths) if weights is None else [float(w) for w in weights]
    if len(weights) != len(paths):
        raise UserError(f"--weights has {len(weights)} values for {len(paths)} checkpoints; give one per checkpoint")
    if min(weights) < 0 or sum(weights) <= 0:
        raise UserError(f"--weights must be non-negative with a positive sum (got {weights})")
    shares = [w / sum(weights) for w in weights]
    checkpoints = [load_checkpoint(p) for p in paths]
    first = checkpoints[0]
    for other in checkpoints[1:]:
        if other.config != first.config:
            mine, theirs = first.config.to_dict(), other.config.to_dict()
            fields = sorted(k for k in mine if mine[k] != theirs.get(k))
            raise UserError(f"{other.path} has another network than {first.path} (config fields differ: "
                            f"{', '.join(fields)}); only checkpoints of one network can be averaged")
    states = [c.model.state_dict() for c in checkpoints]
    mean = {key: sum(share * state[key].double() for share, state in zip(shares, states)).to(value.dtype)
            for key, value in states[0].items()}
    model = OVSegDT(first.config)
    model.load_state_dict(mean, strict=True)
    metadata = {
        "steps": max(int(c.metadata.get("steps", 0)) for c in checkpoints),
        "data": "weight average of " + ", ".join(str(c.path) for c in checkpoints),
        "averaged_from": [{"path": str(c.path), "weight": share, "steps": c.metadata.get("steps"),
                           "commit": c.metadata.get("commit")} for c, share in zip(checkpoints, shares)],
    }
    return model.eval(), metadata
