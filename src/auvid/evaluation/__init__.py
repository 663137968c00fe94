"""Accuracy of the identified models: metrics, one-step and free-running prediction, overshoots."""
