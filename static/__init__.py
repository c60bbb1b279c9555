"""Shipped models with their cards, licences and provenance, and the simulator's assets. Package data: hpt4m.static."""
