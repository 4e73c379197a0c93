"""Baseline controllers as policies: each implements SB3's ``predict`` so that
``stable_baselines3.common.evaluation.evaluate_policy`` scores them exactly like trained agents."""
