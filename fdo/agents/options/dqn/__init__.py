"""The DQN options of the grid worlds (Letter, Room): Algorithm 1 with Q-learning.

``agent``: the option critic Q(s, a; g, xi) and the multi-step value V(s; xi) with their lagged
copies (Figure 12); ``trainer``: Algorithm 1 (eq. 2-5, HER, the curriculum, the adversarial
scheme) on the off-policy layer ``fdo.agents.off_policy.layer``.
"""
