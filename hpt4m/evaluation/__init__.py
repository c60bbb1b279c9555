"""Evaluation of the engine's stages against simulator ground truth (pure metric functions)."""
