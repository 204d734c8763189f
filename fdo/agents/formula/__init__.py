"""The formula-conditioned baselines GCN-LTL and GRU-LTL (A.4): no options, the task formula as
the condition.

``tasks``: their task MDP (drawn, progressed, rewarded), shared by both learners; ``agent`` /
``dqn``: the Q-network and its DQN (grids, the off-policy layer); ``ppo_agent`` / ``ppo``: the
Gaussian actor-critic and its PPO (continuous worlds, the on-policy layer).
"""
