"""Fault injection between the plant and ECU nodes (kinds, proxy bus,
scoreboard); `python -m can_bridge faults` runs the catalogue."""
