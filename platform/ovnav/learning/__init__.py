"""Training OVSegDT: PPO, DAgger and EALM (with the paper's baselines), resumable and distributed.

Read top to bottom: ``config`` (every Table B default) -> ``rollout`` (N envs x T steps, episode
chunks, shuffled position ids) -> ``gae`` -> ``losses`` -> ``mixing`` (how each algorithm weighs PPO
against DAgger; EALM's entropy lambda) -> ``update`` (one update) -> ``trainer`` (collect, update,
log, checkpoint, DDP) with ``checkpoint``, ``run_log`` and ``distributed``. ``agent`` is the
contract a network trains through and ``ovsegdt_agent`` implements it for OVSegDT; ``envs``
batches ObjectNav episodes. Commands: ``platform train`` (``train_cli``), ``platform plot``,
``platform experiment``, ``platform bench train``.
"""
