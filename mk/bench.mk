# Benchmarks: figures, not timed tests.
#   make bench   firmware cost (make fw-cost), algebraic vs Bouc-Wen damper,
#                closed-loop throughput in four tiers, SIL over virtual CAN;
#                writes $(BUILD)/bench.json and $(BUILD)/bench.md (docs/benchmarks.md)
# Runs the 60 s real-time SIL: about 3 to 5 minutes in all.

# Literal paths: mk/fastsim.mk is read after this file, so its variables are
# still empty when these prerequisites are expanded.
BENCH_DRIVER  := $(BUILD)/bench/damper_driver
BENCH_FASTLIB := $(BUILD)/host/libfastsim.a

$(BENCH_DRIVER): bench/damper_driver.c $(BENCH_FASTLIB) $(FW_HDRS) $(wildcard sim/csrc/*.h)
	@mkdir -p $(@D)
	$(HOST_CC) $(HOST_CFLAGS) -Isim/csrc $< $(BENCH_FASTLIB) -lm -o $@

bench: all fw-cost $(BENCH_DRIVER)
	$(PY) -m bench.run --fw-cost $(BUILD)/bench/fw_cost.json --damper-driver $(BENCH_DRIVER) \
	  --out $(BUILD)/bench.json --md $(BUILD)/bench.md

.PHONY: bench
