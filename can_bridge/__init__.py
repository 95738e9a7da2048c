"""The suspension on a CAN bus: the DBC contract, the firmware's C frame codec
through cffi, the ECU and plant nodes, and the `python -m can_bridge` CLI."""
