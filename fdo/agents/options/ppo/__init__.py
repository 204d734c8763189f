"""The PPO options of the continuous worlds (Navigation): Algorithm 1 with PPO (A.10).

``agent``: the Gaussian option actors, their critics V_g and the multi-step value V (A.9);
``trainer``: Algorithm 1 on the on-policy layer ``fdo.agents.on_policy.layer`` (GAE cut at option
boundaries, eq. 4's bootstrap, HER's relabelled rows, eq. 2 for V).
"""
