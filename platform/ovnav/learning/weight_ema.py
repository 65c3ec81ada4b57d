"""An exponential moving average of the network's weights over updates (``--weight-ema DECAY``).

After every update ``average = decay * average + (1 - decay) * weights``, starting from the weights
the run starts with. The greedy success rate of a DAgger student moves a lot from one checkpoint to
the next (the shipped policy's stages 13 and 14: 0.525 and 0.325 on the same 40 dev episodes); the
average is one network of the same size and speed that does not depend on where the run stopped.
With decay d it weighs the last 1 / (1 - d) updates most (0.9: about the last 10). The run writes it as
a policy checkpoint beside ``policy/`` (``policy_ema/``), and its checkpoints keep it for ``--resume``.
"""

import copy

import torch

from ovnav.errors import UserError

EMA_POLICY_DIR = "policy_ema"


class WeightEMA:
    """The running average of every floating-point tensor of ``network.state_dict()``."""

    def __init__(self, network: torch.nn.Module, decay: float) -> None:
        self.decay = decay
        self.average = {k: v.detach().clone() for k, v in network.state_dict().items() if v.is_floating_point()}

    @torch.no_grad()
    def update(self, network: torch.nn.Module) -> None:
        """Move the average towards the network's current weights."""
        for key, value in network.state_dict().items():
            if key in self.average:
                self.average[key].mul_(self.decay).add_(value.detach(), alpha=1.0 - self.decay)

    def averaged(self, network: torch.nn.Module) -> torch.nn.Module:
        """A copy of ``network`` holding the averaged weights (``network`` itself is unchanged)."""
        copied = copy.deepcopy(network)
        copied.load_state_dict({**network.state_dict(), **self.average}, strict=True)
        return copied

    def state_dict(self) -> dict:
        return {"decay": self.decay, "average": {k: v.clone() for k, v in self.average.items()}}

    def load_state_dict(self, state: dict) -> None:
        if set(state["average"]) != set(self.average):
            raise UserError("the checkpoint's weight average does not match this network; "
                            "resume with the run's own --init and config")
        self.decay = float(state["decay"])
        self.average = {k: v.clone() for k, v in state["average"].items()}
