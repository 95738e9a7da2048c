# CAN contract and bridge.
#   make can-test   the CAN tests only
#   make busload    bus load of can_bridge/suspension.dbc for 1 and 4 corners
#   make sil        lockstep SIL over python-can's virtual bus, 10 s -> build/sil.json
can-test: all
	$(PY) -m pytest -q tests/test_can_*.py

busload: all
	$(PY) -m can_bridge busload

sil: all
	@mkdir -p $(BUILD)
	$(PY) -m can_bridge sil --interface virtual --duration 10 --pacing lockstep --json $(BUILD)/sil.json

.PHONY: can-test busload sil
