"""Attacker training: the attacker-side env, PPO, callbacks."""
