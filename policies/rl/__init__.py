"""Reinforcement learning with Stable-Baselines3: training runs and the residual on the BPNN."""
